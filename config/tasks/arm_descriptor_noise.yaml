# Planar 8-DoF arm, Gaussian noise on the end-effector descriptor.
task:
  name: arm_descriptor_noise
  dofs: 8
  fitness_noise: 0.0
  descriptor_noise: 0.01     # standard deviation on each descriptor dimension
  cells_per_dimension: 16
  fitness_offset: 1.0        # QD-score offset (authors' code)
