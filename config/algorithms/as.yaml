# Archive-Sampling (Flageat et al. 2023): the whole container (C cells x depth 2) is
# re-evaluated every generation, one sample each; offspring get N = 2 samples.
# Refused when C x d + N exceeds sampling_size (e.g. 1024 cells x depth 2 at S = 1024).
algorithm:
  name: as
  sampling_size: 1024        # arm: 256 x 2 = 512 extracts, (1024 - 512) / 2 = 256 offspring
  samples: 2
  depth: 2
  depth_ordering: fitness
  selection: uniform         # uniform over filled cells, top of depth (before extraction)
  fitness_estimator: mean    # authors' main.py default ("Average"); docs/methods.md
  sample_buffer_size: 500
  variation:
    type: iso_line_dd
    sigma_iso: 0.005
    sigma_line: 0.05
  extraction:
    type: whole_container
