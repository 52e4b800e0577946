# The paper's main study (Extract-QD paper, section "Experimental study of Extract-MAP-Elites",
# figures of corrected QD-score, average samples, archives and convergence): ME, ME-Sampling, AS,
# Deep-Grid, Adapt-ME and EME on the arm (fitness noise, descriptor noise), hexapod, walker and
# ant, sampling size S = 1024 for every method.
#
#   /usr/bin/python3 scripts/campaign.py config/campaigns/paper_main.yaml --jobs 2
#   bash scripts/report.sh output/campaigns/paper_main      # figures, p-values -> docs/report/
#
# Budgets. The paper gives S = 1024 and 10 replications but no generation count on this page; the
# arm runs use 1000 generations (1.02 M evaluations per run, about 1-2 s each here). The robot
# tasks simulate a rollout per evaluation (seconds to minutes of CPU per generation on this 2-core
# machine), so they run fewer generations and seeds, set by the overlays
# config/experiments/<task>_reduced.yaml that the hexapod and MuJoCo branches add (their
# generations and episode lengths are documented there); the seed counts below are what this
# machine can afford. A task whose config or overlay is missing on a checkout is refused, or
# recorded as not run with --skip-unavailable (so on a branch with the arm only:
#   /usr/bin/python3 scripts/campaign.py config/campaigns/paper_main.yaml --skip-unavailable --jobs 2).
#
# AS is undefined on hexapod and ant: their 1024 cells x depth 2 = 2048 extracts exceed S = 1024,
# eqd_run refuses the budget and the campaign records the run as undefined (blank in the paper).
name: paper_main
description: >-
  Extract-QD paper, main study: ME, ME-Sampling, AS, Deep-Grid, Adapt-ME, EME; arm tasks with
  10 seeds x 1000 generations of 1024 evaluations; robot tasks on reduced budgets.
runner: eqd_run
output: output/campaigns/paper_main
jobs: 2
threads: 1
presets: [me, me_sampling, as, deep_grid, adapt_me, eme]
seeds: 10
# The budget of the arm runs is set per task: a campaign-wide `set` would come after the robot
# tasks' overlays and silently give them the paper's full budget too.
tasks:
  arm_fitness_noise:
    set:
      algorithm.sampling_size: 1024   # S, as in the paper
      run.generations: 1000
    notes: ground-truth correction; 1000 generations x 1024 = 1.02 M evaluations per run
  arm_descriptor_noise:
    set:
      algorithm.sampling_size: 1024
      run.generations: 1000
    notes: ground-truth correction; 1000 generations x 1024 = 1.02 M evaluations per run
  hexapod:
    seeds: 3
    config: config/experiments/hexapod_reduced.yaml   # reduced generations (the overlay says how many)
    notes: 1024 cells; AS undefined; corrected with the overlay's re-evaluations per elite
  walker:
    seeds: 3
    config: config/experiments/walker_reduced.yaml
    notes: 256 cells; corrected with the overlay's re-evaluations per elite
  ant:
    seeds: 3
    config: config/experiments/ant_reduced.yaml
    notes: 1024 cells; AS undefined; corrected with the overlay's re-evaluations per elite
