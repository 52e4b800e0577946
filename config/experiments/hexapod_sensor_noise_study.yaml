# The sensor-noise study's budget on `hexapod_sensor_noise` (config/campaigns/sensor_noise_study.yaml,
# docs/noise.md): the robot study's hexapod budget (config/experiments/hexapod_study.yaml) on the
# hexapod whose noise is the robot's own. MuJoCo (1.6x faster than Bullet here, docs/tasks.md),
# 5 s episodes (250 controller steps, 10 gait periods) instead of 20 s and descriptor bounds
# [-0.5, 0.5] m instead of [-2, 2] m, as the robot study. The sensor noise keeps the named task's
# magnitudes (per-step and per-rollout figures do not scale with the episode): in 5 s the
# odometry's velocity bias moves the final position by 0.025 m per axis (sd), 0.8 of a 0.031 m
# cell. No added fitness or descriptor noise (the named task's).
#
# Cost: motors and physics vary per sample, so every sample is a rollout (on `hexapod`, one per
# job): S = 256 x 6 generations = 1,536 rollouts, plus R = 2 re-evaluations per top-layer elite for
# the corrected archive, at about 0.09 s per 5 s rollout on one quiet core (0.12 s at load 5):
# 3-5 min per run, 25 runs in about 1-2 h with two free cores.
task:
  simulator: mujoco
  episode_duration: 5.0      # s (the named task and the authors: 20 s)
  position_bound: 0.5        # m (the named task and the authors: 2 m)
algorithm:
  sampling_size: 256         # the paper: 1024
run:
  generations: 6             # 1,536 evaluations per run (the robot study's)
  reevaluations: 2           # the robot study's
  threads: 1
