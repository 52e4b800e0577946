# EME-Gated (beyond the paper; docs/methods.md "Beyond EME"): Extract-MAP-Elites whose cells are
# ranked by fitness with a sample gate. A newcomer never ranks above a member holding more
# samples than it does (counting at most 4), unless its descriptor samples agree exactly (it then
# cannot be misplaced). A lucky newcomer on two samples thus waits below a well-sampled elite
# until EME's extraction re-samples it, which is what makes Adapt-ME strong under descriptor
# noise, at EME's fixed budget: the same S, 25 % extraction share, N and depth. Gate 4 was chosen
# on tuning seeds 0-9 of the three arm tasks (docs/report_beyond_eme/).
algorithm:
  name: eme_gated
  sampling_size: 1024        # 256 extracts + 384 offspring x 2 samples
  samples: 2
  depth: 8
  depth_ordering:
    type: sample_gated
    gate: 4                    # samples counted at most (tuned on seeds 0-9: 3, 4, 6, 8, 16 tried)
    descriptor_noise_only: true  # gate only newcomers whose descriptor samples differ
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
