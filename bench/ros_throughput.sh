#!/usr/bin/env bash
# Evaluations per second through ROS (experiment.launch with 1, 2 and 4 simulator nodes of one
# evaluation thread each) side by side with eqd_run on as many threads, on the same machine in the
# same run, and the optimizer's own time per generation. Usage: bench/ros_throughput.sh [GENERATIONS]  (default 1000). Needs a built workspace.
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

# eqd_run with as many evaluation threads as the ROS run has worker threads (K workers x 1 thread),
# so a ratio compares transport, not thread counts.
inprocess_rate() {  # THREADS -> evaluations per second (optimisation time)
  local out="$scratch/inprocess_$1"
  "$workspace/devel/lib/extract_qd/eqd_run" --task $task --algorithm $algorithm --seed 1 --generations "$generations" \
    --threads "$1" --output "$out" --quiet > /dev/null 2>&1
  /usr/bin/python3 -c "import json,sys; d=json.load(open(sys.argv[1])); print(f\"{d['evaluations']/d['optimisation_s']:.0f}\")" "$out/summary.json"
}
mkdir -p "$scratch"
evals=""
for workers in 1 2 4; do
  inproc_rate=$(inprocess_rate "$workers")
  echo "figure ros_bench_inprocess_${algorithm}_${workers}_threads_evals_per_s $inproc_rate evals/s"
  evals=$(json "$scratch/inprocess_$workers/summary.json" evaluations)
  out="$scratch/ros_$workers"
  roslaunch extract_qd experiment.launch task:=$task algorithm:=$algorithm workers:=$workers seed:=1 \
    generations:="$generations" output_dir:="$out" > "$scratch/launch_$workers.log" 2>&1
  s=$(json "$out/summary.json" optimisation_s)
  busy=$(json "$out/summary.json" optimizer_busy_s)
  same=$(cmp -s "$out/archive.csv" "$scratch/inprocess_$workers/archive.csv" && echo 1 || echo 0)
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
