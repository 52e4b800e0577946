# Ant with injected sensor and actuator noise (docs/noise.md): the paper's omnidirectional ant
# (config/tasks/ant.yaml, docs/tasks.md) whose MLP reads noisy encoders, IMU and position, whose
# motors have torque ripple and strength errors, on floors of varying friction with varying link
# masses, and whose final position (the descriptor) is dead-reckoned: a 60 m x 60 m arena has no
# motion capture. Every magnitude is "typical of" a sensor class (docs/noise.md, "Named tasks").
# Values equal the built-in defaults.
task:
  name: ant_sensor_noise
  model: ant.xml
  episode_length: 1000
  frame_skip: 5                 # control step 0.05 s (20 Hz)
  hidden_layers: [8]
  hidden_activation: relu
  observe_xy: true
  initial_state_noise: 0.1      # the ant's U(-0.1, 0.1) (paper)
  fitness_noise: 0.0
  descriptor_noise: 0.0
  forward_reward_weight: 0.0
  ctrl_cost_weight: 0.5         # on the commanded actions
  contact_cost_weight: 0.0
  survival_reward: 1.0
  terminate_when_unhealthy: true
  healthy_z_min: 0.2
  healthy_z_max: 1.0
  position_bound: 30.0
  cells_per_dimension: 32
  fitness_offset_per_step: 3.0
  genotype_bound: 10.0
  sensor_noise:
    joint_position: 0.0005        # rad: 12-bit magnetic encoder quantisation (as the walker)
    joint_position_bias: 0.003    # rad per rollout (our choice)
    joint_velocity: 0.0125        # rad/s: that encoder differenced over the 0.05 s step
    orientation: 0.002            # rad per axis, attitude filter (our choice within the MPU-6050 class)
    orientation_bias: 0.01        # rad per axis per rollout (our choice)
    angular_velocity: 0.0003      # rad/s: 0.005 deg/s/sqrt(Hz) over the 10 Hz Nyquist band
    angular_velocity_bias: 0.001  # rad/s per rollout (our choice)
    linear_velocity: 0.05         # m/s: IMU + kinematics velocity estimate (our choice)
    linear_velocity_bias: 0.01    # m/s per rollout (our choice)
    body_position: 0.002          # m on the observed x, y, z (our choice)
    body_position_bias: 0.005     # m per rollout (our choice)
    actuator_torque: 1.5          # N m per step: 1 % of the 150 N m motors (gear 150)
    actuator_gain: 0.05           # per-rollout strength error of each motor, sd
    pose_measurement: odometry    # the descriptor reads the dead-reckoned final (x, y)
    friction_scale: [0.8, 1.2]    # (our choice)
    mass_scale: [0.95, 1.05]      # (our choice)
