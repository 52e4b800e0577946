// The module registry: a module defined and registered in this file alone (no edit of the core)
// is chosen by name from YAML, has its keys checked and read, and plans its own budget.
#include <gtest/gtest.h>
#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <random>
#include <stdexcept>
#include <string>

#include "extract_qd/core/algorithm.hpp"
#include "extract_qd/core/config_yaml.hpp"
#include "extract_qd/core/module_registry.hpp"
#include "test_support.hpp"

namespace eqd {
namespace {

// Extracts the top elite of the first `count` occupied cells (count read from the YAML key
// `cells`, stored in max_extracts: this module has no field of its own in config.hpp).
class FirstCellsExtraction final : public Extraction {
 public:
  explicit FirstCellsExtraction(std::size_t count) : count_(count) {}
  std::string name() const override { return "test_first_cells"; }
  std::size_t max_extracts_in(std::size_t capacity) const override { return std::min(count_, capacity); }
  std::vector<std::unique_ptr<Individual>> extract(GridContainer& container, Rng&) const override {
    std::vector<std::unique_ptr<Individual>> out;
    for (std::size_t cell = 0; cell < container.geometry().num_cells() && out.size() < count_; ++cell)
      if (container.top(cell) != nullptr) out.push_back(container.take(cell, 0));
    return out;
  }

 protected:
  std::string describe_extracts(const AlgorithmConfig&, std::size_t capacity) const override {
    return "the first " + std::to_string(max_extracts_in(capacity)) + " occupied cells";
  }

 private:
  std::size_t count_;
};

const RegisterModule<Extraction> kFirstCells(
    "test_first_cells",
    {{"cells"},
     [](const ConfigReader& r, AlgorithmConfig& c) { c.extraction.max_extracts = r.count("cells", 3, 1); },
     [](const AlgorithmConfig& c) { return std::make_shared<FirstCellsExtraction>(c.extraction.max_extracts); }});

AlgorithmConfig parse(const std::string& yaml) { return algorithm_config_from_yaml(YAML::Load(yaml), "algorithm"); }

using test::tiny_task;

std::vector<EvaluationResult> evaluate(const std::vector<Job>& jobs) {
  std::vector<EvaluationResult> out;
  for (const Job& job : jobs) {
    EvaluationResult r;
    r.job_id = job.id;
    for (std::uint32_t s = 0; s < job.samples; ++s) {
      r.fitness.push_back(-job.genotype.squaredNorm());
      r.descriptors.push_back(job.genotype[0]);
    }
    out.push_back(r);
  }
  return out;
}

TEST(ModuleRegistry, EveryBuiltInModuleIsRegisteredOnceUnderItsName) {
  const std::vector<std::string> selections{"crowding", "edge", "fitness_proportional", "uniform"};
  EXPECT_EQ(ModuleRegistry<Selection>::instance().names(), selections);
  const std::vector<std::string> variations{"aria_nes", "gaussian", "iso_line_dd", "pga", "polynomial"};
  EXPECT_EQ(ModuleRegistry<Variation>::instance().names(), variations);
  const std::vector<std::string> orderings{"adaptive",     "delta",       "fitness",         "low_spread",
                                           "pareto_front", "pareto_rank", "reproducibility", "sample_gated",
                                           "seniority",    "weighted"};
  EXPECT_EQ(ModuleRegistry<DepthOrdering>::instance().names(), orderings);
  const auto extractions = ModuleRegistry<Extraction>::instance().names();
  for (const char* name :
       {"none", "random_exponential", "uncertainty", "whole_container", "adaptive", "adaptive_sequential"})
    EXPECT_NE(std::find(extractions.begin(), extractions.end(), name), extractions.end()) << name;
  // Each factory builds the module it is registered under.
  AlgorithmConfig c;
  for (const auto& name : extractions) {
    c.extraction.type = name;
    EXPECT_EQ(make_extraction(c)->name(), name);
  }
}

TEST(ModuleRegistry, ANameRegisteredTwiceOrWithoutAFactoryIsAProgrammingError) {
  EXPECT_THROW(RegisterModule<Selection>(
                   "uniform", {{}, {}, [](const AlgorithmConfig&) { return std::make_shared<UniformTopSelection>(); }}),
               std::logic_error);
  EXPECT_THROW(RegisterModule<Selection>("test_no_factory", {}), std::logic_error);
  EXPECT_THROW(ModuleRegistry<Selection>::instance().find("roulette", "algorithm.selection"), std::invalid_argument);
}

TEST(ModuleRegistry, AModuleRegisteredOutsideTheCoreIsReadCheckedAndBudgeted) {
  const AlgorithmConfig c = parse("{sampling_size: 10, samples: 2, extraction: {type: test_first_cells, cells: 2}}");
  EXPECT_EQ(c.extraction.type, "test_first_cells");
  EXPECT_EQ(c.extraction.max_extracts, 2u);
  // Its own keys only, each error naming the full key.
  try {
    parse("{extraction: {type: test_first_cells, proportion: 0.5}}");
    FAIL() << "expected std::invalid_argument";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("algorithm.extraction.proportion"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("cells"), std::string::npos) << e.what();
  }
  try {
    parse("{extraction: {type: test_first_cells, cells: 0}}");
    FAIL() << "expected std::invalid_argument";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("algorithm.extraction.cells"), std::string::npos) << e.what();
  }
  // The budget is the module's: 2 extracts, (10 - 2) / 2 offspring.
  const Budget b = plan_budget(c, 4);
  EXPECT_EQ(b.max_extracts, 2u);
  EXPECT_EQ(b.offspring, 4u);
  // ... and its refusal uses the module's own description.
  try {
    plan_budget(parse("{sampling_size: 4, samples: 2, extraction: {type: test_first_cells, cells: 3}}"), 4);
    FAIL() << "expected BudgetError";
  } catch (const BudgetError& e) {
    EXPECT_NE(std::string(e.what()).find("the first 3 occupied cells"), std::string::npos) << e.what();
  }
  // It runs: after the first generation every generation re-evaluates two elites.
  ExtractQD a(c, tiny_task(), 7);
  a.tell(evaluate(a.ask()));
  const auto jobs = a.ask();
  const auto reevaluations = std::count_if(jobs.begin(), jobs.end(), [](const Job& j) { return j.reevaluation; });
  EXPECT_EQ(reevaluations, 2);
  a.tell(evaluate(jobs));
}

}  // namespace
}  // namespace eqd
