# hexapod_reduced.yaml on MuJoCo, for roslaunch (which takes one overlay):
#   roslaunch extract_qd experiment.launch task:=hexapod config:=$(rospack find extract_qd)/config/experiments/hexapod_reduced_mujoco.yaml
# eqd_run can equally use --config hexapod_reduced.yaml --set task.simulator=mujoco.
# S = 64, 5 generations, R = 32; see hexapod_reduced.yaml and docs/hexapod.md.
algorithm:
  sampling_size: 64          # EME: 16 extracted elites + 24 offspring x 2 samples; ME: 64 offspring
run:
  generations: 5
  reevaluations: 32          # R: samples per elite for the corrected archive (one rollout each)
  threads: 2                 # eqd_run only; the nodes use their ~threads parameter
task:
  simulator: mujoco
