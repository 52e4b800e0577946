# The sensor-noise study (docs/noise.md): EME against ME, ME-Sampling, Deep-Grid and Adapt-ME on
# `hexapod_sensor_noise`, the paper's hexapod whose uncertainty comes from its servos, motors,
# floor, link masses and on-board odometry instead of Gaussian noise added to the final fitness
# and descriptor. 5 seeds at the robot study's hexapod budget (MuJoCo, S = 256, 6 generations, 5 s
# episodes, bounds +-0.5 m, R = 2; config/experiments/hexapod_sensor_noise_study.yaml gives it and
# its cost, about 1-2 h on two free cores). Its added-noise counterpart at the same budget is the
# `hexapod` row of config/campaigns/robots_study.yaml (docs/report_robots/). AS is left out: its
# whole-container extraction (1024 cells x depth 2) does not fit S = 256.
#
#   /usr/bin/python3 scripts/campaign.py config/campaigns/sensor_noise_study.yaml --jobs 2
#   bash scripts/report.sh output/campaigns/sensor_noise_study docs/report_sensor_noise
name: sensor_noise_study
description: >-
  Injected sensor and actuator noise: ME, ME-Sampling, Deep-Grid, Adapt-ME (sequential) and EME on
  hexapod_sensor_noise (MuJoCo, S = 256, 6 generations, 5 s episodes, bounds +-0.5 m, R = 2), 5 seeds.
task_definitions: >-
  docs/tasks.md's hexapod definition (in force since 2026-12-15, issue 18: fitness summed over
  every 0.02 s control step, episodes ended when the torso leaves 0.05-0.19 m, friction 0.6) with
  docs/noise.md's sensor and actuator noise in place of the added Gaussian noise.
runner: eqd_run
output: output/campaigns/sensor_noise_study
jobs: 2
threads: 1
presets: [me, me_sampling, deep_grid, adapt_me, eme]
seeds: 5
tasks:
  hexapod_sensor_noise:
    config: config/experiments/hexapod_sensor_noise_study.yaml
    notes: MuJoCo, S = 256, 6 generations, 5 s episodes, bounds +-0.5 m, R = 2; one rollout per sample
