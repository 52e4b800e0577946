#!/usr/bin/env bash
# The README's demo command: installs dependencies, builds, then runs Extract-MAP-Elites on the
# noisy arm through ROS (one optimizer, two simulator nodes) and prints progress and the corrected
# QD-score. Extra arguments go to roslaunch, e.g. `bash scripts/demo.sh algorithm:=me workers:=4`.
set -euo pipefail
here="$(dirname "${BASH_SOURCE[0]}")"
bash "$here/install_deps.sh"
bash "$here/build.sh"
source "$here/env.sh"
set +u
source "$workspace/devel/setup.bash"
set -u
output="${EQD_DEMO_OUTPUT:-$repo/output/demo_eme_arm}"
# run_experiment exits with the optimizer's status (roslaunch alone exits 0 even when it failed).
status=0
"$repo/scripts/run_experiment" task:=arm_fitness_noise algorithm:=eme workers:=2 seed:=1 \
  generations:=1000 output_dir:="$output" exit_when_done:=true "$@" || status=$?
if [ "$status" -ne 0 ]; then
  echo "demo: the run failed (exit $status); see the log above and $output/status.json" >&2
  exit "$status"
fi
echo "demo: outputs in $output:"
cat "$output/summary.json"
