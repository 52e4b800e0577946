# sensor_noise_tasks.test: hexapod_sensor_noise at a wiring-check budget (MuJoCo, 1 s episodes).
task:
  simulator: mujoco
  episode_duration: 1.0
algorithm:
  sampling_size: 64
run:
  generations: 3
  reevaluations: 2
