# The paper's main study on the arm (Extract-QD paper, section "Experimental study of
# Extract-MAP-Elites"): ME, ME-Sampling, AS, Deep-Grid, Adapt-ME (sequential, as the paper ran it),
# Adapt-ME in the appendix's parallel form, and EME; S = 1024 for every method, 10 replications.
#
#   /usr/bin/python3 scripts/campaign.py config/campaigns/paper_main.yaml --jobs 2
#   bash scripts/report.sh output/campaigns/paper_main docs/report
#
# Budgets. The paper gives S = 1024 and 10 replications but no generation count; the arm runs use
# 1000 generations (1.02 M evaluations per run; the authors' plotting configuration caps the arm's
# x-axis at 4000, see docs/methods.md). Tasks: arm_fitness_noise (sigma 0.1 on fitness),
# arm_descriptor_noise (sigma 0.01 on the descriptor, the paper's table) and
# arm_descriptor_noise_005 (sigma 0.05, the level the authors' analysis files name "Arm Desc
# Noise"). The robot tasks are config/campaigns/robots_study.yaml.
name: paper_main
description: >-
  Extract-QD paper, main study on the arm: ME, ME-Sampling, AS, Deep-Grid, Adapt-ME (sequential
  and parallel), EME; three arm tasks, 10 seeds x 1000 generations of 1024 evaluations.
task_definitions: The arm tasks as the paper defines them (README, "task"; docs/methods.md).
runner: eqd_run
output: output/campaigns/paper_main
jobs: 2
threads: 1
presets: [me, me_sampling, as, deep_grid, adapt_me, adapt_me_parallel, eme]
seeds: 10
set:
  algorithm.sampling_size: 1024   # S, as in the paper
  run.generations: 1000
tasks:
  arm_fitness_noise:
    notes: ground-truth correction; 1000 generations x 1024 = 1.02 M evaluations per run
  arm_descriptor_noise:
    notes: ground-truth correction; descriptor noise 0.01 (the paper's table)
  arm_descriptor_noise_005:
    notes: ground-truth correction; descriptor noise 0.05 (the authors' analysis files)
