# Omnidirectional ant (urdf/ant.xml, the benchmark Ant dimensions): MLP controller, fitness minus
# energy plus survival, descriptor the final (x, y) of the torso: the paper's main-study Ant as
# the authors' code defines it (Brax v1 ant_omni). Values equal the built-in defaults; sources in
# docs/tasks.md.
task:
  name: ant
  model: ant.xml
  episode_length: 1000          # control steps (50 s): the authors' main.py default (the paper gives none)
  frame_skip: 5                 # physics steps of 0.01 s: dt 0.05 s (Brax v1 ant)
  hidden_layers: [8]            # 29 -> 8 -> 8: 312 genes (paper's main table)
  hidden_activation: relu       # hidden layers (QDax's MLP default); the output layer is tanh. Or tanh
  observe_xy: true              # x, y of the torso in the observation: 29 (paper); false = 27, 296 genes (authors' code)
  initial_state_noise: 0.1      # U(-0.1, 0.1) on the 8 joint angles and velocities (paper; Brax's default)
  fitness_noise: 0.0
  descriptor_noise: 0.0
  forward_reward_weight: 0.0    # omnidirectional: no speed term (authors' NoForwardRewardWrapper)
  ctrl_cost_weight: 0.5         # Brax v1 ant
  contact_cost_weight: 0.0      # paper: "- energy + survival"; Brax adds 5e-4 x contact term (Gym-style here)
  survival_reward: 1.0
  terminate_when_unhealthy: true
  healthy_z_min: 0.2            # torso height range (m) of the health condition (Brax v1 ant)
  healthy_z_max: 1.0
  position_bound: 30.0          # descriptor bounds [-30, 30] m on x and y (authors' ant_omni); clipped
  cells_per_dimension: 32       # 32 x 32 = 1024 cells (paper)
  fitness_offset_per_step: 3.0  # authors' reward_offset ant_omni (also the exact bound 1 - 0.5 x 8)
  genotype_bound: 10.0          # variation clips every gene to [-10, 10] (ours; the authors do not clip)
