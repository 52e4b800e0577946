# Extract-MAP-Elites (Flageat et al.): 25% of each generation's samples re-evaluate elites drawn
# with probability exp(-depth rank); offspring get N = 2 samples; depth 8.
algorithm:
  name: eme
  sampling_size: 1024        # 256 extracts + 384 offspring x 2 samples
  samples: 2
  depth: 8
  depth_ordering: fitness
  selection: uniform
  fitness_estimator: mean    # authors' main.py default ("Average"); docs/methods.md
  sample_buffer_size: 500
  variation:
    type: iso_line_dd
    sigma_iso: 0.005
    sigma_line: 0.05
  extraction:
    type: random_exponential
    proportion: 0.25         # share of sampling_size spent on extracted elites
    max_extracts: 2048       # cap on that share (authors' code)
