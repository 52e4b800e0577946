# QD-RL half-cheetah (urdf/halfcheetah.xml, the benchmark HalfCheetah dimensions): (64, 64) MLP,
# 1000-step episodes, feet-contact descriptor (the paper's QD-RL Cheetah; authors'
# halfcheetah_uni on Brax v1). Values equal the task's built-in defaults; sources in docs/tasks.md.
task:
  name: qdrl_cheetah
  model: halfcheetah.xml
  episode_length: 1000          # control steps (50 s), the paper's QD-RL table
  frame_skip: 5                 # physics steps of 0.01 s: dt 0.05 s (Brax v1 halfcheetah)
  hidden_layers: [64, 64]       # 18 -> 64 -> 64 -> 6: 5766 genes (paper); 18 = Brax's layout, no x
  hidden_activation: relu       # hidden layers (QDax's MLP default); the output layer is tanh. Or tanh
  initial_state_noise: 0.1      # U(-0.1, 0.1) on the 6 joint angles and velocities (paper; Brax)
  fitness_noise: 0.0
  descriptor_noise: 0.0
  forward_reward_weight: 1.0
  ctrl_cost_weight: 0.1         # Brax v1 halfcheetah
  survival_reward: 0.0          # Brax's half-cheetah has no survival term and cannot fall
  terminate_when_unhealthy: false
  cells_per_dimension: 32       # 32 x 32 = 1024 cells (paper)
  fitness_offset_per_step: 9.231  # QD-score offset = 9.231 x episode_length (authors' reward_offset)
  genotype_bound: 10.0
