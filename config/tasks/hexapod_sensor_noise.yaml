# Hexapod with injected sensor and actuator noise (docs/noise.md): the paper's hexapod task
# (config/tasks/hexapod.yaml, docs/tasks.md) whose uncertainty is the robot's own instead of
# Gaussian noise added to the final fitness and descriptor. Its servos miss their targets by a
# couple of encoder counts, its motors differ in strength, floor friction and link masses vary
# between trials, and its position and heading come from on-board odometry (leg-odometry velocity
# and a MEMS gyro), so their errors accumulate over the walk. The open-loop gait reads no sensor.
# Every magnitude is "typical of" a sensor class, reasoned in docs/noise.md ("Named tasks").
# These values equal the built-in defaults of the task. Because motors and physics vary per
# sample, a job costs one rollout per sample (the paper's hexapod: one per job).
task:
  name: hexapod_sensor_noise
  simulator: bullet          # bullet | mujoco: every key means the same on both
  urdf: ""
  fitness_noise: 0.0         # no added Gaussian noise: the noise below is the robot's (paper's hexapod: 0.05)
  descriptor_noise: 0.0      # (paper's hexapod: 0.05 m)
  episode_duration: 20.0     # s, 1000 controller steps, as the hexapod
  time_step: 0.001
  control_step: 0.02
  gait_period_steps: 25
  position_gain: 10.0
  velocity_gain: 0.1
  friction: 0.6              # nominal; varied per rollout by sensor_noise.friction_scale
  clip_targets: true
  terminate_when_unhealthy: true  # on the simulated torso height (the world ends the trial, not a sensor)
  healthy_z_min: 0.05
  healthy_z_max: 0.19
  position_bound: 2.0
  cells_per_dimension: 32
  genotype_bound: 3.0
  fitness_offset_per_step: 3.6
  sensor_noise:
    actuator_position: 0.003       # rad per step on each servo target: ~2 counts of a 12-bit servo encoder (2 pi / 4096 = 1.5 mrad)
    actuator_gain: 0.05            # per-rollout strength error of each motor, sd (torque-constant spread +-10 % at 2 sd)
    pose_measurement: odometry     # fitness and descriptor read the dead-reckoned pose
    linear_velocity: 0.02          # m/s per step, world x and y: a leg-odometry velocity estimate at 50 Hz (our choice)
    linear_velocity_bias: 0.005    # m/s per rollout: ~2.5 % of the 0.2 m/s tripod walk, foot slip (our choice)
    angular_velocity: 0.0005       # rad/s per step, yaw rate: MPU-6050-class gyro, 0.005 deg/s/sqrt(Hz) over 25 Hz
    angular_velocity_bias: 0.001   # rad/s per rollout: residual gyro bias after a start-up calibration (our choice)
    friction_scale: [0.8, 1.2]     # factor on the robot-floor friction per rollout, uniform (our choice)
    mass_scale: [0.95, 1.05]       # factor on each link's mass and inertia per rollout, uniform (our choice)
