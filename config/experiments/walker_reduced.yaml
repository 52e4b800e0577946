# Reduced budget for EME on `walker` (overlay for `eqd_run --config` or experiment.launch config:=),
# small enough to finish in a few minutes on 2 cores. The task itself is unchanged.
#   eqd_run --task walker --algorithm eme --config config/experiments/walker_reduced.yaml
# The paper's budget is S = 1024 evaluations per generation and R = 512; this file keeps EME's
# shares (25% extracts, offspring at N = 2) at S = 128: 32 extracts + 48 offspring x 2 samples.
# Measured times at the end of this file; see also docs/mujoco_tasks.md.
algorithm:
  sampling_size: 128         # evaluations per generation (paper: 1024)
run:
  generations: 100           # including the random initial one (offspring only): 12,768 evaluations
  reevaluations: 16          # R: samples per elite for the corrected archive (paper: 512)
  threads: 2                 # evaluation threads of eqd_run

# Measured with the current definitions (1000-step episodes, [8, 8] ReLU network; seed 0, this
# 2-core machine shared with other sessions, load average 3-5):
#   eqd_run: 212 s wall, 153 s CPU. Corrected QD-score 182,263.34 (R = 16; coverage 44.9%, 115 of
#   256 cells; max fitness 347.46); illusory QD-score 354,863.49 (coverage 85.9%).
