# A small campaign for tests and a first look (a few seconds on 2 cores):
#   /usr/bin/python3 scripts/campaign.py config/campaigns/arm_quick.yaml --jobs 2
#   /usr/bin/python3 scripts/analyse.py output/campaigns/arm_quick
# At S = 256 Archive-Sampling is undefined on the arm (256 cells x depth 2 = 512 extracts > 256),
# so `as` shows how an impossible budget is recorded and reported (the paper's blank entries).
name: arm_quick
description: Four methods on both arm tasks, 3 seeds, 100 generations of 256 evaluations.
runner: eqd_run            # eqd_run (in process) | roslaunch (experiment.launch, one namespace per run)
output: output/campaigns/arm_quick   # relative to the repository; --output overrides
jobs: 2                    # parallel runs; --jobs overrides
threads: 1                 # eqd_run --threads per run
presets: [me, as, deep_grid, eme]
seeds: 3                   # seeds 1..3 (or a list, e.g. [0, 4, 7])
set:                       # eqd_run --set keys applied to every run
  run.generations: 100
  algorithm.sampling_size: 256
tasks:
  arm_fitness_noise: {}
  arm_descriptor_noise: {}
