#!/usr/bin/env bash
# Evaluations per second through ROS (experiment.launch with 1, 2, 4 and 8 simulator nodes of one
# evaluation thread each) side by side with eqd_run on as many threads, on the same machine in the
# same run, and the optimizer's own time per generation; then the walker with 2 simulator nodes,
# with the default dispatch and with the work handed out as the workers answer.
# Usage: bench/ros_throughput.sh [GENERATIONS]  (arm generations, default 1000; the walker runs
# EQD_BENCH_WALKER_GENERATIONS, default 8, of S = 64). Needs a built workspace.
set -euo pipefail
here="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
source "$here/../scripts/env.sh"
set +u; source "$workspace/devel/setup.bash"; set -u
generations="${1:-1000}"
walker_generations="${EQD_BENCH_WALKER_GENERATIONS:-8}"
algorithm=eme
scratch="$(mktemp -d /tmp/eqd_ros_bench.XXXXXX)"
trap 'rm -rf "$scratch"' EXIT
json() { /usr/bin/python3 -c "import json,sys; print(json.load(open(sys.argv[1]))[sys.argv[2]])" "$1" "$2"; }

# One case: eqd_run with as many evaluation threads as the ROS run has worker threads (K workers x
# 1 thread), so a ratio compares transport, not thread counts, then the same run through ROS.
# Prints its figures under PREFIX; leaves the optimizer's work per generation (its own work, and its
# process's CPU time, network threads included) in $scratch/busy_PREFIX.
run_case() {  # PREFIX INPROCESS_FIGURE TASK WORKERS GENERATIONS [SAMPLING_SIZE REEVALUATIONS [LAUNCH_ARG...]]
  local prefix="$1" inproc_figure="$2" task="$3" workers="$4" gens="$5" sampling="${6:-}" reevals="${7:-}"
  shift $(($# < 7 ? $# : 7))
  local inproc="$scratch/inprocess_$prefix" out="$scratch/ros_$prefix"
  local extra=() launch_extra=()
  if [ -n "$sampling" ]; then
    extra=(--sampling-size "$sampling" --reevaluations "$reevals")
    launch_extra=(sampling_size:="$sampling" reevaluations:="$reevals")
  fi
  launch_extra+=("$@")
  "$workspace/devel/lib/extract_qd/eqd_run" --task "$task" --algorithm $algorithm --seed 1 --generations "$gens" \
    --threads "$workers" --output "$inproc" --quiet "${extra[@]}" > /dev/null 2>&1
  roslaunch extract_qd experiment.launch task:="$task" algorithm:=$algorithm workers:="$workers" seed:=1 \
    generations:="$gens" output_dir:="$out" image_every:=0 "${launch_extra[@]}" > "$scratch/launch_$prefix.log" 2>&1
  /usr/bin/python3 - "$inproc/summary.json" "$out/summary.json" "$prefix" "$inproc_figure" "$gens" \
    "$scratch/busy_$prefix" <<'PY'
import json, sys
inproc, ros = (json.load(open(p)) for p in sys.argv[1:3])
prefix, inproc_figure, gens, busy_file = sys.argv[3], sys.argv[4], float(sys.argv[5]), sys.argv[6]
inproc_rate = inproc['evaluations'] / inproc['optimisation_s']
rate = ros['evaluations'] / ros['optimisation_s']
busy_ms = 1000 * ros['optimizer_busy_s'] / gens
cpu_ms = 1000 * ros['optimizer_cpu_s'] / gens
open(busy_file, 'w').write('%r %r\n' % (busy_ms, cpu_ms))
print(f"figure {inproc_figure} {inproc_rate:.0f} evals/s")
print(f"figure {prefix}_evals_per_s {rate:.0f} evals/s")
print(f"figure {prefix}_vs_inprocess_rate_ratio {rate / inproc_rate:.2f} x")
print(f"figure {prefix}_optimizer_busy_per_generation_ms {busy_ms:.3f} ms")
print(f"figure {prefix}_optimizer_cpu_per_generation_ms {cpu_ms:.3f} ms")
PY
  local same
  same=$(cmp -s "$out/archive.csv" "$inproc/archive.csv" && echo 1 || echo 0)
  echo "figure ${prefix}_archive_identical_to_inprocess $same bool"
}

echo "bench/ros_throughput.sh: load before: $(uptime)" >&2
for workers in 1 2 4 8; do
  run_case "ros_w$workers" "ros_bench_inprocess_${algorithm}_${workers}_threads_evals_per_s" arm_fitness_noise \
    "$workers" "$generations"
done
/usr/bin/python3 - "$scratch/busy_ros_w1" "$scratch/busy_ros_w8" <<'PY'
import sys
one, eight = ([float(v) for v in open(p).read().split()] for p in sys.argv[1:3])
print(f"figure ros_optimizer_busy_per_generation_w8_vs_w1_ratio {eight[0] / one[0]:.2f} x")
print(f"figure ros_optimizer_cpu_per_generation_w8_vs_w1_ratio {eight[1] / one[1]:.2f} x")
PY
run_case ros_walker_w2 "ros_walker_bench_inprocess_${algorithm}_2_threads_evals_per_s" walker 2 \
  "$walker_generations" 64 4
# The same with the work handed out as the workers answer (smaller batches, at most 2 out per
# worker): what README "Slow evaluations" recommends for evaluations of uneven length.
run_case ros_walker_balanced_w2 "ros_walker_balanced_bench_inprocess_${algorithm}_2_threads_evals_per_s" walker 2 \
  "$walker_generations" 64 4 chunks_per_worker:=8 max_batches_in_flight:=2
echo "bench/ros_throughput.sh: load after: $(uptime)" >&2
