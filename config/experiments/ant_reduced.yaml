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

# Measured (seed 0, this 2-core machine shared with other sessions, load average 6-8):
#   eqd_run: 242 s wall, 120 s CPU. Corrected QD-score 7,736.65 (R = 16; 2 of 1024 cells; max
#   fitness 875.15); illusory 17,795.00 (5 cells). At this budget only the central 1.875 m cells
#   fill: the fitness rewards standing still, and the descriptor bounds are the authors' [-30, 30] m.
