# MOME-X (Flageat et al. 2024): a grid of C Pareto fronts of (fitness, reproducibility), each
# front bounded to `depth` members (the most crowded dropped first) and ordered by fitness so the
# returned top layer is each cell's fittest trade-off; parents chosen by crowding distance within
# a uniformly chosen cell; 32 samples per offspring, no re-evaluation.
algorithm:
  name: mome_x
  sampling_size: 1024
  samples: 32
  depth: 8                   # maximum front size per cell
  depth_ordering: pareto_front
  selection: crowding
  fitness_estimator: mean    # authors' main.py default ("Average"); docs/methods.md
  sample_buffer_size: 500
  variation:
    type: iso_line_dd
    sigma_iso: 0.005
    sigma_line: 0.05
  extraction:
    type: none
