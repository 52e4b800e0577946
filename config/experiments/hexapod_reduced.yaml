# Reduced hexapod budget for a wiring check on a small machine (overlay for eqd_run --config or
# experiment.launch config:=...). The paper's budget is S = 1024 samples per generation; here
# S = 64 and 5 generations, R = 32 re-evaluations per elite for the corrected archive. The task is
# unchanged (20 s episodes of 1000 controller steps; docs/tasks.md). A job is one rollout whatever
# its sample count (the simulation is deterministic, the noise is added per sample), so a
# generation costs 64 rollouts for ME and 16 + 24 = 40 for EME, at about 0.45 s (Bullet) or
# 0.32 s (MuJoCo) of one core per rollout. Measured wall times on this 2-core machine are in
# docs/hexapod.md ("Budgets").
algorithm:
  sampling_size: 64          # EME: 16 extracted elites + 24 offspring x 2 samples; ME: 64 offspring
run:
  generations: 5
  reevaluations: 32          # R: samples per elite for the corrected archive (one rollout each)
  threads: 2                 # eqd_run only; the nodes use their ~threads parameter
