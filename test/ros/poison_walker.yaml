# poisoned_simulator.test: a small EME walker run in which every genotype whose gene 0 exceeds 0.1
# raises a MuJoCo error (mju_error) inside its rollout (the test hook of make_experiment_task).
algorithm:
  sampling_size: 32
run:
  generations: 4
task:
  episode_length: 40
  debug_mujoco_error_above: 0.1
