# QD-RL ant: (64, 64) MLP, 1000-step episodes, forward speed minus energy plus survival, the four
# feet-contact fractions as descriptor (the paper's QD-RL Ant; authors' ant_uni on Brax v1).
# Values equal the task's built-in defaults; sources in docs/tasks.md.
task:
  name: qdrl_ant
  model: ant.xml
  episode_length: 1000          # control steps (50 s), the paper's QD-RL table
  frame_skip: 5                 # dt 0.05 s (Brax v1 ant)
  hidden_layers: [64, 64]       # 29 -> 64 -> 64 -> 8: 6600 genes (paper)
  hidden_activation: relu       # hidden layers (QDax's MLP default); the output layer is tanh. Or tanh
  observe_xy: true              # 29 observations (paper); false = 27, 6472 genes (Brax's default, authors' code)
  initial_state_noise: 0.1      # U(-0.1, 0.1) on the 8 joint angles and velocities (paper; Brax)
  fitness_noise: 0.0
  descriptor_noise: 0.0
  forward_reward_weight: 1.0
  ctrl_cost_weight: 0.5
  contact_cost_weight: 0.0      # paper: "+ speed - energy + survival"; Brax adds 5e-4 x contact term
  survival_reward: 1.0
  terminate_when_unhealthy: true
  healthy_z_min: 0.2
  healthy_z_max: 1.0
  cells_per_dimension: 6        # 6^4 = 1296 cells, the uniform grid closest to the paper's 1024 (CVT)
  fitness_offset_per_step: 3.24 # QD-score offset = 3.24 x episode_length (authors' reward_offset ant_uni)
  genotype_bound: 10.0
