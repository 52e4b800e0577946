// The waiting-first extraction (beyond EME, preset eme_gated_waiting): members a sample gate holds
// below a less fit member are re-sampled first; everything else is drawn as EME draws.
#include <gtest/gtest.h>

#include <map>
#include <memory>
#include <set>
#include <stdexcept>
#include <vector>

#include "extract_qd/core/algorithm.hpp"
#include "extract_qd/core/config_yaml.hpp"
#include "extract_qd/core/depth_ordering.hpp"
#include "extract_qd/core/extraction.hpp"
#include "extract_qd/core/grid.hpp"
#include "test_support.hpp"

namespace eqd {
namespace {

// An individual with the given (fitness, 1-D descriptor) samples.
const auto who = test::with_samples;

void add(GridContainer& g, std::unique_ptr<Individual> p, Rng& rng) {
  std::vector<std::unique_ptr<Individual>> v;
  v.push_back(std::move(p));
  g.insert(std::move(v), rng);
}

// Cell 0: elite 1 (four samples, fitness 1.0), then newcomer 2 (two samples whose descriptors
// differ, fitness 2.0): the gate holds 2 below 1, so 2 waits. Cell 2: 3 above 4 by fitness, and
// newcomer 5 (fitness 0.7, below 3 only): nobody there waits.
GridContainer gated_grid(Rng& rng) {
  GridContainer g(GridGeometry({Vector::Zero(1), Vector::Ones(1)}, {4}), 8,
                  std::make_shared<SampleGatedOrdering>(4, true));
  add(g, who(1, {{1.0, 0.1}, {1.0, 0.1}, {1.0, 0.1}, {1.0, 0.1}}), rng);
  add(g, who(2, {{2.0, 0.12}, {2.0, 0.08}}), rng);
  add(g, who(3, {{1.0, 0.6}, {1.0, 0.6}}), rng);
  add(g, who(4, {{0.5, 0.6}, {0.5, 0.6}}), rng);
  add(g, who(5, {{0.7, 0.61}, {0.7, 0.59}}), rng);
  return g;
}

std::vector<std::uint64_t> ids(const std::vector<std::unique_ptr<Individual>>& out) {
  std::vector<std::uint64_t> v;
  for (const auto& p : out) v.push_back(p->id);
  return v;
}

TEST(WaitingFirstExtraction, TellsWhoWaitsBelowALessFitMember) {
  Rng rng(0);
  const GridContainer g = gated_grid(rng);
  ASSERT_EQ(ids(g.cells()[0]), (std::vector<std::uint64_t>{1, 2}));  // the gate held 2 below 1
  ASSERT_EQ(ids(g.cells()[2]), (std::vector<std::uint64_t>{3, 5, 4}));
  EXPECT_FALSE(waits_below_a_less_fit_member(g.cells()[0], 0));
  EXPECT_TRUE(waits_below_a_less_fit_member(g.cells()[0], 1));
  for (std::size_t r = 0; r < 3; ++r) EXPECT_FALSE(waits_below_a_less_fit_member(g.cells()[2], r)) << r;
}

TEST(WaitingFirstExtraction, TheWaitingMemberIsAlwaysTakenFirst) {
  const RandomExponentialExtraction waiting(1, true);
  const RandomExponentialExtraction eme(1);
  EXPECT_EQ(waiting.name(), "waiting_first");
  int eme_took_it = 0;
  for (std::uint64_t seed = 0; seed < 200; ++seed) {
    Rng rng(seed);
    GridContainer g = gated_grid(rng);
    Rng draw(seed);
    EXPECT_EQ(ids(waiting.extract(g, draw)), (std::vector<std::uint64_t>{2})) << seed;
    EXPECT_EQ(g.size(), 4u);
    Rng rng2(seed);
    GridContainer h = gated_grid(rng2);
    Rng draw2(seed);
    eme_took_it += ids(eme.extract(h, draw2)) == std::vector<std::uint64_t>{2};
  }
  // EME weighs slot (0, 1) exp(-1) against 1 + exp(-1) + 1 + exp(-1) + exp(-2) for the others:
  // about 12 % of the draws, far from always.
  EXPECT_GT(eme_took_it, 10);
  EXPECT_LT(eme_took_it, 45);
}

TEST(WaitingFirstExtraction, TheRestOfTheCountIsEmesDraw) {
  // Count 3: the waiting member, then two of the four others; over many draws each of those is
  // taken, and the top of cell 0 (rank 0) more often than cell 2's rank 2.
  std::map<std::uint64_t, int> taken;
  for (std::uint64_t seed = 0; seed < 2000; ++seed) {
    Rng rng(seed);
    GridContainer g = gated_grid(rng);
    const auto out = RandomExponentialExtraction(3, true).extract(g, rng);
    ASSERT_EQ(out.size(), 3u);
    const auto v = ids(out);
    EXPECT_EQ(std::set<std::uint64_t>(v.begin(), v.end()).count(2), 1u) << seed;
    for (auto id : v) ++taken[id];
  }
  EXPECT_EQ(taken[2], 2000);
  for (std::uint64_t id : {1, 3, 4, 5}) EXPECT_GT(taken[id], 100) << id;
  EXPECT_GT(taken[1], taken[4]);
  EXPECT_GT(taken[3], taken[4]);
}

TEST(WaitingFirstExtraction, WithoutWaitingMembersItDrawsExactlyWhatEmeDraws) {
  for (std::uint64_t seed = 0; seed < 50; ++seed) {
    auto fitness_ranked = [seed]() {
      GridContainer g(GridGeometry({Vector::Zero(1), Vector::Ones(1)}, {4}), 8,
                      std::make_shared<FitnessRankOrdering>());
      Rng rng(seed);
      for (std::uint64_t id = 1; id <= 12; ++id)
        add(g, who(id, {{static_cast<double>(id % 5), 0.08 * static_cast<double>(id)}}), rng);
      return g;
    };
    GridContainer a = fitness_ranked();
    GridContainer b = fitness_ranked();
    Rng ra(seed + 7), rb(seed + 7);
    EXPECT_EQ(ids(RandomExponentialExtraction(5, true).extract(a, ra)),
              ids(RandomExponentialExtraction(5).extract(b, rb)))
        << seed;
  }
}

TEST(WaitingFirstExtraction, FromTheConfigurationWithEmesBudget) {
  const YAML::Node node = YAML::Load(
      "algorithm:\n  name: x\n  samples: 2\n  depth: 8\n  extraction: {type: waiting_first, proportion: 0.25}\n");
  AlgorithmConfig c = algorithm_config_from_yaml(node["algorithm"]);
  const auto ex = make_extraction(c);
  EXPECT_EQ(ex->name(), "waiting_first");
  EXPECT_EQ(plan_budget(c, 256 * 8).max_extracts, 256u);
  EXPECT_EQ(plan_budget(c, 256 * 8).offspring, 384u);
  try {
    algorithm_config_from_yaml(YAML::Load("name: x\nextraction: {type: waiting_first, floor_weight: 0.2}\n"));
    FAIL() << "floor_weight is not a waiting_first key";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("algorithm.extraction.floor_weight"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace eqd
