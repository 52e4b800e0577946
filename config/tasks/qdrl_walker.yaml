# QD-RL walker (the paper's QD-RL study): the walker with a (64, 64) MLP and 1000-step episodes
# (authors' walker2d_uni on Brax v1). Values equal the task's built-in defaults; sources in
# docs/tasks.md.
task:
  name: qdrl_walker
  model: walker.xml
  episode_length: 1000          # control steps (8 s), the paper's QD-RL table
  frame_skip: 4                 # dt 0.008 s (Brax v1 walker2d)
  hidden_layers: [64, 64]       # 17 -> 64 -> 64 -> 6: 5702 genes (paper)
  hidden_activation: relu       # hidden layers (QDax's MLP default); the output layer is tanh. Or tanh
  initial_state_noise: 0.05     # U(-0.05, 0.05) on the 6 joint angles and velocities (paper); Brax's 0.005
  fitness_noise: 0.0
  descriptor_noise: 0.0
  forward_reward_weight: 1.0
  ctrl_cost_weight: 0.001
  survival_reward: 1.0
  terminate_when_unhealthy: true
  healthy_z_min: 0.7
  healthy_z_max: 2.0
  healthy_angle_max: 1.0
  cells_per_dimension: 32       # 32 x 32 = 1024 cells (paper)
  fitness_offset_per_step: 1.413  # authors' reward_offset walker2d_uni
  genotype_bound: 10.0
