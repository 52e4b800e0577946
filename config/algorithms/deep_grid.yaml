# Deep-Grid (Flageat & Cully 2020): depth 32 of the latest arrivals per cell, a newcomer always
# enters (a full cell overwrites a random slot), the fittest is the top; parents drawn uniformly
# over cells then fitness-proportionally within the depth. No re-evaluation.
algorithm:
  name: deep_grid
  sampling_size: 1024        # 1024 offspring x 1 sample
  samples: 1
  depth: 32
  depth_ordering: seniority
  selection: fitness_proportional
  fitness_estimator: median
  sample_buffer_size: 500
  variation:
    type: iso_line_dd
    sigma_iso: 0.005
    sigma_line: 0.05
  extraction:
    type: none
