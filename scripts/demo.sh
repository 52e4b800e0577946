#!/usr/bin/env bash
# The README's demo command: installs dependencies, builds, runs Extract-MAP-Elites on the noisy arm
# and prints progress and the corrected QD-score. Extra arguments go to eqd_run.
set -euo pipefail
here="$(dirname "${BASH_SOURCE[0]}")"
bash "$here/install_deps.sh"
bash "$here/build.sh"
source "$here/env.sh"
source "$workspace/devel/setup.bash"
output="${EQD_DEMO_OUTPUT:-$repo/output/demo_eme_arm}"
"$workspace/devel/lib/extract_qd/eqd_run" --task arm_fitness_noise --algorithm eme --seed 1 \
  --generations 1000 --output "$output" "$@"
