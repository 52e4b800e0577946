// Configuration: typed reading with key paths in every error, overrides, presets and task files.
#include <gtest/gtest.h>

#include <algorithm>
#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <stdexcept>
#include <string>

#include "extract_qd/core/config_yaml.hpp"
#include "extract_qd/runner/experiment.hpp"
#include "extract_qd/tasks/arm.hpp"

namespace eqd {
namespace {

namespace fs = std::filesystem;

AlgorithmConfig parse(const std::string& yaml) { return algorithm_config_from_yaml(YAML::Load(yaml), "algorithm"); }

// The what() of the std::invalid_argument thrown by `f`, or a failure.
template <typename F>
std::string error_of(F&& f) {
  try {
    f();
  } catch (const std::invalid_argument& e) {
    return e.what();
  } catch (const std::exception& e) {
    ADD_FAILURE() << "wrong exception type: " << e.what();
    return {};
  }
  ADD_FAILURE() << "expected std::invalid_argument";
  return {};
}

#define EXPECT_ERROR_NAMES(statement, text)                                  \
  do {                                                                       \
    const std::string message_ = error_of([&] { statement; });               \
    EXPECT_NE(message_.find(text), std::string::npos)                        \
        << "message '" << message_ << "' should contain '" << (text) << "'"; \
  } while (0)

struct TempDir {
  fs::path path;
  TempDir() {
    path = fs::temp_directory_path() / ("eqd_config_test_" + std::to_string(::getpid()));
    fs::create_directories(path);
  }
  ~TempDir() { fs::remove_all(path); }
  std::string write(const std::string& name, const std::string& text) const {
    const fs::path p = path / name;
    std::ofstream(p) << text;
    return p.string();
  }
};

// ---------- AlgorithmConfig ----------

TEST(AlgorithmConfig, EmptyMapGivesDefaults) {
  const AlgorithmConfig c = parse("{}");
  EXPECT_EQ(c.sampling_size, 1024u);
  EXPECT_EQ(c.samples, 1u);
  EXPECT_EQ(c.depth, 1u);
  EXPECT_EQ(c.variation.type, "iso_line_dd");
  EXPECT_DOUBLE_EQ(c.variation.sigma_iso, 0.005);
  EXPECT_DOUBLE_EQ(c.variation.sigma_line, 0.05);
  EXPECT_EQ(c.extraction.type, "none");
  EXPECT_EQ(c.fitness_estimator, FitnessEstimator::kMean);
  EXPECT_EQ(c.sample_buffer_size, 500u);
  EXPECT_EQ(c.ordering.seniority_replacement, "oldest");
  EXPECT_FALSE(c.extraction.emptied_slots_count_as_full);
  EXPECT_TRUE(c.extraction.resample_full_elites);
}

TEST(AlgorithmConfig, ReadsEveryKey) {
  const AlgorithmConfig c = parse(R"(
name: custom_eme
sampling_size: 2048
samples: 4
depth: 3
depth_ordering: fitness
selection: uniform
fitness_estimator: mean
sample_buffer_size: 64
variation: {type: gaussian, sigma: 0.2}
extraction: {type: random_exponential, proportion: 0.5, max_extracts: 100}
)");
  EXPECT_EQ(c.name, "custom_eme");
  EXPECT_EQ(c.sampling_size, 2048u);
  EXPECT_EQ(c.samples, 4u);
  EXPECT_EQ(c.depth, 3u);
  EXPECT_EQ(c.fitness_estimator, FitnessEstimator::kMean);
  EXPECT_EQ(c.sample_buffer_size, 64u);
  EXPECT_EQ(c.variation.type, "gaussian");
  EXPECT_DOUBLE_EQ(c.variation.sigma, 0.2);
  EXPECT_EQ(c.extraction.type, "random_exponential");
  EXPECT_DOUBLE_EQ(c.extraction.proportion, 0.5);
  EXPECT_EQ(c.extraction.max_extracts, 100u);
}

TEST(AlgorithmConfig, UnknownKeysNameTheFullPath) {
  EXPECT_ERROR_NAMES(parse("deepth: 3"), "algorithm.deepth");
  EXPECT_ERROR_NAMES(parse("variation: {type: iso_line_dd, sigma_isoo: 0.1}"), "algorithm.variation.sigma_isoo");
  // A key of another variation type is unknown here.
  EXPECT_ERROR_NAMES(parse("variation: {type: gaussian, sigma_iso: 0.1}"), "algorithm.variation.sigma_iso");
  EXPECT_ERROR_NAMES(parse("extraction: {type: none, proportion: 0.25}"), "algorithm.extraction.proportion");
  EXPECT_ERROR_NAMES(algorithm_config_from_yaml(YAML::Load("depht: 2"), "experiment.algo"), "experiment.algo.depht");
}

TEST(AlgorithmConfig, WrongTypesNameTheKey) {
  EXPECT_ERROR_NAMES(parse("depth: abc"), "algorithm.depth");
  EXPECT_ERROR_NAMES(parse("depth: abc"), "abc");
  EXPECT_ERROR_NAMES(parse("depth: 2.5"), "algorithm.depth");
  EXPECT_ERROR_NAMES(parse("depth: -1"), "algorithm.depth");
  EXPECT_ERROR_NAMES(parse("sampling_size: [1, 2]"), "algorithm.sampling_size");
  EXPECT_ERROR_NAMES(parse("variation: {sigma_iso: abc}"), "algorithm.variation.sigma_iso");
  EXPECT_ERROR_NAMES(parse("variation: {sigma_line: {a: 1}}"), "algorithm.variation.sigma_line");
  EXPECT_ERROR_NAMES(parse("variation: 3"), "algorithm.variation");
  EXPECT_ERROR_NAMES(parse("extraction: {type: random_exponential, max_extracts: lots}"),
                     "algorithm.extraction.max_extracts");
  EXPECT_ERROR_NAMES(parse("variation: {sigma_iso: .nan}"), "algorithm.variation.sigma_iso");
}

TEST(AlgorithmConfig, OutOfRangeValuesNameTheKey) {
  EXPECT_ERROR_NAMES(parse("depth: 0"), "algorithm.depth");
  EXPECT_ERROR_NAMES(parse("samples: 0"), "algorithm.samples");
  EXPECT_ERROR_NAMES(parse("sampling_size: 0"), "algorithm.sampling_size");
  EXPECT_ERROR_NAMES(parse("sample_buffer_size: 0"), "algorithm.sample_buffer_size");
  EXPECT_ERROR_NAMES(parse("variation: {sigma_iso: -0.1}"), "algorithm.variation.sigma_iso");
  EXPECT_ERROR_NAMES(parse("variation: {type: gaussian, sigma: -1}"), "algorithm.variation.sigma");
  EXPECT_ERROR_NAMES(parse("extraction: {type: random_exponential, proportion: 1.5}"),
                     "algorithm.extraction.proportion");
  EXPECT_ERROR_NAMES(parse("extraction: {type: random_exponential, proportion: -0.1}"),
                     "algorithm.extraction.proportion");
}

TEST(AlgorithmConfig, UnknownChoicesNameTheKeyAndTheChoices) {
  EXPECT_ERROR_NAMES(parse("fitness_estimator: mode"), "algorithm.fitness_estimator");
  EXPECT_ERROR_NAMES(parse("fitness_estimator: mode"), "median, mean");
  EXPECT_ERROR_NAMES(parse("variation: {type: simulated_binary}"), "algorithm.variation.type");
  EXPECT_ERROR_NAMES(parse("variation: {type: simulated_binary}"), "aria_nes, gaussian, iso_line_dd, pga, polynomial");
  EXPECT_ERROR_NAMES(parse("extraction: {type: lottery}"), "algorithm.extraction.type");
  EXPECT_ERROR_NAMES(parse("extraction: {type: lottery}"), "whole_container");
  EXPECT_ERROR_NAMES(parse("depth_ordering: pareto"), "algorithm.depth_ordering");
  EXPECT_ERROR_NAMES(parse("depth_ordering: {type: astrology}"), "algorithm.depth_ordering.type");
  EXPECT_ERROR_NAMES(parse("depth_ordering: {type: delta, delta_fitness: -1}"),
                     "algorithm.depth_ordering.delta_fitness");
  EXPECT_ERROR_NAMES(parse("depth_ordering: {type: fitness, fitness_weight: 1}"),
                     "algorithm.depth_ordering.fitness_weight");
  EXPECT_ERROR_NAMES(parse("selection: roulette"), "algorithm.selection");
}

TEST(RunConfig, DefaultsAndErrors) {
  const RunConfig r = run_config_from_yaml(YAML::Load("{seed: 12, generations: 30, threads: 2}"));
  EXPECT_EQ(r.seed, 12u);
  EXPECT_EQ(r.generations, 30u);
  EXPECT_EQ(r.threads, 2u);
  EXPECT_EQ(r.reevaluations, 512u);
  EXPECT_ERROR_NAMES(run_config_from_yaml(YAML::Load("{sed: 1}")), "run.sed");
  EXPECT_ERROR_NAMES(run_config_from_yaml(YAML::Load("{generations: 0}")), "run.generations");
  EXPECT_ERROR_NAMES(run_config_from_yaml(YAML::Load("{reevaluations: 0}")), "run.reevaluations");
  EXPECT_ERROR_NAMES(run_config_from_yaml(YAML::Load("{seed: -3}")), "run.seed");
}

// ---------- merge and overrides ----------

TEST(MergeYaml, MapsMergeRecursivelyAndScalarsAreReplaced) {
  YAML::Node base = YAML::Load("{a: {b: 1, c: 2}, d: 3}");
  merge_yaml(base, YAML::Load("{a: {c: 20, e: 5}, d: [1, 2]}"));
  EXPECT_EQ(base["a"]["b"].as<int>(), 1);
  EXPECT_EQ(base["a"]["c"].as<int>(), 20);
  EXPECT_EQ(base["a"]["e"].as<int>(), 5);
  ASSERT_TRUE(base["d"].IsSequence());
  EXPECT_EQ(base["d"].size(), 2u);
}

TEST(ApplyOverride, NestedKeysAndTypeParsing) {
  YAML::Node root = YAML::Load("{algorithm: {depth: 1, variation: {type: iso_line_dd}}}");
  apply_override(root, "algorithm.depth=4");
  apply_override(root, "algorithm.variation.sigma_iso=0.01");
  apply_override(root, "algorithm.extraction.type=random_exponential");  // creates the section
  apply_override(root, "run.seed=17");                                   // creates the top section
  apply_override(root, "task.list=[1, 2, 3]");
  apply_override(root, "task.flag=true");
  EXPECT_EQ(root["algorithm"]["depth"].as<int>(), 4);
  EXPECT_DOUBLE_EQ(root["algorithm"]["variation"]["sigma_iso"].as<double>(), 0.01);
  EXPECT_EQ(root["algorithm"]["variation"]["type"].as<std::string>(), "iso_line_dd");  // siblings kept
  EXPECT_EQ(root["run"]["seed"].as<int>(), 17);
  ASSERT_TRUE(root["task"]["list"].IsSequence());
  EXPECT_EQ(root["task"]["list"][2].as<int>(), 3);
  EXPECT_TRUE(root["task"]["flag"].as<bool>());

  const AlgorithmConfig c = algorithm_config_from_yaml(root["algorithm"], "algorithm");
  EXPECT_EQ(c.depth, 4u);
  EXPECT_DOUBLE_EQ(c.variation.sigma_iso, 0.01);
  EXPECT_EQ(c.extraction.type, "random_exponential");

  apply_override(root, "algorithm.depth=abc");
  EXPECT_ERROR_NAMES(algorithm_config_from_yaml(root["algorithm"], "algorithm"), "algorithm.depth");
}

TEST(ApplyOverride, MalformedAssignmentsThrow) {
  YAML::Node root = YAML::Load("{algorithm: {depth: 1}}");
  EXPECT_ERROR_NAMES(apply_override(root, "algorithm.depth"), "KEY=VALUE");
  EXPECT_ERROR_NAMES(apply_override(root, "=3"), "KEY=VALUE");
  EXPECT_ERROR_NAMES(apply_override(root, "algorithm..depth=3"), "algorithm..depth");
  EXPECT_ERROR_NAMES(apply_override(root, "algorithm.depth.x=3"), "not a section");
  EXPECT_ERROR_NAMES(apply_override(root, "algorithm.depth=[1, 2"), "algorithm.depth");
  EXPECT_EQ(root["algorithm"]["depth"].as<int>(), 1);
}

// ---------- compose_experiment ----------

TEST(ComposeExperiment, ConfigDirectoryIsCompiledIn) {
  if (std::getenv("EXTRACT_QD_CONFIG_DIR") == nullptr) {
    EXPECT_EQ(config_directory(), EXTRACT_QD_SOURCE_CONFIG_DIR);
  }
  EXPECT_TRUE(fs::exists(config_directory() + "/algorithms/eme.yaml"));
}

TEST(ComposeExperiment, LoadsEveryPresetOnBothArmTasks) {
  for (const std::string task : {"arm_fitness_noise", "arm_descriptor_noise"}) {
    for (const std::string algorithm : {"me", "me_sampling", "as", "eme"}) {
      SCOPED_TRACE(algorithm + " on " + task);
      const Experiment e = compose_experiment({task, algorithm, "", {}});
      EXPECT_EQ(e.algorithm.name, algorithm);
      EXPECT_EQ(e.task->spec().name, task);
      EXPECT_EQ(e.task->spec().cells_per_dimension, (std::vector<int>{16, 16}));
      EXPECT_DOUBLE_EQ(e.task->spec().fitness_offset, task == "arm_fitness_noise" ? 1.2 : 1.0);
      EXPECT_EQ(e.algorithm.sampling_size, 1024u);
      EXPECT_EQ(e.run.generations, 1000u);
      EXPECT_EQ(e.run.reevaluations, 512u);
      EXPECT_EQ(e.run.seed, 0u);
      EXPECT_EQ(e.algorithm.variation.type, "iso_line_dd");
      EXPECT_DOUBLE_EQ(e.algorithm.variation.sigma_iso, 0.005);
      EXPECT_DOUBLE_EQ(e.algorithm.variation.sigma_line, 0.05);
      const std::uint64_t samples[] = {1, 32, 2, 2};
      const std::uint64_t depth[] = {1, 1, 2, 8};
      const char* extraction[] = {"none", "none", "whole_container", "random_exponential"};
      const int k = algorithm == "me" ? 0 : algorithm == "me_sampling" ? 1 : algorithm == "as" ? 2 : 3;
      EXPECT_EQ(e.algorithm.samples, samples[k]);
      EXPECT_EQ(e.algorithm.depth, depth[k]);
      EXPECT_EQ(e.algorithm.extraction.type, extraction[k]);
      if (algorithm == "eme") {
        EXPECT_DOUBLE_EQ(e.algorithm.extraction.proportion, 0.25);
        EXPECT_EQ(e.algorithm.extraction.max_extracts, 2048u);
      }
      EXPECT_NO_THROW(ExtractQD(e.algorithm, e.task->spec(), e.run.seed));
    }
  }
}

TEST(ComposeExperiment, UnknownNamesListTheKnownOnes) {
  const std::string preset = error_of([] { compose_experiment({"arm_fitness_noise", "mee", "", {}}); });
  for (const char* s : {"mee", "me", "me_sampling", "as", "eme"})
    EXPECT_NE(preset.find(s), std::string::npos) << preset << " lacks " << s;
  const std::string task = error_of([] { compose_experiment({"hexapod_walk", "me", "", {}}); });
  for (const char* s : {"hexapod_walk", "arm_fitness_noise", "arm_descriptor_noise"})
    EXPECT_NE(task.find(s), std::string::npos) << task << " lacks " << s;
  EXPECT_ERROR_NAMES(compose_experiment({"arm_fitness_noise", "../algorithms/me", "", {}}), "plain name");
  EXPECT_THROW(compose_experiment({"", "me", "", {}}), std::invalid_argument);
}

TEST(ComposeExperiment, OverridesApplyLastAndAreValidated) {
  const Experiment e = compose_experiment(
      {"arm_descriptor_noise", "eme", "", {"algorithm.depth=4", "run.seed=7", "task.descriptor_noise=0.05"}});
  EXPECT_EQ(e.algorithm.depth, 4u);
  EXPECT_EQ(e.run.seed, 7u);
  const auto* arm = dynamic_cast<const ArmTask*>(e.task.get());
  ASSERT_NE(arm, nullptr);
  EXPECT_DOUBLE_EQ(arm->config().descriptor_noise, 0.05);
  EXPECT_ERROR_NAMES(compose_experiment({"arm_fitness_noise", "me", "", {"algorithm.depth=abc"}}), "algorithm.depth");
  EXPECT_ERROR_NAMES(compose_experiment({"arm_fitness_noise", "me", "", {"algorithm.dept=2"}}), "algorithm.dept");
  EXPECT_ERROR_NAMES(compose_experiment({"arm_fitness_noise", "me", "", {"task.dofz=2"}}), "task.dofz");
  EXPECT_ERROR_NAMES(compose_experiment({"arm_fitness_noise", "me", "", {"task.fitness_noise=abc"}}),
                     "task.fitness_noise");
  EXPECT_ERROR_NAMES(compose_experiment({"arm_fitness_noise", "me", "", {"task.name=cartpole"}}), "task.name");
  EXPECT_ERROR_NAMES(compose_experiment({"arm_fitness_noise", "me", "", {"extra.key=1"}}), "extra");
  // An impossible budget is refused at composition: 32 x 32 cells x depth 2 = 2048 > 1024.
  const std::string budget = error_of([] {
    compose_experiment({"arm_fitness_noise", "as", "", {"task.cells_per_dimension=32"}});
  });
  EXPECT_NE(budget.find("2048"), std::string::npos) << budget;
  EXPECT_NE(budget.find("1024"), std::string::npos) << budget;
}

TEST(ComposeExperiment, ConfigFileOverlayAndBadFiles) {
  const TempDir dir;
  const std::string good = dir.write("good.yaml", "algorithm:\n  depth: 5\nrun:\n  generations: 20\n");
  const Experiment e = compose_experiment({"arm_fitness_noise", "eme", good, {"run.generations=30"}});
  EXPECT_EQ(e.algorithm.depth, 5u);
  EXPECT_EQ(e.algorithm.samples, 2u);  // the rest of the preset stays
  EXPECT_EQ(e.run.generations, 30u);   // overrides beat the file

  const std::string bad = dir.write("bad.yaml", "algorithm: {depth: [1, 2\n");
  EXPECT_ERROR_NAMES(compose_experiment({"arm_fitness_noise", "me", bad, {}}), bad);
  EXPECT_ERROR_NAMES(load_yaml_file(bad), "malformed YAML");
  const std::string list = dir.write("list.yaml", "- 1\n- 2\n");
  EXPECT_ERROR_NAMES(compose_experiment({"arm_fitness_noise", "me", list, {}}), list);
  const std::string missing = (dir.path / "missing.yaml").string();
  EXPECT_ERROR_NAMES(compose_experiment({"arm_fitness_noise", "me", missing, {}}), missing);
  const std::string empty = dir.write("empty.yaml", "");
  EXPECT_TRUE(load_yaml_file(empty).IsMap());
}

TEST(TaskFiles, EqualTheBuiltInDefaults) {
  for (const std::string name : {"arm_fitness_noise", "arm_descriptor_noise", "arm_descriptor_noise_005"}) {
    SCOPED_TRACE(name);
    const YAML::Node node = load_yaml_file(config_directory() + "/tasks/" + name + ".yaml")["task"];
    const ArmConfig d = ArmConfig::defaults_for(name);
    // Every key is spelled out in the file and equals the default.
    EXPECT_EQ(node["name"].as<std::string>(), d.name);
    EXPECT_EQ(node["dofs"].as<std::uint64_t>(), d.dofs);
    EXPECT_DOUBLE_EQ(node["fitness_noise"].as<double>(), d.fitness_noise);
    EXPECT_DOUBLE_EQ(node["descriptor_noise"].as<double>(), d.descriptor_noise);
    EXPECT_EQ(node["cells_per_dimension"].as<std::uint64_t>(), d.cells_per_dimension);
    EXPECT_DOUBLE_EQ(node["fitness_offset"].as<double>(), d.fitness_offset);
    EXPECT_EQ(node.size(), 6u);
  }
  EXPECT_DOUBLE_EQ(ArmConfig::defaults_for("arm_fitness_noise").fitness_noise, 0.1);
  EXPECT_DOUBLE_EQ(ArmConfig::defaults_for("arm_descriptor_noise").descriptor_noise, 0.01);
  EXPECT_DOUBLE_EQ(ArmConfig::defaults_for("arm_descriptor_noise_005").descriptor_noise, 0.05);
  EXPECT_THROW(ArmConfig::defaults_for("arm"), std::invalid_argument);
}

TEST(MakeTask, RequiresANameAndRejectsBadKeys) {
  EXPECT_ERROR_NAMES(make_task(YAML::Load("{dofs: 8}"), "task"), "task.name");
  EXPECT_ERROR_NAMES(make_task(YAML::Load("{name: arm_fitness_noise, dofs: 0}"), "task"), "task.dofs");
  EXPECT_ERROR_NAMES(make_task(YAML::Load("{name: arm_fitness_noise, fitness_noise: -1}"), "task"),
                     "task.fitness_noise");
  const auto t = make_task(YAML::Load("{name: arm_descriptor_noise, dofs: 3, cells_per_dimension: 4}"), "task");
  EXPECT_EQ(t->spec().genotype.dimension(), 3u);
  EXPECT_EQ(t->spec().cells_per_dimension, (std::vector<int>{4, 4}));
  EXPECT_DOUBLE_EQ(t->spec().fitness_offset, 1.0);
  EXPECT_TRUE(t->has_ground_truth());
  // Backends register their names: both arm tasks are there, and the list is sorted for messages.
  const std::vector<std::string> names = task_names();
  EXPECT_NE(std::find(names.begin(), names.end(), "arm_fitness_noise"), names.end());
  EXPECT_NE(std::find(names.begin(), names.end(), "arm_descriptor_noise"), names.end());
  EXPECT_TRUE(std::is_sorted(names.begin(), names.end()));
}

}  // namespace
}  // namespace eqd
