# The robot part of the paper's main study (docs/report_robots/): ME, ME-Sampling, AS, Deep-Grid,
# Adapt-ME (sequential, as the paper ran it) and EME, plus the beyond-EME candidate EME-Gated on the walker,
# 5 seeds, at the largest budgets that fit a few hours on this 2-core machine. Each overlay
# (config/experiments/<task>_study.yaml) gives its budget, its departures from the task
# definitions and the cost it was chosen from. The paper's full budget (S = 1024, 10 seeds, 2000
# walker and 3000 ant and hexapod generations, R = 512) needs about 0.6-4.3 k (walker), 8.7 k (ant)
# and 18 k (hexapod on MuJoCo) core-hours on this kind of machine: config/campaigns/
# paper_robots_full.yaml gives the arithmetic and the Slurm commands that run it on a cluster.
#
#   /usr/bin/python3 scripts/campaign.py config/campaigns/robots_study.yaml --jobs 2
#   bash scripts/report.sh output/campaigns/robots_study docs/report_robots
name: robots_study
description: >-
  Extract-QD paper, main study on the robots at reduced budgets: ME, ME-Sampling, AS, Deep-Grid,
  Adapt-ME, EME (and EME-Gated on the walker), 5 seeds.
task_definitions: >-
  docs/tasks.md's definitions (in force since 2026-12-15, issue 18): the hexapod's fitness summed
  over every 0.02 s control step, episodes ended when the torso leaves 0.05-0.19 m, friction 0.6;
  walker and ant MLPs with ReLU hidden layers and a tanh output, 1000-step episodes, initial noise
  on the joint angles and velocities only; the ant observed with x, y (29 entries, the paper's table).
runner: eqd_run
output: output/campaigns/robots_study
jobs: 2
threads: 1
presets: [me, me_sampling, as, deep_grid, adapt_me, eme]
seeds: 5
tasks:
  walker:
    config: config/experiments/walker_study.yaml
    presets: [me, me_sampling, as, deep_grid, adapt_me, eme, eme_gated]
    notes: S = 1024, 8 generations, 250-step episodes, R = 16
  ant:
    config: config/experiments/ant_study.yaml
    notes: S = 256, 12 generations, 250-step episodes, bounds +-7.5 m, R = 16; AS undefined
  hexapod:
    config: config/experiments/hexapod_study.yaml
    notes: MuJoCo, S = 256, 6 generations, 5 s episodes, bounds +-0.5 m, R = 2; AS undefined
