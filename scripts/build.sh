#!/usr/bin/env bash
# Builds the package in a catkin workspace ($EQD_WORKSPACE, default .workspace/ in the repository).
set -euo pipefail
source "$(dirname "${BASH_SOURCE[0]}")/env.sh"
mkdir -p "$workspace/src"
ln -sfn "$repo" "$workspace/src/extract_qd"
# The example task plugin is a package of its own (catkin does not look inside another package).
ln -sfn "$repo/examples/task_plugin" "$workspace/src/eqd_task_plugin_example"
cd "$workspace"
jobs="${EQD_JOBS:-$(nproc)}"
catkin_make --force-cmake -DCMAKE_BUILD_TYPE=Release -j"$jobs" "$@" > "$workspace/build.log" 2>&1 || {
  tail -n 60 "$workspace/build.log"
  echo "build.sh: catkin_make failed; full log in $workspace/build.log" >&2
  exit 1
}
echo "build.sh: built in $workspace (log: $workspace/build.log)"
