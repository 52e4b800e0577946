# Planar 8-DoF arm, Gaussian noise sigma 0.05 on the end-effector descriptor: five times the paper's
# table value (arm_descriptor_noise, 0.01). An analysis script of the authors labels a 0.05 run
# "Arm Desc Noise" (docs/methods.md), so both levels are offered; with 16 x 16 cells of width
# 0.0625, sigma 0.05 is 0.8 of a cell, against 0.16 for the table's 0.01.
task:
  name: arm_descriptor_noise_005
  dofs: 8
  fitness_noise: 0.0
  descriptor_noise: 0.05     # standard deviation on each descriptor dimension
  cells_per_dimension: 16
  fitness_offset: 1.0        # QD-score offset (authors' code)
