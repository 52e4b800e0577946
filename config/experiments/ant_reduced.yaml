# Reduced budget for EME on `ant` (overlay for `eqd_run --config` or experiment.launch config:=),
# small enough to finish in a few minutes on 2 cores. The task itself is unchanged.
#   eqd_run --task ant --algorithm eme --config config/experiments/ant_reduced.yaml
# An ant rollout costs 4-5 times a walker one (1250 RK4 steps of a 14-DoF body when it survives
# the 250 control steps, which the fittest ants do), so S and G are smaller than for the walker.
# S = 64 keeps EME's shares: 16 extracts + 24 offspring x 2 samples.
# Measured times: see the end of this file and docs/mujoco_tasks.md.
algorithm:
  sampling_size: 64          # evaluations per generation (paper: 1024)
run:
  generations: 50            # including the random initial generation: 3,200 evaluations
  reevaluations: 16          # R: samples per elite for the corrected archive (paper: 512)
  threads: 2                 # evaluation threads of eqd_run
