# Reduced budget of the paper's QD-RL study on `qdrl_walker` (overlay for `eqd_run --config` or
# experiment.launch config:=), for ME, PGA-ME and EPGA on 2 cores:
#   eqd_run --task qdrl_walker --algorithm epga --config config/experiments/qdrl_walker_reduced.yaml
# Kept from the paper: 128 evaluations per generation (EPGA: 96 offspring + 32 extracts), the
# (64, 64) controllers, 1000-step episodes. Reduced: the generation count, R, and TD3's steps
# per generation (only for the pga variation, through `for_variation`). Timings in
# docs/report_qdrl/README.md (made with the former task definitions). With the task as now defined
# (ReLU networks, Brax's joint-only initial noise): EPGA's first 3 generations (352 evaluations,
# TD3 included) took 7.4 s of CPU; later generations cost more as walkers stop falling.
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
