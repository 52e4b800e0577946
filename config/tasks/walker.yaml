# Planar biped walker (urdf/walker.xml, Gym Walker2d dimensions), MLP controller, feet-contact
# descriptor. Uncertainty: the initial joint positions and velocities. These values equal the
# built-in defaults of the task; docs/mujoco_tasks.md explains each one.
task:
  name: walker
  model: walker.xml             # MJCF; relative names resolve in $EXTRACT_QD_URDF_DIR or the source urdf/
  episode_length: 250           # control steps (2 s); Gym's limit is 1000, shortened for cost (see docs)
  frame_skip: 4                 # physics steps of 0.002 s per control step (Gym): control dt 0.008 s
  hidden_layers: [8]            # MLP 17 -> 8 -> 6, tanh: 198 genes (the paper's 270 = [8, 8])
  initial_state_noise: 0.05     # U(-0.05, 0.05) added to every qpos and qvel at reset (paper)
  fitness_noise: 0.0            # sd of optional Gaussian noise on each fitness sample
  descriptor_noise: 0.0         # sd of optional Gaussian noise on each descriptor dimension
  forward_reward_weight: 1.0    # x velocity (m/s) per control step
  ctrl_cost_weight: 0.001       # minus this x sum of squared actions per control step (Gym)
  survival_reward: 1.0          # per control step ending healthy
  terminate_when_unhealthy: true
  healthy_z_min: 0.8            # torso height range (m) of the health condition (Gym)
  healthy_z_max: 2.0
  healthy_angle_max: 1.0        # |torso pitch| (rad) of the health condition (Gym)
  cells_per_dimension: 16       # 16 x 16 = 256 cells over the two feet-contact fractions in [0, 1]
  fitness_offset_per_step: 2.0  # QD-score offset = 2 x episode_length (see docs for the measurement)
  genotype_bound: 10.0          # variation clips every gene to [-10, 10]
