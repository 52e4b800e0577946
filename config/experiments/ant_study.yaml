# The robot study's budget on `ant` (config/campaigns/robots_study.yaml, docs/report_robots/).
# Corrected definitions (docs/tasks.md) but a quarter of the spatial scale: episodes of 250
# control steps (12.5 s) instead of 1000 (50 s; the paper gives none), and the descriptor bounds
# scaled with them, [-7.5, 7.5] m instead of [-30, 30] m, so the cells keep their share of the
# distances an ant covers. 46 ms per rollout at 250 steps (one core, load 5): S = 256 keeps 5
# seeds of the main methods within about an hour (AS is undefined at any S below 2048).
task:
  episode_length: 250        # control steps of 0.05 s (authors' main.py: 1000)
  position_bound: 7.5        # m (authors' ant_omni: 30 for 1000 steps)
algorithm:
  sampling_size: 256         # the paper: 1024
run:
  generations: 12            # 3,072 evaluations per run
  reevaluations: 16
  threads: 1
