# ME-Reprod (Grillotti et al. 2023 baseline): ME-Sampling ranking cells by reproducibility only
# (lowest descriptor spread over the 32 samples).
algorithm:
  name: me_reprod
  sampling_size: 1024
  samples: 32
  depth: 1
  depth_ordering: reproducibility
  selection: uniform
  fitness_estimator: mean    # authors' main.py default ("Average"); docs/methods.md
  sample_buffer_size: 500
  variation:
    type: iso_line_dd
    sigma_iso: 0.005
    sigma_line: 0.05
  extraction:
    type: none
