// The uncertainty extraction (beyond EME): its weights on hand-built cells, and its draws.
#include <gtest/gtest.h>

#include <cmath>
#include <map>
#include <memory>
#include <vector>

#include "extract_qd/core/algorithm.hpp"
#include "extract_qd/core/depth_ordering.hpp"
#include "extract_qd/core/extraction.hpp"
#include "extract_qd/core/grid.hpp"
#include "test_support.hpp"

namespace eqd {
namespace {

// An individual with the given (fitness, 1-D descriptor) samples.
const auto who = test::with_samples;

GridContainer grid(std::size_t depth) {
  return GridContainer(GridGeometry({Vector::Zero(1), Vector::Ones(1)}, {4}), depth,
                       std::make_shared<FitnessRankOrdering>());
}

double phi(double z) { return 0.5 * std::erfc(-z / std::sqrt(2.0)); }

TEST(UncertaintyExtraction, AnEliteOnItsCellBorderWeighsMoreThanOneInTheMiddle) {
  GridContainer g = grid(1);
  Rng rng(0);
  std::vector<std::unique_ptr<Individual>> v;
  // Mean 0.25: the lower border of cell 1, so half its sampling distribution lies in cell 0.
  v.push_back(who(1, {{0.0, 0.24}, {0.0, 0.26}, {0.0, 0.24}, {0.0, 0.26}}));
  // Mean 0.875, 0.125 from the nearest inner border: as good as certainly in cell 3.
  v.push_back(who(2, {{0.0, 0.87}, {0.0, 0.88}, {0.0, 0.87}, {0.0, 0.88}}));
  g.insert(std::move(v), rng);
  const UncertaintyExtraction ex(1, 0.05);
  const auto w = ex.weights(g);
  ASSERT_EQ(w[1].size(), 1u);
  ASSERT_EQ(w[3].size(), 1u);
  EXPECT_NEAR(w[1][0], 0.05 + 0.5 / std::sqrt(4.0), 1e-9);
  EXPECT_NEAR(w[3][0], 0.05, 1e-12);
  // Cell 3 is an edge cell: descriptors beyond 1 land there, so only its inner border counts.
  EXPECT_EQ(ex.name(), "uncertainty");
}

TEST(UncertaintyExtraction, AChallengerThatMayTrulyBeatTheTopRaisesBothWeights) {
  GridContainer g = grid(2);
  Rng rng(0);
  std::vector<std::unique_ptr<Individual>> v;
  v.push_back(who(1, {{1.0, 0.6}, {1.2, 0.6}}));  // top: mean 1.1, variance 0.02
  v.push_back(who(2, {{1.0, 0.6}, {1.0, 0.6}}));  // mean 1.0, variance 0
  g.insert(std::move(v), rng);
  const auto w = UncertaintyExtraction(1, 0.05).weights(g);
  // Pooled variance (0.02 + 0) / 2 = 0.01; shrunk with two prior samples: (0.02 + 0.02) / 3 and
  // (0 + 0.02) / 3; standard errors squared over n = 2: 0.02 / 3 and 0.01 / 3, sum 0.01.
  const double p = phi((1.0 - 1.1) / 0.1);
  ASSERT_EQ(w[2].size(), 2u);
  EXPECT_NEAR(w[2][0], 0.05 + p / std::sqrt(2.0), 1e-9);
  EXPECT_NEAR(w[2][1], 0.05 + p / std::sqrt(2.0), 1e-9);
}

TEST(UncertaintyExtraction, DrawsInProportionToTheWeightsWithoutReplacement) {
  // Two cells: the border elite (weight 0.3) and the certain one (weight 0.05); one draw each time.
  std::map<std::uint64_t, int> drawn;
  const int trials = 4000;
  for (int t = 0; t < trials; ++t) {
    GridContainer g = grid(1);
    Rng rng(static_cast<std::uint64_t>(t));
    std::vector<std::unique_ptr<Individual>> v;
    v.push_back(who(1, {{0.0, 0.24}, {0.0, 0.26}, {0.0, 0.24}, {0.0, 0.26}}));
    v.push_back(who(2, {{0.0, 0.87}, {0.0, 0.88}, {0.0, 0.87}, {0.0, 0.88}}));
    g.insert(std::move(v), rng);
    const auto out = UncertaintyExtraction(1, 0.05).extract(g, rng);
    ASSERT_EQ(out.size(), 1u);
    ++drawn[out[0]->id];
    EXPECT_EQ(g.size(), 1u);
  }
  const double expected = 0.3 / 0.35;  // first draw of Efraimidis-Spirakis: proportional to weight
  EXPECT_NEAR(static_cast<double>(drawn[1]) / trials, expected, 0.03);
}

TEST(UncertaintyExtraction, FromTheConfigurationWithEmeBudget) {
  AlgorithmConfig c;
  c.name = "eme_uncertainty";
  c.samples = 2;
  c.depth = 8;
  c.extraction.type = "uncertainty";
  c.extraction.floor_weight = 0.1;
  const auto ex = make_extraction(c);
  EXPECT_EQ(ex->name(), "uncertainty");
  EXPECT_EQ(plan_budget(c, 256 * 8).max_extracts, 256u);
  EXPECT_EQ(plan_budget(c, 256 * 8).offspring, 384u);
  EXPECT_THROW(UncertaintyExtraction(4, 0.0), std::invalid_argument);
}

}  // namespace
}  // namespace eqd
