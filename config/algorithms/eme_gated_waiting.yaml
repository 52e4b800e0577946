# EME-Gated-Waiting (beyond the paper; docs/methods.md "Beyond EME"): EME-Gated whose extraction
# re-samples the waiting newcomers first. The sample gate holds a lucky newcomer below a
# better-sampled elite it is fitter than; EME's exp(-depth rank) draw re-samples it only by chance,
# so a truly better newcomer may wait many generations, which costs a short run (EME-Gated lost to
# EME on the walker at 8 generations). Here every member ranked below a less fit member is
# extracted first (in random order), and what is left of the share is drawn as EME's. Same S,
# 25 % extraction share, N, depth and gate as EME-Gated; where nothing waits it draws EME's elites.
algorithm:
  name: eme_gated_waiting
  sampling_size: 1024        # 256 extracts + 384 offspring x 2 samples
  samples: 2
  depth: 8
  depth_ordering:
    type: sample_gated
    gate: 4                    # EME-Gated's (tuned on seeds 0-9 for EME-Gated)
    descriptor_noise_only: true  # gate only newcomers whose descriptor samples differ
  selection: uniform
  fitness_estimator: mean    # authors' main.py default ("Average"); docs/methods.md
  sample_buffer_size: 500
  variation:
    type: iso_line_dd
    sigma_iso: 0.005
    sigma_line: 0.05
  extraction:
    type: waiting_first
    proportion: 0.25         # share of sampling_size spent on extracted elites
    max_extracts: 2048       # cap on that share (authors' code)
