// Optimiser cost of every preset per generation on the arm at S = 1024, evaluation excluded:
// what each method costs beyond its evaluations.
//
// One Google Benchmark per preset file in config/algorithms/ (ME first, then the paper's table
// order, then any other preset by name). Each runs the preset through compose_experiment and
// ExtractQD on arm_fitness_noise (or --task NAME), seed 1, S = 1024 (the `pga` presets are left to
// pg_bench):
//  * warm-up: 100 generations (untimed), so the archive is populated; its state is kept and
//    every call of the benchmark function starts again from it (read_state), so each call
//    measures the generations that follow the warm-up;
//  * one iteration = one generation: ask() and tell() are timed (manual time, steady clock);
//    evaluating the jobs with an arm worker happens between the two, untimed.
// So a figure is everything the optimiser does per generation: selection, variation, extraction,
// job creation, result validation, sample bookkeeping, estimates, container insertion, metrics.
//
// Figures (bench/run turns the JSON into figure lines, appending the unit to the name):
//   figure preset_<name>_optimizer_per_generation_us <value> us   microseconds per generation
//   figure preset_<name>_optimizer_vs_me_x <value> x              that time over ME's
// The ratio entries are added to the JSON file by this program's file reporter, from the same
// values bench/run reads (the median over repetitions, else the single run).
#include <benchmark/benchmark.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <iostream>
#include <map>
#include <memory>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

#include "extract_qd/core/config_yaml.hpp"
#include "extract_qd/runner/experiment.hpp"

namespace {

using Clock = std::chrono::steady_clock;

constexpr std::uint64_t kWarmupGenerations = 100;
constexpr std::uint64_t kSamplingSize = 1024;
constexpr std::uint64_t kSeed = 1;
const char* const kPrefix = "preset_";
const char* const kSuffix = "_optimizer_per_generation";

std::string g_task = "arm_fitness_noise";

double seconds_between(Clock::time_point a, Clock::time_point b) {
  return std::chrono::duration<double>(b - a).count();
}

// The preset files, ME first, then the paper's table order, then any others by name.
std::vector<std::string> presets() {
  const std::vector<std::string> order = {"me",       "me_sampling", "as",          "eme",         "deep_grid",
                                          "adapt_me", "me_reprod",   "me_weighted", "as_weighted", "me_low_spread",
                                          "me_delta", "as_delta",    "mome_x",      "aria"};
  std::vector<std::string> found;
  for (const auto& entry : std::filesystem::directory_iterator(eqd::config_directory() + "/algorithms"))
    if (entry.path().extension() == ".yaml") found.push_back(entry.path().stem().string());
  std::sort(found.begin(), found.end());
  std::vector<std::string> out;
  for (const std::string& name : order)
    if (std::find(found.begin(), found.end(), name) != found.end()) out.push_back(name);
  for (const std::string& name : found)
    if (std::find(out.begin(), out.end(), name) == out.end()) out.push_back(name);
  return out;
}

// One preset after its warm-up: the experiment and the optimiser state to restart from.
struct Prepared {
  eqd::Experiment experiment;
  std::string state;
};

const Prepared& prepared(const std::string& preset) {
  static std::map<std::string, std::unique_ptr<Prepared>> cache;
  auto& slot = cache[preset];
  if (!slot) {
    slot = std::make_unique<Prepared>();
    slot->experiment = eqd::compose_experiment(
        {g_task,
         preset,
         "",
         {"run.seed=" + std::to_string(kSeed), "algorithm.sampling_size=" + std::to_string(kSamplingSize)}});
    const eqd::Experiment& e = slot->experiment;
    eqd::ExtractQD algorithm(e.algorithm, e.task->spec(), e.run.seed);
    auto worker = e.task->make_worker();
    std::vector<eqd::EvaluationResult> results;
    for (std::uint64_t g = 0; g < kWarmupGenerations; ++g) {
      do {  // one round, or the sequential Adapt-ME's many
        const std::vector<eqd::Job>& jobs = algorithm.ask();
        results.clear();
        for (const eqd::Job& job : jobs) results.push_back(worker->evaluate(job));
        algorithm.tell(results);
        if (algorithm.awaiting_results()) throw std::runtime_error(preset + ": warm-up round did not close");
      } while (algorithm.generation_open());
    }
    std::ostringstream out;
    algorithm.write_state(out);
    slot->state = out.str();
  }
  return *slot;
}

void optimizer_per_generation(benchmark::State& state, const std::string& preset) {
  const Prepared* p = nullptr;
  try {
    p = &prepared(preset);
  } catch (const std::exception& error) {
    state.SkipWithError(error.what());
    return;
  }
  const eqd::Experiment& e = p->experiment;
  eqd::ExtractQD algorithm(e.algorithm, e.task->spec(), e.run.seed);
  {
    std::istringstream in(p->state);
    algorithm.read_state(in);
  }
  auto worker = e.task->make_worker();
  std::vector<eqd::EvaluationResult> results;
  double jobs_total = 0.0;
  double extracts_total = 0.0;
  double samples_total = 0.0;
  for (auto _ : state) {
    double optimiser_s = 0.0;
    bool stuck = false;
    do {  // one generation: one round, or the sequential Adapt-ME's many
      const auto t0 = Clock::now();
      const std::vector<eqd::Job>& jobs = algorithm.ask();
      const auto t1 = Clock::now();
      results.clear();
      std::uint64_t samples = 0;
      for (const eqd::Job& job : jobs) {
        results.push_back(worker->evaluate(job));
        samples += job.samples;
      }
      jobs_total += static_cast<double>(jobs.size());
      samples_total += static_cast<double>(samples);
      const auto t2 = Clock::now();
      const auto outcomes = algorithm.tell(results);
      const auto t3 = Clock::now();
      benchmark::DoNotOptimize(outcomes.data());
      optimiser_s += seconds_between(t0, t1) + seconds_between(t2, t3);
      stuck = algorithm.awaiting_results();
    } while (!stuck && algorithm.generation_open());
    state.SetIterationTime(optimiser_s);
    if (stuck) {
      state.SkipWithError("round did not close");
      break;
    }
    extracts_total += static_cast<double>(algorithm.last_metrics().extracted);
  }
  const double n = static_cast<double>(std::max<benchmark::IterationCount>(state.iterations(), 1));
  state.counters["jobs"] = jobs_total / n;
  state.counters["extracts"] = extracts_total / n;
  state.counters["samples"] = samples_total / n;
  state.counters["elites"] = static_cast<double>(algorithm.container().size());
  state.counters["buffer"] = static_cast<double>(algorithm.container().pending().size());
}

// The JSON file reporter, plus one ratio entry per preset: its time over ME's, from the value
// bench/run reads (the median aggregate when repetitions ran, else the single run).
class RatioJsonReporter : public benchmark::JSONReporter {
 public:
  void ReportRuns(const std::vector<Run>& runs) override {
    for (const Run& run : runs) {
      if (run.error_occurred) continue;
      const std::string name = run.run_name.function_name;
      const bool median = run.run_type == Run::RT_Aggregate && run.aggregate_name == "median";
      const bool single = run.run_type == Run::RT_Iteration;
      if (!median && !single) continue;
      const int rank = median ? 0 : 1;
      auto it = chosen_.find(name);
      if (it == chosen_.end()) order_.push_back(name);
      if (it == chosen_.end() || rank <= it->second.first) chosen_[name] = {rank, run.GetAdjustedRealTime()};
      reported_ = true;
    }
    JSONReporter::ReportRuns(runs);
  }

  void Finalize() override {
    const std::string me = std::string(kPrefix) + "me" + kSuffix;
    const auto base = chosen_.find(me);
    if (reported_ && base != chosen_.end() && base->second.second > 0.0) {
      std::ostream& out = GetOutputStream();
      for (const std::string& name : order_) {
        const std::string preset =
            name.substr(std::strlen(kPrefix), name.size() - std::strlen(kPrefix) - std::strlen(kSuffix));
        const std::string ratio_name = std::string(kPrefix) + preset + "_optimizer_vs_me";
        const double ratio = chosen_[name].second / base->second.second;
        char value[64];
        std::snprintf(value, sizeof(value), "%.6g", ratio);
        out << ",\n    {\n"
            << "      \"name\": \"" << ratio_name << "\",\n"
            << "      \"run_name\": \"" << ratio_name << "\",\n"
            << "      \"run_type\": \"iteration\",\n"
            << "      \"real_time\": " << value << ",\n"
            << "      \"time_unit\": \"x\"\n"
            << "    }";
        ratios_.emplace_back(preset, ratio);
      }
    }
    JSONReporter::Finalize();
  }

  const std::vector<std::pair<std::string, double>>& ratios() const { return ratios_; }
  const std::map<std::string, std::pair<int, double>>& chosen() const { return chosen_; }

 private:
  bool reported_ = false;
  std::vector<std::string> order_;
  std::map<std::string, std::pair<int, double>> chosen_;  // name -> (rank, time in the run's unit)
  std::vector<std::pair<std::string, double>> ratios_;
};

}  // namespace

int main(int argc, char** argv) {
  // Our own flag first (--task NAME); everything else goes to Google Benchmark.
  std::vector<char*> args;
  for (int i = 0; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--task" && i + 1 < argc) {
      g_task = argv[++i];
    } else if (a.rfind("--task=", 0) == 0) {
      g_task = a.substr(7);
    } else {
      args.push_back(argv[i]);
    }
  }
  // Ratios need a JSON file to go into: --benchmark_out=FILE with the (default) json format.
  // (Read before Initialize, which removes the flags it knows.)
  bool to_file = false;
  bool json = true;
  for (std::size_t i = 1; i < args.size(); ++i) {
    const std::string a = args[i];
    to_file = to_file || a.rfind("--benchmark_out=", 0) == 0;
    if (a.rfind("--benchmark_out_format=", 0) == 0) json = a == "--benchmark_out_format=json";
  }
  to_file = to_file && json;
  int count = static_cast<int>(args.size());
  benchmark::Initialize(&count, args.data());
  if (benchmark::ReportUnrecognizedArguments(count, args.data())) return 1;

  for (const std::string& preset : presets()) {
    // The policy-gradient presets need an MLP-controlled task; on those their optimizer cost is
    // the TD3 learner's, which pg_bench measures.
    const YAML::Node variation = eqd::load_yaml_file(eqd::config_directory() + "/algorithms/" + preset + ".yaml");
    if (variation["algorithm"]["variation"]["type"].as<std::string>("") == "pga") {
      std::fprintf(stderr, "preset_overhead_bench: %s skipped (its optimizer cost is pg_bench's TD3 learner)\n",
                   preset.c_str());
      continue;
    }
    benchmark::RegisterBenchmark((std::string(kPrefix) + preset + kSuffix).c_str(),
                                 [preset](benchmark::State& s) { optimizer_per_generation(s, preset); })
        ->UseManualTime()
        ->Unit(benchmark::kMicrosecond);
  }
  RatioJsonReporter file_reporter;
  if (to_file) {
    benchmark::RunSpecifiedBenchmarks(nullptr, &file_reporter);
  } else {
    benchmark::RunSpecifiedBenchmarks();
  }
  if (!file_reporter.ratios().empty()) {
    std::cout << "\noptimizer time per generation on " << g_task << " (S = " << kSamplingSize << ", after "
              << kWarmupGenerations << " warm-up generations), relative to ME:\n";
    for (const auto& [preset, ratio] : file_reporter.ratios()) {
      const double us = file_reporter.chosen().at(std::string(kPrefix) + preset + kSuffix).second;
      char line[160];
      std::snprintf(line, sizeof(line), "  %-14s %10.1f us  %6.2f x\n", preset.c_str(), us, ratio);
      std::cout << line;
    }
  }
  benchmark::Shutdown();
  return 0;
}
