# Omnidirectional ant (urdf/ant.xml, Gym Ant dimensions): MLP controller, fitness minus energy
# plus survival, descriptor the final (x, y) of the torso. Values equal the built-in defaults.
task:
  name: ant
  model: ant.xml
  episode_length: 250           # control steps (12.5 s); Gym's limit is 1000, shortened for cost (see docs)
  frame_skip: 5                 # physics steps of 0.01 s (Gym): control dt 0.05 s
  hidden_layers: [8]            # 29 -> 8 -> 8: 312 genes (paper's main table; its appendix says 296)
  initial_state_noise: 0.1      # U(-0.1, 0.1) on every qpos and qvel (paper)
  fitness_noise: 0.0
  descriptor_noise: 0.0
  forward_reward_weight: 0.0    # omnidirectional: no speed term
  ctrl_cost_weight: 0.5         # Gym Ant
  survival_reward: 1.0
  terminate_when_unhealthy: true
  healthy_z_min: 0.2            # torso height range (m) of the health condition (Gym Ant)
  healthy_z_max: 1.0
  position_bound: 30.0          # descriptor bounds [-30, 30] m on x and y (QDax ant_omni); clipped
  cells_per_dimension: 32       # 32 x 32 = 1024 cells (paper)
  fitness_offset_per_step: 3.0  # worst step reward is 1 - 0.5 x 8 = -3, so fitness + offset >= 0
  genotype_bound: 10.0
