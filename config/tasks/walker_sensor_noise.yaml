# Walker with injected sensor and actuator noise (docs/noise.md): the paper's walker
# (config/tasks/walker.yaml, docs/tasks.md) whose closed-loop MLP reads noisy joint encoders, a
# noisy IMU and velocity estimate, drives motors with torque ripple and strength errors, walks on
# floors of varying friction with link masses that vary, and is scored from a motion-capture
# position. The initial-state noise of the walker stays. Every magnitude is "typical of" a
# sensor class, reasoned in docs/noise.md ("Named tasks"). Values equal the built-in defaults.
task:
  name: walker_sensor_noise
  model: walker.xml
  episode_length: 1000
  frame_skip: 4                 # control step 0.008 s (125 Hz)
  hidden_layers: [8, 8]
  hidden_activation: relu
  initial_state_noise: 0.05     # the walker's U(-0.05, 0.05) on joint angles and velocities (paper)
  fitness_noise: 0.0
  descriptor_noise: 0.0
  forward_reward_weight: 1.0
  ctrl_cost_weight: 0.001       # on the commanded actions
  survival_reward: 1.0
  terminate_when_unhealthy: true  # on the simulated torso (the world ends the trial, not a sensor)
  healthy_z_min: 0.7
  healthy_z_max: 2.0
  healthy_angle_max: 1.0
  cells_per_dimension: 16
  fitness_offset_per_step: 1.413
  genotype_bound: 10.0
  sensor_noise:
    joint_position: 0.0005        # rad per step: 12-bit magnetic encoder, LSB 2 pi / 4096 = 1.53 mrad, quantisation sd LSB / sqrt(12)
    joint_position_bias: 0.003    # rad per rollout: zero offset calibrated to ~2 LSB (our choice)
    joint_velocity: 0.08          # rad/s: finite difference of two such readings 0.008 s apart (sqrt(2) x 0.44 mrad / 0.008 s)
    orientation: 0.002            # rad per step, torso pitch: an MPU-6050-class attitude filter (our choice within its class)
    orientation_bias: 0.01        # rad per rollout: mounting and filter error, ~0.6 degrees (our choice)
    angular_velocity: 0.0007      # rad/s: gyro noise density 0.005 deg/s/sqrt(Hz) over the 62.5 Hz Nyquist band
    angular_velocity_bias: 0.001  # rad/s per rollout: residual bias after a start-up calibration (our choice)
    linear_velocity: 0.05         # m/s: an IMU + leg-kinematics velocity estimate (our choice)
    linear_velocity_bias: 0.01    # m/s per rollout (our choice)
    body_position: 0.002          # m, torso height from leg kinematics (our choice)
    body_position_bias: 0.005     # m per rollout (our choice)
    contact_flip: 0.02            # a thresholded foot-force reading chattering at touchdown and lift-off (our choice)
    actuator_torque: 1.0          # N m per step: 1 % of the 100 N m motors (gear 100), torque ripple of a current loop
    actuator_gain: 0.05           # per-rollout strength error of each motor, sd (torque-constant spread +-10 % at 2 sd)
    pose_measurement: tracking    # fitness reads x from a motion-capture system
    tracking_position: 0.0005     # m per reading: sub-millimetre, typical of marker-based motion capture
    friction_scale: [0.8, 1.2]    # factor on every friction coefficient per rollout, uniform (our choice)
    mass_scale: [0.95, 1.05]      # factor on each body's mass and inertia per rollout, uniform (our choice)
