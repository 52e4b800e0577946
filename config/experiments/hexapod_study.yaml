# The robot study's budget on `hexapod` (config/campaigns/robots_study.yaml, docs/report_robots/),
# on MuJoCo, 1.6x faster than Bullet here (docs/tasks.md, "Costs"). Corrected definitions
# (docs/tasks.md) at a quarter of the spatial scale: 5 s episodes (250 controller steps, 10 gait
# periods) instead of 20 s, descriptor bounds [-0.5, 0.5] m instead of [-2, 2] m and descriptor
# noise 0.0125 m instead of 0.05 m, so noise and cells keep the authors' ratio (0.4 cell). About
# 0.12-0.17 s per rollout (one core, load 5): S = 256, 6 generations and R = 2 (the fitness noise is
# negligible against a sum of 250 terms and there is no reset noise) fit 5 seeds in about an hour.
task:
  simulator: mujoco
  episode_duration: 5.0      # s (authors' main.py: 1000 steps of 0.02 s = 20 s)
  position_bound: 0.5        # m (authors' hexapod_omni: 2)
  descriptor_noise: 0.0125   # m (the paper: 0.05 with bounds of 2 m)
algorithm:
  sampling_size: 256         # the paper: 1024
run:
  generations: 6             # 1,536 evaluations per run
  reevaluations: 2
  threads: 1
