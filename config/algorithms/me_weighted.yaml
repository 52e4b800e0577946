# ME-Weighted (Flageat et al. 2024): ME-Sampling ranking by a weighted sum of fitness and
# reproducibility (= minus the descriptor spread). The weights express the user's preference on
# the performance-reproducibility trade-off; 1 and 1 here.
algorithm:
  name: me_weighted
  sampling_size: 1024
  samples: 32
  depth: 1
  depth_ordering:
    type: weighted
    fitness_weight: 1.0
    reproducibility_weight: 1.0
  selection: uniform
  fitness_estimator: mean    # authors' main.py default ("Average"); docs/methods.md
  sample_buffer_size: 500
  variation:
    type: iso_line_dd
    sigma_iso: 0.005
    sigma_line: 0.05
  extraction:
    type: none
