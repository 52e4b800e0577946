# MAP-Elites (Mouret & Clune 2015): one sample per offspring, depth 1, no re-evaluation.
# Every key of the `algorithm` section is documented in README.md ("Configuration keys").
algorithm:
  name: me
  sampling_size: 1024        # evaluations (samples) per generation, S
  samples: 1                 # N: samples of a new offspring's first evaluation
  depth: 1                   # d: individuals kept per cell, best first
  depth_ordering: fitness    # rank within a cell by fitness estimate
  selection: uniform         # uniform over filled cells, top of depth
  fitness_estimator: mean    # estimate over the sample buffer: mean (authors' main.py default "Average") | median
  sample_buffer_size: 500    # newest samples kept per individual (authors' code)
  variation:
    type: iso_line_dd        # Vassiliades & Mouret 2018; defaults from the authors' code
    sigma_iso: 0.005
    sigma_line: 0.05
  extraction:
    type: none
