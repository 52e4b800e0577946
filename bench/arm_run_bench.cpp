// Throughput of full arm runs: every preset on every arm task, side by side in one process.
//
//   arm_run_bench [--generations G] [--rounds R] [--threads T] [--seed N] [--sampling-size S]
//                 [--tasks a,b] [--presets a,b,...]
//
// Defaults: G = 1000 (or $EQD_BENCH_GENERATIONS), R = 1 (or $EQD_BENCH_ROUNDS), S = 1024,
// seed 1, threads from the run configuration (0 = every core; or $EQD_BENCH_THREADS), tasks
// arm_fitness_noise and arm_descriptor_noise, presets me, me_sampling, as, eme. Each run goes
// through the same code as `eqd_run` (compose_experiment, ExtractQD, Evaluator, run_in_process)
// minus writing outputs, and includes the corrected archive. A round runs every task x preset
// once; with R > 1 each figure comes from the round with the shortest wall time for that task and
// preset (the usual estimator on a shared, noisy machine). A human-readable table goes to stderr;
// stdout gets one `figure <name> <value> <unit>` line per figure (see bench/README.md).
#include <chrono>
#include <ctime>
#include <cstdio>
#include <cstdlib>
#include <iostream>
#include <map>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

#include "extract_qd/runner/experiment.hpp"

namespace {

struct Options {
  std::uint64_t generations = 1000;
  std::uint64_t sampling_size = 1024;
  std::uint64_t seed = 1;
  std::uint64_t rounds = 1;
  long threads = -1;  // -1: leave run.threads as configured
  std::vector<std::string> tasks{"arm_fitness_noise", "arm_descriptor_noise"};
  std::vector<std::string> presets{"me", "me_sampling", "as", "eme"};
};

std::vector<std::string> split(const std::string& list) {
  std::vector<std::string> out;
  std::stringstream ss(list);
  for (std::string item; std::getline(ss, item, ',');)
    if (!item.empty()) out.push_back(item);
  return out;
}

std::uint64_t parse_count(const std::string& what, const std::string& text) {
  std::size_t used = 0;
  unsigned long long v = 0;
  try {
    v = std::stoull(text, &used);
  } catch (const std::exception&) {
    used = 0;
  }
  if (used == 0 || used != text.size()) throw std::invalid_argument(what + ": '" + text + "' is not a count");
  return v;
}

Options parse(int argc, char** argv) {
  Options o;
  if (const char* env = std::getenv("EQD_BENCH_GENERATIONS"); env && *env)
    o.generations = parse_count("EQD_BENCH_GENERATIONS", env);
  if (const char* env = std::getenv("EQD_BENCH_ROUNDS"); env && *env) o.rounds = parse_count("EQD_BENCH_ROUNDS", env);
  if (const char* env = std::getenv("EQD_BENCH_THREADS"); env && *env)
    o.threads = static_cast<long>(parse_count("EQD_BENCH_THREADS", env));
  for (int i = 1; i < argc; ++i) {
    const std::string flag = argv[i];
    if (flag == "--help" || flag == "-h") {
      std::cout << "usage: arm_run_bench [--generations G] [--rounds R] [--threads T] [--seed N] [--sampling-size S]"
                   " [--tasks a,b] [--presets a,b,...]\n";
      std::exit(0);
    }
    if (i + 1 >= argc) throw std::invalid_argument("option " + flag + " needs a value");
    const std::string value = argv[++i];
    if (flag == "--generations")
      o.generations = parse_count(flag, value);
    else if (flag == "--rounds")
      o.rounds = parse_count(flag, value);
    else if (flag == "--threads")
      o.threads = static_cast<long>(parse_count(flag, value));
    else if (flag == "--seed")
      o.seed = parse_count(flag, value);
    else if (flag == "--sampling-size")
      o.sampling_size = parse_count(flag, value);
    else if (flag == "--tasks")
      o.tasks = split(value);
    else if (flag == "--presets")
      o.presets = split(value);
    else
      throw std::invalid_argument("unknown option " + flag);
  }
  if (o.generations == 0) throw std::invalid_argument("--generations must be at least 1");
  if (o.rounds == 0) throw std::invalid_argument("--rounds must be at least 1");
  return o;
}

struct Measurement {
  double total_s = 0.0;         // construction + optimisation + correction
  double optimisation_s = 0.0;  // run_in_process's generation loop
  double correction_s = 0.0;    // corrected archive
  double cpu_s = 0.0;           // process CPU time over the same span as total_s, all threads
  std::uint64_t evaluations = 0;
  double corrected_qd_score = 0.0;
  double corrected_coverage = 0.0;
  std::size_t threads = 0;
};

Measurement run_one(const Options& o, const std::string& task, const std::string& preset) {
  using Clock = std::chrono::steady_clock;
  eqd::ExperimentRequest request;
  request.task = task;
  request.algorithm = preset;
  request.overrides = {"run.generations=" + std::to_string(o.generations), "run.seed=" + std::to_string(o.seed),
                       "algorithm.sampling_size=" + std::to_string(o.sampling_size)};
  if (o.threads >= 0) request.overrides.push_back("run.threads=" + std::to_string(o.threads));
  const eqd::Experiment experiment = eqd::compose_experiment(request);

  const auto start = Clock::now();
  const std::clock_t cpu_start = std::clock();
  eqd::ExtractQD algorithm(experiment.algorithm, experiment.task->spec(), experiment.run.seed);
  eqd::Evaluator evaluator(experiment.task, experiment.run.threads);
  const eqd::RunOutput out = eqd::run_in_process(experiment, algorithm, evaluator);
  const double total = std::chrono::duration<double>(Clock::now() - start).count();
  const double cpu = static_cast<double>(std::clock() - cpu_start) / CLOCKS_PER_SEC;

  if (out.rejected_results != 0)
    throw std::runtime_error(task + "/" + preset + ": " + std::to_string(out.rejected_results) + " rejected results");
  Measurement m;
  m.total_s = total;
  m.optimisation_s = out.optimisation_s;
  m.correction_s = out.correction_s;
  m.cpu_s = cpu;
  m.evaluations = algorithm.evaluations();
  m.corrected_qd_score = out.corrected.qd_score;
  m.corrected_coverage = out.corrected.coverage;
  m.threads = evaluator.threads();
  return m;
}

void figure(const std::string& name, double value, const char* unit) {
  std::printf("figure %s %.6g %s\n", name.c_str(), value, unit);
  std::fflush(stdout);
}

}  // namespace

int main(int argc, char** argv) {
  try {
    const Options o = parse(argc, argv);
    std::fprintf(stderr, "arm_run_bench: %llu generations, S = %llu, seed %llu, %llu round(s)\n",
                 static_cast<unsigned long long>(o.generations), static_cast<unsigned long long>(o.sampling_size),
                 static_cast<unsigned long long>(o.seed), static_cast<unsigned long long>(o.rounds));
    std::fprintf(stderr, "%-5s %-22s %-12s %8s %9s %9s %8s %12s %10s %4s\n", "round", "task", "preset", "total_s",
                 "optim_s", "correct_s", "cpu_s", "evals/s", "corr_qd", "thr");
    // Best (shortest total) measurement per task and preset over the rounds.
    std::map<std::string, std::map<std::string, Measurement>> best;
    for (std::uint64_t round = 1; round <= o.rounds; ++round) {
      for (const std::string& task : o.tasks) {
        for (const std::string& preset : o.presets) {
          const Measurement m = run_one(o, task, preset);
          const double rate = m.optimisation_s > 0 ? static_cast<double>(m.evaluations) / m.optimisation_s : 0.0;
          std::fprintf(stderr, "%-5llu %-22s %-12s %8.3f %9.3f %9.4f %8.3f %12.0f %10.3f %4zu\n",
                       static_cast<unsigned long long>(round), task.c_str(), preset.c_str(), m.total_s,
                       m.optimisation_s, m.correction_s, m.cpu_s, rate, m.corrected_qd_score, m.threads);
          auto& slot = best[task];
          const auto it = slot.find(preset);
          if (it == slot.end() || m.total_s < it->second.total_s) slot[preset] = m;
        }
      }
    }

    std::map<std::string, double> total_by_preset;  // summed over tasks, for the overall ratios
    std::map<std::string, double> cpu_by_preset;
    for (const std::string& task : o.tasks) {
      const auto& results = best[task];
      const auto me = results.find("me");
      for (const std::string& preset : o.presets) {
        const Measurement& m = results.at(preset);
        total_by_preset[preset] += m.total_s;
        cpu_by_preset[preset] += m.cpu_s;
        const std::string base = task + "_" + preset;
        const double rate = m.optimisation_s > 0 ? static_cast<double>(m.evaluations) / m.optimisation_s : 0.0;
        figure(base + "_full_run_s", m.total_s, "s");
        figure(base + "_optimisation_s", m.optimisation_s, "s");
        figure(base + "_correction_s", m.correction_s, "s");
        figure(base + "_cpu_s", m.cpu_s, "s");
        figure(base + "_evals_per_s", rate, "evals/s");
        figure(base + "_corrected_qd_score", m.corrected_qd_score, "qd");
        if (me != results.end() && preset != "me" && me->second.total_s > 0)
          figure(base + "_vs_me_time_ratio", m.total_s / me->second.total_s, "x");
        if (me != results.end() && preset != "me" && me->second.cpu_s > 0)
          figure(base + "_vs_me_cpu_ratio", m.cpu_s / me->second.cpu_s, "x");
      }
    }
    const auto me = total_by_preset.find("me");
    if (me != total_by_preset.end() && me->second > 0) {
      for (const std::string& preset : o.presets) {
        if (preset == "me") continue;
        figure("arm_" + preset + "_vs_me_time_ratio", total_by_preset[preset] / me->second, "x");
        if (cpu_by_preset["me"] > 0)
          figure("arm_" + preset + "_vs_me_cpu_ratio", cpu_by_preset[preset] / cpu_by_preset["me"], "x");
      }
    }
    return 0;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "arm_run_bench: %s\n", e.what());
    return 1;
  }
}
