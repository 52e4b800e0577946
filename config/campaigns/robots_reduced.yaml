# The robot part of the paper's main study at the reduced budgets of config/experiments/ (one
# rollout per evaluation makes the paper's S = 1024 x 1000 generations cluster-scale here).
# Budgets come from the overlays: hexapod S = 64, 20 generations, R = 32; walker S = 128,
# 100 generations, R = 16; ant S = 64, 50 generations, R = 16. At these small S, AS is refused
# on all three (C x 2 extracts exceed S), not only on hexapod and ant as at S = 1024.
#
#   /usr/bin/python3 scripts/campaign.py config/campaigns/robots_reduced.yaml --jobs 2
#   bash scripts/report.sh output/campaigns/robots_reduced
name: robots_reduced
description: >-
  Extract-QD paper, main study, robot tasks at reduced budgets: ME, ME-Sampling, AS, Deep-Grid,
  Adapt-ME, EME on hexapod (Bullet), walker and ant (MuJoCo).
runner: eqd_run
output: output/campaigns/robots_reduced
jobs: 2
threads: 1
presets: [me, me_sampling, as, deep_grid, adapt_me, eme]
seeds: 2
tasks:
  hexapod:
    config: config/experiments/hexapod_reduced.yaml
    notes: 1024 cells, Bullet; corrected with 32 re-evaluations per elite
  walker:
    config: config/experiments/walker_reduced.yaml
    notes: 256 cells; corrected with 16 re-evaluations per elite
  ant:
    seeds: 1
    config: config/experiments/ant_reduced.yaml
    notes: 1024 cells; corrected with 16 re-evaluations per elite; one seed (about 3 min a run here)
