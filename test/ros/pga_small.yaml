# A PGA run small enough for a rostest: the walker with 4 hidden units and 40-step episodes, and
# a TD3 of one 32-unit critic layer. Used by pga_walker.test through ROS and through eqd_run. The
# TD3 keys sit in a `for_variation` section, so the test also shows the optimizer node applies it.
algorithm:
  sampling_size: 24          # epga: 6 extracts + 18 offspring
task:
  hidden_layers: [4]
  episode_length: 40
  cells_per_dimension: [5, 5]
run:
  reevaluations: 3
  threads: 2
for_variation:
  pga:
    algorithm:
      variation:
        policy_gradient:
          batch_size: 64
          replay_buffer_size: 20000
          critic_hidden_layers: [32]
          critic_training_steps: 10
          pg_training_steps: 4
