# The paper's QD-RL study (docs/report_qdrl/): ME, PGA-ME and EPGA on the QD-RL cheetah, the
# cheapest QD-RL task, 5 seeds, at the largest budget that fits a few hours on this 2-core
# machine (config/experiments/qdrl_cheetah_study.yaml gives it and its cost), with the presets'
# policy-gradient settings and the corrected task definitions (docs/tasks.md).
#
#   /usr/bin/python3 scripts/campaign.py config/campaigns/qdrl_study.yaml --jobs 2
#   bash scripts/report.sh output/campaigns/qdrl_study docs/report_qdrl --reference epga
name: qdrl_study
description: >-
  Extract-QD paper, QD-RL study: ME, PGA-ME and EPGA on qdrl_cheetah, 128 evaluations per
  generation, 30 generations, the presets' TD3 settings, 5 seeds.
task_definitions: >-
  docs/tasks.md's QD-RL definitions (in force since 2026-12-15, issue 18): actor MLP (64, 64)
  with ReLU hidden layers and a tanh output, the cheetah observed without its x position (18
  entries), 1000-step episodes, U(-0.1, 0.1) initial noise on the joint angles and velocities only.
runner: eqd_run
output: output/campaigns/qdrl_study
jobs: 2
threads: 1
presets: [me, pga_me, epga]
seeds: 5
tasks:
  qdrl_cheetah:
    config: config/experiments/qdrl_cheetah_study.yaml
    notes: 1024 cells, 1000-step episodes, S = 128, 30 generations, R = 16
