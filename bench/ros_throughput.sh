#!/usr/bin/env bash
# Evaluations per second through ROS (experiment.launch with 1, 2 and 4 simulator nodes) side by
# side with eqd_run on the same machine in the same run, and the optimizer's own time per
# generation. Usage: bench/ros_throughput.sh [GENERATIONS]  (default 1000). Needs a built workspace.
set -euo pipefail
here="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
source "$here/../scripts/env.sh"
set +u; source "$workspace/devel/setup.bash"; set -u
generations="${1:-1000}"
task=arm_fitness_noise
algorithm=eme
scratch="$(mktemp -d /tmp/eqd_ros_bench.XXXXXX)"
trap 'rm -rf "$scratch"' EXIT
json() { /usr/bin/python3 -c "import json,sys; print(json.load(open(sys.argv[1]))[sys.argv[2]])" "$1" "$2"; }

"$workspace/devel/lib/extract_qd/eqd_run" --task $task --algorithm $algorithm --seed 1 --generations "$generations" \
  --output "$scratch/inprocess" --quiet > /dev/null 2>&1
evals=$(json "$scratch/inprocess/summary.json" evaluations)
inproc_s=$(json "$scratch/inprocess/summary.json" optimisation_s)
inproc_rate=$(/usr/bin/python3 -c "print(f'{$evals/$inproc_s:.0f}')")
echo "figure ros_bench_inprocess_${algorithm}_evals_per_s $inproc_rate evals/s"
for workers in 1 2 4; do
  out="$scratch/ros_$workers"
  roslaunch extract_qd experiment.launch task:=$task algorithm:=$algorithm workers:=$workers seed:=1 \
    generations:="$generations" output_dir:="$out" > "$scratch/launch_$workers.log" 2>&1
  s=$(json "$out/summary.json" optimisation_s)
  busy=$(json "$out/summary.json" optimizer_busy_s)
  same=$(cmp -s "$out/archive.csv" "$scratch/inprocess/archive.csv" && echo 1 || echo 0)
  /usr/bin/python3 - "$evals" "$s" "$busy" "$inproc_rate" "$workers" "$generations" "$same" <<'PY'
import sys
evals, s, busy, inproc, workers, gens, same = float(sys.argv[1]), float(sys.argv[2]), float(sys.argv[3]), float(sys.argv[4]), sys.argv[5], float(sys.argv[6]), sys.argv[7]
rate = evals / s
print(f"figure ros_w{workers}_evals_per_s {rate:.0f} evals/s")
print(f"figure ros_w{workers}_vs_inprocess_rate_ratio {rate / inproc:.2f} x")
print(f"figure ros_w{workers}_optimizer_busy_per_generation_ms {1000 * busy / gens:.3f} ms")
print(f"figure ros_w{workers}_archive_identical_to_inprocess {same} bool")
PY
done
