// Resource limits: configurations that would need more memory, threads or genes than the machine
// has are refused before anything is allocated, with the key and the numbers, on the one
// composition path eqd_run, the optimizer node and eqd_replay share.
#include <gtest/gtest.h>

#include <chrono>
#include <cstdlib>

#include "extract_qd/runner/experiment.hpp"
#include "extract_qd/runner/limits.hpp"

namespace eqd {
namespace {

// Composes arm EME with `overrides`; expects std::invalid_argument naming `key`, fast.
void expect_refused(const std::vector<std::string>& overrides, const std::string& key,
                    const std::string& task = "arm_fitness_noise", const std::string& algorithm = "eme") {
  const auto begin = std::chrono::steady_clock::now();
  try {
    compose_experiment({task, algorithm, "", overrides});
    ADD_FAILURE() << "accepted " << overrides.front();
  } catch (const std::invalid_argument& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("'" + key + "'"), std::string::npos) << what;
  } catch (const std::exception& e) {
    ADD_FAILURE() << overrides.front() << ": refused, but with " << typeid(e).name() << ": " << e.what();
  }
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - begin).count();
  EXPECT_LT(seconds, 2.0) << overrides.front() << " took " << seconds << " s to refuse (it allocated?)";
}

TEST(Limits, AHugeSamplingSizeIsRefusedWithItsKey) {
  expect_refused({"algorithm.sampling_size=1000000000000"}, "algorithm.sampling_size");
}

TEST(Limits, AHugeGridIsRefusedWithItsKey) {
  expect_refused({"task.cells_per_dimension=100000"}, "task.cells_per_dimension");
  expect_refused({"task.cells_per_dimension=3000"}, "task.cells_per_dimension");  // 9e6 cells x depth 8: memory
}

TEST(Limits, HugeGenotypesAreRefusedWithTheirKey) {
  expect_refused({"task.dofs=100000000"}, "task.dofs");
  expect_refused({"task.hidden_layers=[100000, 100000]"}, "task.hidden_layers", "walker", "me");
}

TEST(Limits, AbsurdThreadCountsAreRefusedWithTheirKey) { expect_refused({"run.threads=100000"}, "run.threads"); }

TEST(Limits, AHugeCorrectionIsRefusedWithItsKey) {
  // No ground truth: R re-evaluations per elite are held in memory.
  expect_refused({"run.reevaluations=100000000000"}, "run.reevaluations", "walker", "me");
}

TEST(Limits, TheMemoryFigureNamesTheNumbersAndCanBeLowered) {
  setenv("EQD_MEMORY_LIMIT_MB", "1", 1);
  try {
    compose_experiment({"arm_fitness_noise", "eme", "", {}});
    ADD_FAILURE() << "the arm fitted in 1 MB";
  } catch (const std::invalid_argument& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("1.0 MB"), std::string::npos) << what;
    EXPECT_NE(what.find("EQD_MEMORY_LIMIT_MB"), std::string::npos) << what;
  }
  unsetenv("EQD_MEMORY_LIMIT_MB");
  EXPECT_NO_THROW(compose_experiment({"arm_fitness_noise", "eme", "", {}}));
}

TEST(Limits, OrdinaryConfigurationsPass) {
  for (const char* algorithm : {"me", "eme", "as", "deep_grid", "adapt_me", "aria"})
    EXPECT_NO_THROW(compose_experiment({"arm_descriptor_noise", algorithm, "", {}})) << algorithm;
  EXPECT_NO_THROW(compose_experiment({"qdrl_walker", "epga", "", {}}));
  EXPECT_NO_THROW(compose_experiment({"ant", "eme", "", {}}));
}

}  // namespace
}  // namespace eqd
