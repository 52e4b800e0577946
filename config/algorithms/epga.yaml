# Extract-PGA (EPGA, Flageat et al.): Extract-MAP-Elites with PGA-ME's variation. Of the 128
# evaluations per generation, 32 (25%) re-evaluate elites extracted with probability
# exp(-depth rank) from a depth-8 grid and 96 go to new offspring of one sample each: 48 by
# iso+line-DD, 47 by policy gradient and the greedy actor. Only the offspring's transitions feed
# the replay buffer (the authors' code). TD3 values as in pga_me.yaml.
algorithm:
  name: epga
  sampling_size: 128         # 32 extracts + 96 offspring x 1 sample (paper)
  samples: 1
  depth: 8
  depth_ordering: fitness
  selection: uniform
  fitness_estimator: mean    # authors' main.py default ("Average"); docs/methods.md
  sample_buffer_size: 500
  variation:
    type: pga
    sigma_iso: 0.005
    sigma_line: 0.05
    policy_gradient:
      proportion_ga: 0.5
      inject_greedy_actor: true
      replay_buffer_size: 1000000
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
      pg_training_steps: 100
      reward_scaling: 1.0
      threads: 1
  extraction:
    type: random_exponential
    proportion: 0.25         # 32 of 128
    max_extracts: 2048
