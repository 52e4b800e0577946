// Every preset in config/algorithms/: the modules it names are the ones built (the paper's
// approaches table), and it runs end to end on both arm tasks through the same code as eqd_run
// (compose_experiment, ExtractQD, Evaluator, run_in_process) for a short budget.
#include <gtest/gtest.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <filesystem>
#include <iostream>
#include <map>
#include <memory>
#include <set>
#include <string>
#include <thread>
#include <vector>

#include "extract_qd/core/algorithm.hpp"
#include "extract_qd/core/config_yaml.hpp"
#include "extract_qd/core/depth_ordering.hpp"
#include "extract_qd/core/extraction.hpp"
#include "extract_qd/runner/experiment.hpp"

namespace eqd {
namespace {

namespace fs = std::filesystem;

// The paper's approaches table, as the presets configure it. MOME-X's "depth" is the
// bound on each cell's Pareto front (the table's depth 1 counts the front as one layer).
struct Expected {
  std::uint64_t samples;
  std::uint64_t depth;
  std::string ordering;
  std::string selection;
  std::string extraction;
  std::uint64_t sampling_size = 1024;
  std::string variation = "iso_line_dd";
};

const std::map<std::string, Expected>& table() {
  static const std::map<std::string, Expected> t = {
      {"me", {1, 1, "fitness", "uniform", "none"}},
      {"me_sampling", {32, 1, "fitness", "uniform", "none"}},
      {"as", {2, 2, "fitness", "uniform", "whole_container"}},
      {"eme", {2, 8, "fitness", "uniform", "random_exponential"}},
      // Beyond the paper (docs/methods.md "Beyond EME"): EME's budget with a sample gate.
      {"eme_gated", {2, 8, "sample_gated", "uniform", "random_exponential"}},
      {"eme_gated_uncertainty", {2, 8, "sample_gated", "uniform", "uncertainty"}},
      {"eme_gated_waiting", {2, 8, "sample_gated", "uniform", "waiting_first"}},
      {"deep_grid", {1, 32, "seniority", "fitness_proportional", "none"}},
      {"adapt_me", {1, 8, "fitness", "uniform", "adaptive_sequential"}},
      {"adapt_me_parallel", {1, 8, "adaptive", "uniform", "adaptive"}},
      {"me_reprod", {32, 1, "reproducibility", "uniform", "none"}},
      {"me_weighted", {32, 1, "weighted", "uniform", "none"}},
      {"as_weighted", {2, 2, "weighted", "uniform", "whole_container"}},
      {"me_low_spread", {32, 1, "low_spread", "uniform", "none"}},
      {"me_delta", {32, 1, "delta", "uniform", "none"}},
      {"as_delta", {2, 2, "delta", "uniform", "whole_container"}},
      {"mome_x", {32, 8, "pareto_front", "crowding", "none"}},
      // ARIA: an order of magnitude more evaluations (8 offspring x 1024 perturbation samples).
      {"aria", {1024, 1, "fitness", "edge", "none", 8192, "aria_nes"}},
      // The QD-RL study: 128 evaluations per generation; the genetic share of pga is iso+line-DD.
      {"pga_me", {1, 1, "fitness", "uniform", "none", 128}},
      {"epga", {1, 8, "fitness", "uniform", "random_exponential", 128}},
  };
  return t;
}

std::vector<std::string> preset_files() {
  std::vector<std::string> out;
  for (const auto& entry : fs::directory_iterator(config_directory() + "/algorithms"))
    if (entry.path().extension() == ".yaml") out.push_back(entry.path().stem().string());
  std::sort(out.begin(), out.end());
  return out;
}

// Presets whose variation is `pga` (pga_me, epga and any later one) learn MLP policies.
bool learns_policies(const std::string& preset) {
  const YAML::Node file = load_yaml_file(config_directory() + "/algorithms/" + preset + ".yaml");
  return file["algorithm"]["variation"]["type"].as<std::string>("") == "pga";
}

// The policy-gradient presets need an MLP controller: they run on a small walker (4 hidden
// units, 10-step episodes, 16 x 16 cells) with a small TD3, everything else on the arm tasks.
std::vector<std::string> tasks_for(const std::string& preset) {
  if (learns_policies(preset)) return {"walker"};
  return {"arm_fitness_noise", "arm_descriptor_noise"};
}

Experiment preset_on(const std::string& task, const std::string& preset, std::uint64_t generations) {
  std::vector<std::string> set = {"run.seed=1", "run.generations=" + std::to_string(generations), "run.threads=1"};
  if (task == "walker") {
    for (const char* s : {"task.hidden_layers=[4]", "task.episode_length=10", "run.reevaluations=4",
                          "algorithm.variation.policy_gradient.critic_hidden_layers=[16]",
                          "algorithm.variation.policy_gradient.batch_size=64",
                          "algorithm.variation.policy_gradient.critic_training_steps=4",
                          "algorithm.variation.policy_gradient.pg_training_steps=2"})
      set.push_back(s);
  }
  return compose_experiment({task, preset, "", set});
}

std::unique_ptr<Individual> with(double fitness, double spread) {
  auto p = std::make_unique<Individual>(1, Vector::Zero(8), 2, 10, kNoParent, 0);
  const double d[2] = {0.5, 0.5};
  p->samples.add(fitness, d);
  p->recompute_estimates(FitnessEstimator::kMedian);
  p->estimates.descriptor_spread = spread;
  return p;
}

TEST(Presets, EveryPresetOfTheTableExistsAndBuildsTheModulesItNames) {
  const std::vector<std::string> files = preset_files();
  for (const auto& [name, want] : table()) {
    ASSERT_NE(std::find(files.begin(), files.end(), name), files.end()) << "no config/algorithms/" << name << ".yaml";
    const Experiment e = preset_on(tasks_for(name).front(), name, 10);
    const AlgorithmConfig& c = e.algorithm;
    SCOPED_TRACE(name);
    EXPECT_EQ(c.name, name);
    EXPECT_EQ(c.sampling_size, want.sampling_size);
    EXPECT_EQ(c.samples, want.samples);
    EXPECT_EQ(c.depth, want.depth);
    EXPECT_EQ(c.fitness_estimator, FitnessEstimator::kMean);  // the authors' main.py default
    EXPECT_EQ(make_depth_ordering(c)->name(), want.ordering);
    EXPECT_EQ(make_selection(c)->name(), want.selection);
    EXPECT_EQ(make_variation(c)->name(), want.variation);
    EXPECT_EQ(make_extraction(c)->name(), want.extraction);
    // The algorithm itself holds what the factories build.
    const ExtractQD a(c, e.task->spec(), 1);
    EXPECT_EQ(a.container().depth(), want.depth);
    EXPECT_EQ(a.container().capacity(), 256u * want.depth);
  }
}

TEST(Presets, ParametersOfTheParametrisedModulesAreRead) {
  // Weighted: 1 x fitness + 1 x reproducibility.
  for (const std::string name : {"me_weighted", "as_weighted"}) {
    const auto o = make_depth_ordering(preset_on("arm_fitness_noise", name, 10).algorithm);
    const auto* w = dynamic_cast<const WeightedOrdering*>(o.get());
    ASSERT_NE(w, nullptr) << name;
    EXPECT_DOUBLE_EQ(w->score(*with(-0.25, 0.5)), -0.75) << name;
  }
  // Delta: delta_f = 0.01, delta_r = 0.001 (zero thresholds would accept the second newcomer).
  for (const std::string name : {"me_delta", "as_delta"}) {
    const Experiment e = preset_on("arm_fitness_noise", name, 10);
    EXPECT_DOUBLE_EQ(e.algorithm.ordering.delta_fitness, 0.01) << name;
    EXPECT_DOUBLE_EQ(e.algorithm.ordering.delta_reproducibility, 0.001) << name;
    const auto o = make_depth_ordering(e.algorithm);
    const auto* d = dynamic_cast<const DeltaOrdering*>(o.get());
    ASSERT_NE(d, nullptr) << name;
    const auto elite = with(-0.5, 0.25);
    EXPECT_TRUE(d->replaces(*with(-0.5 + 0.0105, 1.0), *elite)) << name;    // rule 1
    EXPECT_FALSE(d->replaces(*with(-0.5 + 0.005, 0.252), *elite)) << name;  // loses 0.002 > delta_r
    EXPECT_TRUE(d->replaces(*with(-0.5 + 0.005, 0.2505), *elite)) << name;  // rule 2
    EXPECT_TRUE(d->replaces(*with(-0.5 - 0.009, 0.2485), *elite)) << name;  // rule 3
  }
  // EME: 25% of S = 256 extracts; AS: the whole container (256 x 2).
  const Experiment eme = preset_on("arm_fitness_noise", "eme", 10);
  const auto ex = make_extraction(eme.algorithm);
  const auto* random = dynamic_cast<const RandomExponentialExtraction*>(ex.get());
  ASSERT_NE(random, nullptr);
  EXPECT_EQ(random->count(), 256u);
  // Offspring per generation on the arm (256 cells) for the fixed-budget presets.
  const std::map<std::string, std::uint64_t> offspring = {
      {"me", 1024},          {"me_sampling", 32}, {"as", 256},         {"eme", 384},
      {"deep_grid", 1024},   {"me_reprod", 32},   {"me_weighted", 32}, {"as_weighted", 256},
      {"me_low_spread", 32}, {"me_delta", 32},    {"as_delta", 256},   {"mome_x", 32}};
  for (const auto& [name, count] : offspring) {
    const Experiment e = preset_on("arm_fitness_noise", name, 10);
    EXPECT_EQ(ExtractQD(e.algorithm, e.task->spec(), 1).budget().offspring, count) << name;
  }
}

struct RunSummary {
  std::string preset;
  std::string task;
  double corrected_qd = 0.0;
  double coverage = 0.0;
  std::size_t generations = 0;
  std::uint64_t evaluations = 0;
  std::uint64_t max_generation_samples = 0;
  std::uint64_t sampling_size = 0;
  std::uint64_t rejected = 0;
  std::size_t corrected_elites = 0;
  std::size_t top_layer = 0;
  std::string ordering_built;
  double seconds = 0.0;
  std::size_t learner_transitions = 0;
};

RunSummary run_preset(const std::string& task, const std::string& preset, std::uint64_t generations) {
  const auto t0 = std::chrono::steady_clock::now();
  const Experiment e = preset_on(task, preset, generations);
  ExtractQD a(e.algorithm, e.task->spec(), e.run.seed);
  Evaluator evaluator(e.task, 1);
  const RunOutput out = run_in_process(e, a, evaluator);
  RunSummary s;
  s.preset = preset;
  s.task = task;
  s.corrected_qd = out.corrected.qd_score;
  s.coverage = out.corrected.coverage;
  s.generations = out.history.size();
  s.evaluations = a.evaluations();
  std::uint64_t previous = 0;
  for (const GenerationMetrics& m : out.history) {
    s.max_generation_samples = std::max(s.max_generation_samples, m.evaluations - previous);
    previous = m.evaluations;
  }
  s.rejected = out.rejected_results;
  s.sampling_size = e.algorithm.sampling_size;
  s.corrected_elites = out.corrected.elites.size();
  s.top_layer = a.container().filled_cells();
  s.ordering_built = make_depth_ordering(a.config())->name();
  if (a.learner()) s.learner_transitions = a.learner()->buffer_size();
  s.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return s;
}

// Every preset file (ARIA or any later one included) on both arm tasks (the policy-gradient
// ones on a small walker), 40 generations each.
TEST(Presets, EveryPresetRunsEndToEnd) {
  const std::uint64_t generations = 40;
  std::vector<std::pair<std::string, std::string>> runs;
  for (const std::string& preset : preset_files())
    for (const std::string& task : tasks_for(preset)) runs.emplace_back(task, preset);
  ASSERT_GE(runs.size(), 2 * table().size() - 2);
  std::vector<RunSummary> results(runs.size());
  std::vector<std::string> errors(runs.size());
  // Two threads, each run deterministic on its own.
  auto work = [&](std::size_t parity) {
    for (std::size_t k = parity; k < runs.size(); k += 2) {
      try {
        results[k] = run_preset(runs[k].first, runs[k].second, generations);
      } catch (const std::exception& error) {
        errors[k] = error.what();
      }
    }
  };
  std::thread helper(work, 1);
  work(0);
  helper.join();

  for (std::size_t k = 0; k < runs.size(); ++k) {
    const RunSummary& s = results[k];
    SCOPED_TRACE(runs[k].second + " on " + runs[k].first);
    ASSERT_TRUE(errors[k].empty()) << errors[k];
    std::cout << "  " << s.preset << " / " << s.task << ": corrected QD " << s.corrected_qd << ", coverage "
              << s.coverage << ", " << s.evaluations << " samples, " << s.seconds << " s\n";
    EXPECT_EQ(s.generations, generations);
    EXPECT_GT(s.coverage, 0.0);
    EXPECT_TRUE(std::isfinite(s.corrected_qd));
    EXPECT_GT(s.corrected_qd, 0.0);  // fitness + offset is positive on the arm
    EXPECT_GT(s.corrected_elites, 0u);
    EXPECT_LE(s.corrected_elites, s.top_layer);
    EXPECT_EQ(s.rejected, 0u);
    if (learns_policies(s.preset)) {
      EXPECT_GT(s.learner_transitions, 0u);
    }
    EXPECT_LE(s.max_generation_samples, s.sampling_size) << "a generation spent more than S samples";
    EXPECT_LE(s.evaluations, generations * s.sampling_size);
    EXPECT_GT(s.evaluations, (generations - 1) * s.sampling_size / 2);
    const auto it = table().find(s.preset);
    if (it != table().end()) {
      EXPECT_EQ(s.ordering_built, it->second.ordering);
    }
  }
}

}  // namespace
}  // namespace eqd
