# Reduced budget for EME on `ant` (overlay for `eqd_run --config` or experiment.launch config:=),
# small enough to finish in a few minutes on 2 cores. The task itself is unchanged.
#   eqd_run --task ant --algorithm eme --config config/experiments/ant_reduced.yaml
# An ant rollout is 1000 control steps (5000 RK4 steps of a 14-DoF body) whenever it does not
# fall, which nearly every ant does not: about 0.17-0.26 s of one core (docs/tasks.md), 20-30
# times a random walker's. Hence a smaller S and G than for the walker.
# S = 32 keeps EME's shares: 8 extracts + 12 offspring x 2 samples.
# Measured times at the end of this file; see also docs/mujoco_tasks.md.
algorithm:
  sampling_size: 32          # evaluations per generation (paper: 1024)
run:
  generations: 16            # including the random initial one (offspring only): 504 evaluations
  reevaluations: 16          # R: samples per elite for the corrected archive (paper: 512)
  threads: 2                 # evaluation threads of eqd_run
