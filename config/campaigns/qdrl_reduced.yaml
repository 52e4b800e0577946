# The paper's QD-RL study (ME, PGA-ME, EPGA at 128 evaluations per generation) on qdrl_walker
# (5 seeds) and qdrl_cheetah (3 seeds) at the reduced budgets of
# config/experiments/qdrl_*_reduced.yaml: 40 generations, R = 8, and TD3 with 100 critic steps
# per generation and 10 policy-gradient steps per child. qdrl_ant is left out (see its overlay).
#
#   /usr/bin/python3 scripts/campaign.py config/campaigns/qdrl_reduced.yaml --jobs 2
#   bash scripts/report.sh output/campaigns/qdrl_reduced docs/report_qdrl --reference epga
name: qdrl_reduced
description: >-
  Extract-QD paper, QD-RL study at a reduced budget: ME, PGA-ME and EPGA on qdrl_walker and
  qdrl_cheetah, 128 evaluations per generation.
runner: eqd_run
output: output/campaigns/qdrl_reduced
jobs: 2
threads: 1
presets: [me, pga_me, epga]
seeds: 5
tasks:
  qdrl_walker:
    config: config/experiments/qdrl_walker_reduced.yaml
    notes: 1024 cells, 1000-step episodes; corrected with 8 re-evaluations per elite
  qdrl_cheetah:
    seeds: 3
    config: config/experiments/qdrl_cheetah_reduced.yaml
    notes: 1024 cells, every rollout 1000 steps (no early termination); corrected with 8 re-evaluations per elite
