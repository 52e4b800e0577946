# QD-RL walker (PGA-ME's QD-Gym suite as in the paper's QD-RL study): the walker with a
# (64, 64) MLP and 1000-step episodes. Values equal the task's built-in defaults.
task:
  name: qdrl_walker
  model: walker.xml
  episode_length: 1000          # control steps (8 s), the paper's QD-RL setting
  frame_skip: 4                 # control dt 0.008 s (Gym)
  hidden_layers: [64, 64]       # 17 -> 64 -> 64 -> 6: 5702 genes (paper)
  initial_state_noise: 0.05     # U(-0.05, 0.05) on qpos and qvel
  fitness_noise: 0.0
  descriptor_noise: 0.0
  forward_reward_weight: 1.0
  ctrl_cost_weight: 0.001
  survival_reward: 1.0
  terminate_when_unhealthy: true
  healthy_z_min: 0.8
  healthy_z_max: 2.0
  healthy_angle_max: 1.0
  cells_per_dimension: 32       # 32 x 32 = 1024 cells (paper)
  fitness_offset_per_step: 2.0
  genotype_bound: 10.0
