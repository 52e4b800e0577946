# The robot study's budget on `walker` (config/campaigns/robots_study.yaml, docs/report_robots/):
# the largest budget at which 5 seeds of the main methods (and the beyond-EME candidates) fit in
# about an hour of this 2-core machine. The task keeps every corrected definition (docs/tasks.md)
# but one: episodes of 250 control steps (2 s) instead of the authors' main.py default 1000,
# which would cost 4x (up to 117 ms per surviving rollout); the paper gives no episode length.
#   eqd_run --task walker --algorithm eme --config config/experiments/walker_study.yaml
# Measured: 4.8 ms per rollout of a random controller at 250 steps (random walkers fall early;
# surviving ones cost up to 6x that), one core, load average 5; an ME run of 20 generations took
# 10-16 min of wall time with two runs sharing the loaded cores, a 12-generation one 10 min, hence 8.
task:
  episode_length: 250        # control steps of 0.008 s (authors' main.py: 1000)
algorithm:
  sampling_size: 1024        # the paper's S: AS is defined (256 cells x depth 2 = 512 extracts)
run:
  generations: 8             # 8,192 evaluations per run (the paper: ~2000 generations)
  reevaluations: 16          # R for the corrected archive (the paper: 512)
  threads: 1
