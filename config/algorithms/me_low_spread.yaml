# ME-Low-Spread (Mace et al. 2023): ME-Sampling where a newcomer replaces an elite only if it is
# better in both fitness and reproducibility.
algorithm:
  name: me_low_spread
  sampling_size: 1024
  samples: 32
  depth: 1
  depth_ordering: low_spread
  selection: uniform
  fitness_estimator: mean    # authors' main.py default ("Average"); docs/methods.md
  sample_buffer_size: 500
  variation:
    type: iso_line_dd
    sigma_iso: 0.005
    sigma_line: 0.05
  extraction:
    type: none
