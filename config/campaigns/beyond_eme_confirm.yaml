# Beyond EME, confirmation (docs/report_beyond_eme/): the same comparison as beyond_eme.yaml on
# seeds 10-19, which no tuning ever used, plus the walker at the robot study's budget with five
# seeds: no tuning ever ran on the walker, so its seeds 1-5 are untuned too. The walker runs but
# the candidates' are the robot study's (config/campaigns/robots_study.yaml: same overlay, presets
# and seeds, so the same fingerprints): copy or link its walker folders here to avoid running
# them twice.
#
#   /usr/bin/python3 scripts/campaign.py config/campaigns/beyond_eme_confirm.yaml --jobs 2
name: beyond_eme_confirm
description: >-
  Beyond EME, confirmation on untuned seeds 10-19: EME-Gated, EME-Gated-Uncertainty and
  EME-Gated-Waiting against ME, ME-Sampling, AS, Deep-Grid, Adapt-ME and EME on the arm tasks,
  S = 1024, 1000 generations.
task_definitions: >-
  The arm tasks as in the paper (README, "task"); the walker as docs/tasks.md defines it (in
  force since 2026-12-15, issue 18: ReLU hidden layers, tanh output, 1000-step episodes, initial
  noise on the joint angles and velocities only).
runner: eqd_run
output: output/campaigns/beyond_eme_confirm
jobs: 2
threads: 1
presets: [me, me_sampling, as, deep_grid, adapt_me, eme, eme_gated, eme_gated_uncertainty, eme_gated_waiting]
seeds: [10, 11, 12, 13, 14, 15, 16, 17, 18, 19]
# The arm budget is set per task: a campaign-wide `set` would come after the walker's overlay.
tasks:
  arm_fitness_noise:
    set: {algorithm.sampling_size: 1024, run.generations: 1000}
  arm_descriptor_noise:
    set: {algorithm.sampling_size: 1024, run.generations: 1000}
  arm_descriptor_noise_005:
    set: {algorithm.sampling_size: 1024, run.generations: 1000}
  walker:
    config: config/experiments/walker_study.yaml
    seeds: [1, 2, 3, 4, 5]
    presets: [me, me_sampling, as, deep_grid, adapt_me, eme, eme_gated, eme_gated_waiting]
    notes: the robot study's walker budget (S = 1024, 8 generations, 250-step episodes, R = 16); EME-Gated-Uncertainty, refuted on the arm, is not run
