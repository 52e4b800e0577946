# Planar biped walker (urdf/walker.xml, the benchmark Walker2d dimensions), MLP controller,
# feet-contact descriptor: the Extract-QD paper's main-study Walker as the authors' code defines it
# (Brax v1 walker2d_uni). Uncertainty: the initial joint angles and velocities. These values equal
# the built-in defaults of the task; docs/tasks.md gives the source of each one.
task:
  name: walker
  model: walker.xml             # MJCF; relative names resolve in $EXTRACT_QD_URDF_DIR or the source urdf/
  episode_length: 1000          # control steps (8 s): the authors' main.py default (the paper gives none)
  frame_skip: 4                 # physics steps of 0.002 s per control step: dt 0.008 s (Brax v1 walker2d)
  hidden_layers: [8, 8]         # MLP 17 -> 8 -> 8 -> 6: 270 genes (paper tables); [8] = 198 (authors' main.py "8")
  hidden_activation: relu       # hidden layers (QDax's MLP default); the output layer is tanh. Or tanh
  initial_state_noise: 0.05     # U(-0.05, 0.05) on the 6 joint angles and velocities (paper); Brax's default 0.005
  fitness_noise: 0.0            # sd of optional Gaussian noise on each fitness sample
  descriptor_noise: 0.0         # sd of optional Gaussian noise on each descriptor dimension
  forward_reward_weight: 1.0    # x velocity (m/s) per control step (Brax)
  ctrl_cost_weight: 0.001       # minus this x sum of squared actions per control step (Brax)
  survival_reward: 1.0          # per counted control step (Brax)
  terminate_when_unhealthy: true
  healthy_z_min: 0.7            # torso height range (m) of the health condition (Brax)
  healthy_z_max: 2.0
  healthy_angle_max: 1.0        # |torso pitch| (rad) of the health condition (Brax)
  cells_per_dimension: 16       # 16 x 16 = 256 cells over the two feet-contact fractions (paper)
  fitness_offset_per_step: 1.413  # QD-score offset = 1.413 x episode_length (authors' reward_offset)
  genotype_bound: 10.0          # variation clips every gene to [-10, 10] (ours; the authors do not clip)
