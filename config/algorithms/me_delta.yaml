# ME-Delta (Flageat et al. 2024): ME-Sampling with the delta comparison. A newcomer replaces an
# elite if its fitness gains at least delta_fitness, or it gains fitness losing at most
# delta_reproducibility, or it gains at least delta_reproducibility losing at most delta_fitness.
# Thresholds are user preferences (in fitness and in descriptor-spread units).
algorithm:
  name: me_delta
  sampling_size: 1024
  samples: 32
  depth: 1
  depth_ordering:
    type: delta
    delta_fitness: 0.01
    delta_reproducibility: 0.001
  selection: uniform
  fitness_estimator: mean    # authors' main.py default ("Average"); docs/methods.md
  sample_buffer_size: 500
  variation:
    type: iso_line_dd
    sigma_iso: 0.005
    sigma_line: 0.05
  extraction:
    type: none
