# Reduced budget of the paper's QD-RL study on `qdrl_ant` (overlay for `eqd_run --config` or
# experiment.launch config:=), for ME, PGA-ME and EPGA on 2 cores:
#   eqd_run --task qdrl_ant --algorithm epga --config config/experiments/qdrl_ant_reduced.yaml
# Kept from the paper: 128 evaluations per generation (EPGA: 96 offspring + 32 extracts), the
# (64, 64) controllers, 1000-step episodes. Reduced: the generation count, R, and TD3's steps
# per generation (only for the pga variation, through `for_variation`). Not run for the committed
# report: an ant rollout runs its 1000 steps unless the ant falls, which few do (about 0.23-0.29 s
# of one core each, docs/tasks.md). Measured with the task as now defined (Brax's joint-only
# initial noise, ReLU networks): EPGA's first 3 generations (352 evaluations, TD3 included, plus a
# one-sample correction of 77 elites) took 100 s of CPU, about 4 rollouts per CPU-second. The 10
# generations here (1,280 evaluations, then R = 8 samples of each of some 100 elites) are about
# 8 CPU-minutes: 4 minutes on two free cores.
algorithm:
  sampling_size: 128         # the paper's QD-RL budget per generation (ME's preset has 1024)
run:
  generations: 10            # including the random initial one: 1,280 evaluations (paper: far more)
  reevaluations: 8           # R: samples per elite for the corrected archive (paper: 512)
  threads: 2
for_variation:
  pga:
    algorithm:
      variation:
        policy_gradient:
          critic_training_steps: 100   # QDax: 300
          pg_training_steps: 10        # QDax: 100
