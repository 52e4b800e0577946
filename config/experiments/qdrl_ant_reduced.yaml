# Reduced budget of the paper's QD-RL study on `qdrl_ant` (overlay for `eqd_run --config` or
# experiment.launch config:=), for ME, PGA-ME and EPGA on 2 cores:
#   eqd_run --task qdrl_ant --algorithm epga --config config/experiments/qdrl_ant_reduced.yaml
# Kept from the paper: 128 evaluations per generation (EPGA: 96 offspring + 32 extracts), the
# (64, 64) controllers, 1000-step episodes. Reduced: the generation count, R, and TD3's steps
# per generation (only for the pga variation, through `for_variation`). Timings in
# docs/report_qdrl/README.md. Not run for the committed report: MuJoCo steps the ant 6.7 times
# slower than the cheetah (docs/mujoco_tasks.md). Measured: EPGA's first 2 generations ran at
# 18-24 evaluations/s on 2 threads, so a run needs about 5 min of optimisation plus its correction.
algorithm:
  sampling_size: 128         # the paper's QD-RL budget per generation (ME's preset has 1024)
run:
  generations: 40            # including the random initial one: 5,120 evaluations (paper: far more)
  reevaluations: 8           # R: samples per elite for the corrected archive (paper: 512)
  threads: 2
for_variation:
  pga:
    algorithm:
      variation:
        policy_gradient:
          critic_training_steps: 100   # QDax: 300
          pg_training_steps: 10        # QDax: 100
