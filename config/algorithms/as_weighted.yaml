# AS-Weighted (Flageat et al. 2024): Archive-Sampling with the weighted depth ordering.
algorithm:
  name: as_weighted
  sampling_size: 1024
  samples: 2
  depth: 2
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
    type: whole_container
