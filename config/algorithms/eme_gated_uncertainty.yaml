# EME-Gated-Uncertainty (beyond the paper; docs/methods.md "Beyond EME"): EME-Gated whose
# extraction draws elites by uncertainty instead of depth rank: weight 0.2 + (P(misplaced) +
# P(mis-ranked)) / sqrt(samples), the probabilities from each elite's standard errors shrunk
# towards the archive's pooled variances. Same budget as EME (25 % of S). Floor 0.2 chosen on
# tuning seeds 0-2 of the arm tasks (0.05, 0.2, 1.0 tried).
algorithm:
  name: eme_gated_uncertainty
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
    type: uncertainty
    proportion: 0.25         # share of sampling_size spent on extracted elites, as EME
    max_extracts: 2048       # cap on that share, as EME
    floor_weight: 0.2        # weight every slot gets however certain it is
