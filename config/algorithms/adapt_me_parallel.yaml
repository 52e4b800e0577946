# Adapt-ME (Justesen et al. 2019) in the parallel form of the Extract-QD appendix: a grid with a
# buffer of offspring that still need samples, and an extraction that takes from both. The rules
# are the paper's (section "Adaptive-Sampling UQD Approaches"): a newcomer is judged against the
# last elite of its cell; if it is no better, it is dropped and that cell's elites are re-sampled
# next generation; if it is better, it enters only with as many samples as that elite, and waits in
# the buffer (one more sample per generation) until then. Extracts vary per generation (never more
# than S - N); offspring fill the rest of the budget. The paper's experiments ran the sequential
# form: preset adapt_me. See docs/methods.md.
algorithm:
  name: adapt_me_parallel
  sampling_size: 1024
  samples: 1
  depth: 8                   # the paper's approaches table
  depth_ordering: adaptive
  selection: uniform
  fitness_estimator: mean    # authors' main.py default ("Average"); docs/methods.md
  sample_buffer_size: 500
  variation:
    type: iso_line_dd
    sigma_iso: 0.005
    sigma_line: 0.05
  extraction:
    type: adaptive
    max_extracts: 2048       # also capped at sampling_size - samples
