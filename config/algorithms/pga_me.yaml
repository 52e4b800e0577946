# PGA-MAP-Elites (Nilsson & Cully 2021): MAP-Elites whose variation is half iso+line-DD and half
# TD3 policy-gradient steps against a critic trained from every evaluation's transitions, plus the
# greedy actor injected each generation. One sample per offspring, depth 1, no re-evaluation.
# The paper's QD-RL study spends 128 evaluations per generation. TD3 values are QDax's
# PGAMEConfig (see README.md "Configuration keys" for each source). Needs an MLP-controlled task
# (walker, ant, qdrl_walker, qdrl_cheetah, qdrl_ant).
algorithm:
  name: pga_me
  sampling_size: 128         # evaluations per generation (paper, QD-RL study)
  samples: 1
  depth: 1
  depth_ordering: fitness
  selection: uniform
  fitness_estimator: mean    # authors' main.py default ("Average"); docs/methods.md
  sample_buffer_size: 500
  variation:
    type: pga
    sigma_iso: 0.005         # iso+line-DD share (QDax PGA-ME defaults)
    sigma_line: 0.05
    policy_gradient:
      proportion_ga: 0.5           # 64 iso+line-DD offspring, 63 policy-gradient ones + the greedy actor
      inject_greedy_actor: true
      replay_buffer_size: 1000000  # transitions
      batch_size: 256
      critic_hidden_layers: [128, 128]  # the authors' main.py default (--pg-critic-hidden-layer-sizes 128_128); QDax: [256, 256]
      critic_learning_rate: 0.0003
      greedy_learning_rate: 0.0003
      policy_learning_rate: 0.001
      discount: 0.99
      soft_tau_update: 0.005
      policy_noise: 0.2
      noise_clip: 0.5
      policy_delay: 2
      critic_training_steps: 5000  # per generation: the authors' main.py default; QDax: 300
      pg_training_steps: 100       # per policy-gradient offspring
      reward_scaling: 1.0
      threads: 1
  extraction:
    type: none
