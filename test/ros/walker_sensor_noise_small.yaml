# sensor_noise_tasks.test: walker_sensor_noise at a wiring-check budget (100-step episodes).
task:
  episode_length: 100
algorithm:
  sampling_size: 64
run:
  generations: 3
  reevaluations: 2
