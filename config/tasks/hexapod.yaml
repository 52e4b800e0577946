# Hexapod (Extract-QD paper, Table of tasks): 24 genes (amplitude and phase of periodic joint
# targets), fitness = minus the direction error, descriptor = final (x, y) position, 32 x 32 cells,
# Gaussian noise sigma 0.05 on fitness and on each descriptor dimension. No ground truth: corrected
# archives use run.reevaluations samples per elite. See docs/hexapod.md. These values equal the
# built-in defaults of the task.
task:
  name: hexapod
  simulator: bullet          # bullet (btMultiBody built from the URDF) | mujoco (MJCF generated from the URDF)
  urdf: ""                   # robot file; "" = $EXTRACT_QD_URDF_DIR/hexapod.urdf, else the package's urdf/hexapod.urdf
  fitness_noise: 0.05        # standard deviation added to each fitness sample (rad)
  descriptor_noise: 0.05     # standard deviation added to each descriptor dimension (descriptor units, [0, 1])
  episode_duration: 3.0      # s of simulated time per rollout (75 controller steps, 3 gait cycles)
  time_step: 0.001           # s, physics step of both simulators
  control_step: 0.04         # s per controller step; targets are held in between (25 Hz)
  gait_period_steps: 25      # controller steps per gait cycle: sin(2 pi k / 25 + phase pi) (authors' code) -> 1 s
  position_gain: 20.0        # kp of the joint servos, N m / rad; torque clamped to the URDF effort limit
  velocity_gain: 0.1         # kd of the joint servos, N m s / rad
  friction: 1.0              # Coulomb friction coefficient between feet (any part) and ground
  position_range: 0.75       # m: final x and y in [-0.75, 0.75] map linearly to descriptor [0, 1] (clipped)
  cells_per_dimension: 32    # 32 x 32 = 1024 cells
  fitness_offset: 3.241592653589793  # QD-score offset: pi (worst error) + 2 x fitness_noise, as the arm's 1 + 2 sigma
