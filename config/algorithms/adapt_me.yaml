# Adapt-ME as the Extract-QD paper ran it: the sequential Adaptive-Sampling MAP-Elites of
# Justesen et al. 2019 (the authors' core/containers/adaptive_sampling_repertoire.py). Each
# generation emits S offspring, then considers them one after another until its S samples are
# spent: a candidate is sampled once and compared with the last elite of its cell; if it is no
# better, the cell's elites are each re-sampled once (drifting elites are considered in their new
# cells) and it is dropped unless it now beats that elite; if it is better, it enters only once it
# has as many samples as that elite, sampled one more time after each comparison. Decisions need
# results, so generations run in rounds that the optimiser decides alone: the archive does not
# depend on the number of workers, but every round is a round trip (slow through ROS). Work the
# budget cannot finish carries over to the next generation. See docs/methods.md.
algorithm:
  name: adapt_me
  sampling_size: 1024
  samples: 1                 # first evaluation of a candidate (the authors' Adaptive-Sampling)
  depth: 8                   # the paper's approaches table
  depth_ordering: fitness    # cells ranked by fitness; the last of d is the elite a candidate meets
  selection: uniform         # parents: uniform over filled cells, top of depth
  fitness_estimator: mean    # authors' main.py default ("Average"); docs/methods.md
  sample_buffer_size: 500    # authors' --max-number-evals
  variation:
    type: iso_line_dd
    sigma_iso: 0.005
    sigma_line: 0.05
  extraction:
    type: adaptive_sequential
    # Departures of the authors' code from the paper's text, both off (docs/methods.md):
    emptied_slots_count_as_full: false  # true: a re-sampled cell's emptied slots act as full 500-sample slots
    resample_full_elites: true          # false: never re-sample a cell whose last elite holds 500 samples
