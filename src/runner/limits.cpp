#include "extract_qd/runner/limits.hpp"

#include <unistd.h>

#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <initializer_list>
#include <utility>
#include <stdexcept>
#include <string>
#include <thread>

#include "extract_qd/runner/experiment.hpp"

namespace eqd {

namespace {

std::string number(long double v) {
  char buffer[48];
  if (v < 1e15L && v == static_cast<long double>(static_cast<unsigned long long>(v)))
    std::snprintf(buffer, sizeof(buffer), "%llu", static_cast<unsigned long long>(v));
  else
    std::snprintf(buffer, sizeof(buffer), "%.3Lg", v);
  return buffer;
}

// A YAML scalar as a non-negative number, if it is one (the parsers report other errors later).
bool as_number(const YAML::Node& node, long double& out) {
  if (!node || !node.IsScalar()) return false;
  const std::string text = node.as<std::string>();
  char* end = nullptr;
  const long double v = std::strtold(text.c_str(), &end);
  if (text.empty() || !end || *end != '\0' || !(v >= 0)) return false;
  out = v;
  return true;
}

std::uint64_t cores() {
  const unsigned hw = std::thread::hardware_concurrency();
  return hw == 0 ? 1 : hw;
}

}  // namespace

std::string human_bytes(long double bytes) {
  const char* units[] = {"bytes", "kB", "MB", "GB", "TB", "PB", "EB"};
  int u = 0;
  while (bytes >= 1000.0L && u < 6) {
    bytes /= 1000.0L;
    ++u;
  }
  char buffer[48];
  std::snprintf(buffer, sizeof(buffer), u == 0 ? "%.0Lf %s" : "%.1Lf %s", bytes, units[u]);
  return buffer;
}

ResourceLimits machine_limits() {
  ResourceLimits l;
  const long pages = ::sysconf(_SC_PHYS_PAGES);
  const long page = ::sysconf(_SC_PAGE_SIZE);
  const long double physical = pages > 0 && page > 0 ? static_cast<long double>(pages) * page : 8e9L;
  l.memory_bytes = static_cast<std::uint64_t>(0.8L * physical);
  if (const char* env = std::getenv("EQD_MEMORY_LIMIT_MB"); env && *env) {
    char* end = nullptr;
    const unsigned long long mb = std::strtoull(env, &end, 10);
    if (end && *end == '\0' && mb > 0) l.memory_bytes = mb * 1000000ULL;
  }
  l.max_threads = std::max<std::uint64_t>(64, 16 * cores());
  return l;
}

void check_raw_limits(const YAML::Node& root, const ResourceLimits& limits) {
  const YAML::Node& tree = root;  // const lookups never insert keys
  const YAML::Node run = tree["run"];
  long double v = 0;
  if (run && run.IsMap() && as_number(run["threads"], v) && v > static_cast<long double>(limits.max_threads))
    throw std::invalid_argument("config key 'run.threads' = " + number(v) + " exceeds " +
                                std::to_string(limits.max_threads) + " evaluation threads (16 per core on this " +
                                std::to_string(cores()) +
                                "-core machine, at least 64): each thread holds its own "
                                "simulator; use 0 for one per core");
  const YAML::Node task = tree["task"];
  if (!task || !task.IsMap()) return;
  for (const char* key : {"dofs", "genotype_size"})  // the arm's joints; an external task's genes
    if (as_number(task[key], v) && v > static_cast<long double>(limits.max_genes))
      throw std::invalid_argument("config key 'task." + std::string(key) + "' = " + number(v) + " asks for " +
                                  number(v) + " genes per genotype; at most " + std::to_string(limits.max_genes) +
                                  " are supported (" + human_bytes(8.0L * v) + " per genotype)");
  const YAML::Node hidden = task["hidden_layers"];
  if (hidden && hidden.IsSequence()) {
    // Weights between consecutive hidden layers alone (inputs and outputs add more).
    long double weights = 0, previous = 0;
    for (const auto& layer : hidden) {
      long double n = 0;
      if (!as_number(layer, n)) return;  // the task's parser names the bad entry
      weights += previous * n + n;
      previous = n;
    }
    if (weights > static_cast<long double>(limits.max_genes))
      throw std::invalid_argument("config key 'task.hidden_layers' makes controllers of at least " + number(weights) +
                                  " parameters (genes); at most " + std::to_string(limits.max_genes) +
                                  " are supported (" + human_bytes(8.0L * weights) + " per genotype)");
  }
  const YAML::Node cells = task["cells_per_dimension"];
  long double product = 1;
  bool any = false;
  if (as_number(cells, v)) {
    product = v * v;  // a scalar applies to every dimension: at least two for the tasks that take one
    any = true;
  } else if (cells && cells.IsSequence()) {
    for (const auto& c : cells)
      if (as_number(c, v)) {
        product *= v;
        any = true;
      }
  }
  if (any && product > static_cast<long double>(limits.max_cells))
    throw std::invalid_argument("config key 'task.cells_per_dimension' makes a grid of " + number(product) +
                                " cells; at most " + number(static_cast<long double>(limits.max_cells)) +
                                " are supported (each empty cell alone costs 24 bytes)");
}

void check_experiment_limits(const Experiment& e, const ResourceLimits& limits) {
  const TaskSpec& spec = e.task->spec();
  const long double genes = static_cast<long double>(spec.genotype.dimension());
  const long double dim = static_cast<long double>(spec.descriptor.dimension());
  const YAML::Node& root = e.root;
  const YAML::Node task = root["task"];
  const std::string gene_key = task && task["dofs"]            ? "task.dofs"
                               : task && task["genotype_size"] ? "task.genotype_size"
                               : task && task["hidden_layers"] ? "task.hidden_layers"
                                                               : "task.name";
  if (genes > static_cast<long double>(limits.max_genes))
    throw std::invalid_argument("config key '" + gene_key + "': the task's genotype has " + number(genes) +
                                " genes; at most " + std::to_string(limits.max_genes) + " are supported");
  long double cells = 1;
  for (int n : spec.cells_per_dimension) cells *= n;
  if (cells > static_cast<long double>(limits.max_cells))
    throw std::invalid_argument("config key 'task.cells_per_dimension' makes a grid of " + number(cells) +
                                " cells; at most " + number(static_cast<long double>(limits.max_cells)) +
                                " are supported");
  const AlgorithmConfig& a = e.algorithm;
  const long double depth = static_cast<long double>(a.depth);
  const long double buffer = static_cast<long double>(a.sample_buffer_size);
  const long double samples_per_gen = static_cast<long double>(a.sampling_size);
  // An individual: its genotype, a full sample buffer (fitness + descriptor), bookkeeping.
  const long double individual = 8.0L * genes + 8.0L * (1.0L + dim) * buffer + 256.0L;
  const long double archive = cells * 32.0L + cells * depth * individual;
  // One generation: at most S jobs (each of at least one sample) with a genotype each, and S
  // samples of results; the sequential Adapt-ME's candidates are individuals too.
  const long double jobs = samples_per_gen;
  const long double generation = jobs * (8.0L * genes + 160.0L) + samples_per_gen * 8.0L * (1.0L + dim) +
                                 (a.extraction.type == "adaptive_sequential" ? jobs * individual : 0.0L);
  const long double correction =
      cells * (8.0L * genes + 8.0L * (1.0L + dim) * static_cast<long double>(e.run.reevaluations) + 160.0L);
  const long double total = archive + generation + correction;
  const long double limit = static_cast<long double>(limits.memory_bytes);
  if (total <= limit) return;
  // Name the key furthest beyond an ordinary value (the arm: 256 cells, depth 8, 8 genes, 500
  // samples, S = 1024): the one a user most likely mistyped.
  const auto largest = [](std::initializer_list<std::pair<long double, const char*>> factors) {
    std::pair<long double, const char*> best{-1, ""};
    for (const auto& f : factors)
      if (f.first > best.first) best = f;
    return std::string(best.second);
  };
  std::string key, why;
  if (archive >= generation && archive >= correction) {
    key = largest({{cells / 4096.0L, "task.cells_per_dimension"},
                   {depth / 64.0L, "algorithm.depth"},
                   {genes / 100000.0L, gene_key.c_str()},
                   {buffer / 1000.0L, "algorithm.sample_buffer_size"}});
    why = "the archive of " + number(cells) + " cells x algorithm.depth " + number(depth) + " individuals of " +
          number(genes) + " genes with up to algorithm.sample_buffer_size " + number(buffer) + " samples of " +
          number(1 + dim) + " values needs up to " + human_bytes(archive);
  } else if (generation >= correction) {
    key = largest({{samples_per_gen / 100000.0L, "algorithm.sampling_size"}, {genes / 100000.0L, gene_key.c_str()}});
    why = "one generation of algorithm.sampling_size " + number(samples_per_gen) + " evaluations of " + number(genes) +
          "-gene genotypes needs up to " + human_bytes(generation);
  } else {
    key = "run.reevaluations";
    why = "the corrected archive's run.reevaluations " + number(static_cast<long double>(e.run.reevaluations)) +
          " samples for each of up to " + number(cells) + " elites need up to " + human_bytes(correction);
  }
  throw std::invalid_argument("config key '" + key + "': " + why + " (" + human_bytes(total) +
                              " in all), more than the " + human_bytes(limit) +
                              " this run may use (80% of this machine's memory; EQD_MEMORY_LIMIT_MB sets another "
                              "figure)");
}

}  // namespace eqd
