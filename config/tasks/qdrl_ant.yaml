# QD-RL ant: (64, 64) MLP, 1000-step episodes, forward speed minus energy plus survival, the four
# feet-contact fractions as descriptor. Values equal the task's built-in defaults.
task:
  name: qdrl_ant
  model: ant.xml
  episode_length: 1000          # control steps (50 s), the paper's QD-RL setting
  frame_skip: 5                 # control dt 0.05 s (Gym)
  hidden_layers: [64, 64]       # 29 -> 64 -> 64 -> 8: 6600 genes (paper)
  initial_state_noise: 0.1
  fitness_noise: 0.0
  descriptor_noise: 0.0
  forward_reward_weight: 1.0
  ctrl_cost_weight: 0.5
  survival_reward: 1.0
  terminate_when_unhealthy: true
  healthy_z_min: 0.2
  healthy_z_max: 1.0
  cells_per_dimension: 6        # 6^4 = 1296 cells, the uniform grid closest to the paper's 1024
  fitness_offset_per_step: 5.0  # QD-score offset = 5 x episode_length (see docs for the measurement)
  genotype_bound: 10.0
