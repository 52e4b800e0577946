# ME-Sampling (Justesen et al. 2019): each offspring evaluated N = 32 times, no re-evaluation.
algorithm:
  name: me_sampling
  sampling_size: 1024        # 1024 / 32 = 32 offspring per generation
  samples: 32
  depth: 1
  depth_ordering: fitness
  selection: uniform
  fitness_estimator: mean    # authors' main.py default ("Average"); docs/methods.md
  sample_buffer_size: 500
  variation:
    type: iso_line_dd
    sigma_iso: 0.005
    sigma_line: 0.05
  extraction:
    type: none
