# Reduced budget for EME on `ant` (overlay for `eqd_run --config` or experiment.launch config:=),
# small enough to finish in a few minutes on 2 cores. The task itself is unchanged.
#   eqd_run --task ant --algorithm eme --config config/experiments/ant_reduced.yaml
# An ant rollout costs 4-5 times a walker one (1250 RK4 steps of a 14-DoF body when it survives
# the 250 control steps, which the fittest ants do), so S and G are smaller than for the walker.
# S = 64 keeps EME's shares: 16 extracts + 24 offspring x 2 samples.
# Measured times at the end of this file; see also docs/mujoco_tasks.md.
algorithm:
  sampling_size: 64          # evaluations per generation (paper: 1024)
run:
  generations: 50            # including the random initial one (offspring only): 3,184 evaluations
  reevaluations: 16          # R: samples per elite for the corrected archive (paper: 512)
  threads: 2                 # evaluation threads of eqd_run

# Measured (seed 0, this 2-core machine shared with other sessions, load average 4.5-5):
#   eqd_run: 180 s wall, 148 s CPU; experiment.launch workers:=2: 169 s, archive byte-identical.
#   Corrected QD-score 1,935.92 (R = 16; 2 of 1024 cells; max fitness 218.22); illusory
#   6,234.67 (7 cells). At this budget only the central 1.875 m cells fill: the fitness rewards
#   standing still, and the descriptor bounds are QDax's [-30, 30] m.
