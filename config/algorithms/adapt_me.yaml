# Adapt-ME (Justesen et al. 2019) in the parallel form of the Extract-QD appendix: an offspring
# that beats, on fewer samples, an elite with more samples waits in the container's buffer and
# the elite it challenged is re-evaluated once; buffered offspring get one more sample per
# generation until they have as many as the elites they beat. Extracts vary per generation
# (never more than S - N), offspring fill the rest of the budget.
algorithm:
  name: adapt_me
  sampling_size: 1024
  samples: 1
  depth: 8                   # the paper's table
  depth_ordering: adaptive
  selection: uniform
  fitness_estimator: median
  sample_buffer_size: 500
  variation:
    type: iso_line_dd
    sigma_iso: 0.005
    sigma_line: 0.05
  extraction:
    type: adaptive
    max_extracts: 2048       # also capped at sampling_size - samples
