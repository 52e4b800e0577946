#pragma once
// Resource limits checked before anything is allocated: a configuration that would need more
// memory, threads or genes than the machine can give is refused with the key and the numbers
// (eqd_run, the optimizer node and eqd_replay all compose experiments through these checks).
#include <yaml-cpp/yaml.h>

#include <cstdint>

namespace eqd {

struct Experiment;

struct ResourceLimits {
  std::uint64_t memory_bytes = 0;  // what one run may plan to hold: 80% of physical memory, or EQD_MEMORY_LIMIT_MB
  std::uint64_t max_threads = 0;   // evaluation threads: max(64, 16 per core)
  std::uint64_t max_genes = 10000000;
  std::uint64_t max_cells = 1ULL << 32;
};

// This machine's limits (EQD_MEMORY_LIMIT_MB, when set to a positive integer, replaces the memory figure).
ResourceLimits machine_limits();

// Checks the raw tree before the task is built: keys that size what the task allocates while it
// is constructed (task.dofs, task.hidden_layers, task.cells_per_dimension), and run.threads.
// Throws std::invalid_argument naming the key and the numbers.
void check_raw_limits(const YAML::Node& root, const ResourceLimits& limits);

// Checks a composed experiment (its task built, nothing else): the archive at full depth with
// full sample buffers, one generation's jobs and results, the corrected archive's re-evaluations.
void check_experiment_limits(const Experiment& experiment, const ResourceLimits& limits);

// Bytes as "1.2 GB" for messages.
std::string human_bytes(long double bytes);

}  // namespace eqd
