# Beyond EME (docs/report_beyond_eme/): the new Extract-QD instances EME-Gated,
# EME-Gated-Uncertainty and EME-Gated-Waiting against EME and the paper's main methods on the
# three arm tasks, at the paper's budget (S = 1024, 1000 generations), on the TUNING seeds 0-9:
# the gate (4) and the uncertainty floor (0.2) were chosen on these seeds.
# config/campaigns/beyond_eme_confirm.yaml repeats the comparison on ten seeds never used for
# tuning.
#
#   /usr/bin/python3 scripts/campaign.py config/campaigns/beyond_eme.yaml --jobs 2
name: beyond_eme
description: >-
  Beyond EME, tuning seeds 0-9: EME-Gated, EME-Gated-Uncertainty and EME-Gated-Waiting against
  ME, ME-Sampling, AS, Deep-Grid, Adapt-ME and EME on the arm tasks, S = 1024, 1000 generations.
runner: eqd_run
output: output/campaigns/beyond_eme
jobs: 2
threads: 1
presets: [me, me_sampling, as, deep_grid, adapt_me, eme, eme_gated, eme_gated_uncertainty, eme_gated_waiting]
seeds: [0, 1, 2, 3, 4, 5, 6, 7, 8, 9]
set:
  algorithm.sampling_size: 1024
  run.generations: 1000
tasks:
  arm_fitness_noise: {}
  arm_descriptor_noise: {}
  arm_descriptor_noise_005: {}
