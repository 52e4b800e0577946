# Planar 8-DoF arm, Gaussian noise on fitness. Noise-free ground truth is used for the
# corrected archive. These values equal the built-in defaults of the task.
task:
  name: arm_fitness_noise
  dofs: 8                    # genes in [0, 1], one per joint
  fitness_noise: 0.1         # standard deviation added to each fitness sample
  descriptor_noise: 0.0      # standard deviation added to each descriptor dimension
  cells_per_dimension: 16    # 16 x 16 = 256 cells over the end-effector position
  fitness_offset: 1.2        # QD-score offset, 1 + 2 x fitness_noise (authors' code)
