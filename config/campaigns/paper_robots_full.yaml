# The robot part of the paper's main study at the paper's budget, for a cluster (not for this
# 2-core machine): S = 1024, 10 replications, R = 512, the task definitions of docs/tasks.md
# unchanged (1000-step walker and ant episodes, 20 s hexapod episodes), and the generation counts
# of the authors' plotting configuration (analysis/config.py, env_max_xaxis: walker2d_uni 2000,
# ant_omni and hexapod 3000; the paper gives none).
#
# Core-hours on this kind of machine, from the measured cost per rollout (docs/tasks.md, "Costs";
# one core, loaded machine) times S x generations x runs, plus R = 512 re-evaluations of up to
# C cells per run for the corrected archive:
#   walker:  8.4 ms (random) to 117 ms (surviving) per rollout; 6 methods x 10 seeds x 2000 x 1024
#            = 123 M rollouts, 0.3-4.0 k core-hours, + up to 256 x 512 x 60 runs correction
#            (0.3 k core-hours at 117 ms)
#   ant:     173 ms; 5 defined methods x 10 x 3000 x 1024 = 154 M rollouts, 7.4 k core-hours,
#            + 1024 x 512 x 50 x 173 ms = 1.3 k core-hours
#   hexapod: 364 ms (MuJoCo; Bullet 573 ms); 5 x 10 x 3000 x 1024 = 154 M rollouts, 15.5 k
#            core-hours (24 k on Bullet), + 1024 x 512 x 50 x 364 ms = 2.7 k core-hours
# One hexapod run is about 310 core-hours (an ant run 150), so give each run several threads:
# with --threads 8 a run takes about 40 h (ant 20 h). Adapt-ME's sequential rounds evaluate one
# rollout or one cell at a time and gain little from threads: its hexapod runs take about 300 h.
#
#   /usr/bin/python3 scripts/campaign.py config/campaigns/paper_robots_full.yaml --backend slurm \
#       --partition <partition> --time 5-00:00:00 --mem 4G --threads 8 --no-wait
#   /usr/bin/python3 scripts/campaign.py config/campaigns/paper_robots_full.yaml --backend slurm --collect
#   bash scripts/report.sh output/campaigns/paper_robots_full docs/report_robots_full
name: paper_robots_full
description: >-
  Extract-QD paper, main study on the robots at the paper's budget: ME, ME-Sampling, AS,
  Deep-Grid, Adapt-ME, EME; S = 1024, 10 seeds, R = 512.
task_definitions: >-
  docs/tasks.md's definitions (in force since 2026-12-15, issue 18), unchanged.
runner: eqd_run
output: output/campaigns/paper_robots_full
jobs: 2
threads: 1
presets: [me, me_sampling, as, deep_grid, adapt_me, eme]
seeds: 10
set:
  algorithm.sampling_size: 1024
  run.reevaluations: 512
tasks:
  walker:
    set: {run.generations: 2000}
  ant:
    set: {run.generations: 3000}
  hexapod:
    set: {run.generations: 3000, task.simulator: mujoco}
