# QD-RL half-cheetah (urdf/halfcheetah.xml, Gym HalfCheetah dimensions): (64, 64) MLP,
# 1000-step episodes, feet-contact descriptor. Values equal the task's built-in defaults.
task:
  name: qdrl_cheetah
  model: halfcheetah.xml
  episode_length: 1000          # control steps (50 s), the paper's QD-RL setting
  frame_skip: 5                 # physics steps of 0.01 s (Gym): control dt 0.05 s
  hidden_layers: [64, 64]       # 18 -> 64 -> 64 -> 6: 5766 genes (paper)
  initial_state_noise: 0.1      # U(-0.1, 0.1) on qpos and qvel
  fitness_noise: 0.0
  descriptor_noise: 0.0
  forward_reward_weight: 1.0
  ctrl_cost_weight: 0.1         # Gym HalfCheetah
  survival_reward: 0.0          # the cheetah cannot fall: a survival term would be a constant
  terminate_when_unhealthy: false
  cells_per_dimension: 32       # 32 x 32 = 1024 cells (paper)
  fitness_offset_per_step: 3.0  # QD-score offset = 3 x episode_length (see docs for the measurement)
  genotype_bound: 10.0
