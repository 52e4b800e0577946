# Hexapod (Extract-QD paper, tables of tasks): 24 genes (amplitude and phase of periodic joint
# targets), fitness = minus the direction error summed over every controller step, descriptor =
# final (x, y) position in [-2, 2] m, 32 x 32 cells, Gaussian noise sigma 0.05 on the fitness and
# on each descriptor coordinate (m). No ground truth: corrected archives use run.reevaluations
# samples per elite. These values equal the built-in defaults of the task; docs/tasks.md gives
# the source of each, docs/hexapod.md the robot and the formulas.
task:
  name: hexapod
  simulator: bullet          # bullet (btMultiBody built from the URDF) | mujoco (MJCF generated from the URDF)
  urdf: ""                   # robot file; "" = $EXTRACT_QD_URDF_DIR/hexapod.urdf, else the package's urdf/hexapod.urdf
  fitness_noise: 0.05        # sd of the Gaussian noise on each fitness sample (paper: N(0, 0.05))
  descriptor_noise: 0.05     # sd on each descriptor coordinate, in metres (paper; authors' desc_std on x, y)
  episode_duration: 20.0     # s per rollout: 1000 controller steps (authors' main.py --episode-length 1000)
  time_step: 0.001           # s, physics step of both simulators (ours: stability of the servos)
  control_step: 0.02         # s per controller step (authors' Brax hexapod dt 0.02); targets are held in between
  gait_period_steps: 25      # controller steps per gait cycle: sin(2 pi k / 25 + phase pi) (authors' code) -> 0.5 s
  position_gain: 10.0        # kp of the joint servos, N m / rad; torque clamped to the URDF effort limit (ours)
  velocity_gain: 0.1         # kd of the joint servos, N m s / rad (ours)
  friction: 0.6              # Coulomb friction between the robot and the ground (authors' Brax config)
  clip_targets: true         # clip targets to +-pi/8 (joint 1) and +-pi/4 (joints 2, 3), as Brax's angle actuators do
  terminate_when_unhealthy: true  # end the episode when the torso leaves [healthy_z_min, healthy_z_max] (authors)
  healthy_z_min: 0.05        # m, torso height (authors' Hexapod.step)
  healthy_z_max: 0.19        # m
  position_bound: 2.0        # m: final x and y clipped to [-2, 2], the descriptor bounds (authors' hexapod_omni)
  cells_per_dimension: 32    # 32 x 32 = 1024 cells (paper)
  genotype_bound: 3.0        # variation clips genes to [-3, 3] (authors' min/max genotype); initial genes U(-1, 1)
  fitness_offset_per_step: 3.6  # QD-score offset = 3.6 x controller steps (authors' reward_offset hexapod_omni)
