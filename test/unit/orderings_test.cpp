// Depth orderings on small hand-made cells: known inputs, known expected order or choice.
//
// Orderings read only `estimates` (fitness and descriptor_spread), so most cells here set the
// estimates directly; Adapt-ME also reads the samples received, so those individuals get real
// samples.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <map>
#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

#include "extract_qd/core/algorithm.hpp"
#include "extract_qd/core/depth_ordering.hpp"
#include "extract_qd/core/grid.hpp"
#include "orderings_support.hpp"

namespace eqd {
namespace {

// ---------- factory ----------

TEST(DepthOrderingFactory, EveryNameBuildsThatOrdering) {
  for (const std::string name : {"fitness", "reproducibility", "weighted", "low_spread", "delta", "seniority",
                                 "pareto_rank", "pareto_front", "adaptive"}) {
    AlgorithmConfig c;
    c.depth_ordering = name;
    EXPECT_EQ(make_depth_ordering(c)->name(), name);
  }
  AlgorithmConfig bad;
  bad.depth_ordering = "fittest";
  EXPECT_THROW(make_depth_ordering(bad), std::invalid_argument);
}

// ---------- fitness ----------

TEST(FitnessOrdering, ThroughTheGridEqualNewcomerIsRejectedBetterTakesTheTop) {
  Rng rng(0);
  GridContainer g = one_cell(1, std::make_shared<FitnessRankOrdering>());
  EXPECT_EQ(insert_one(g, who(1, 0.5, 0.0), rng), InsertStatus::kNewCell);
  EXPECT_EQ(insert_one(g, who(2, 0.5, 0.0), rng), InsertStatus::kRejected);  // a tie keeps the incumbent
  EXPECT_EQ(cell_ids(g), Ids({1}));
  EXPECT_EQ(insert_one(g, who(3, 0.5000001, 0.0), rng), InsertStatus::kNewTop);
  EXPECT_EQ(cell_ids(g), Ids({3}));

  GridContainer deep = one_cell(3, std::make_shared<FitnessRankOrdering>());
  std::vector<std::unique_ptr<Individual>> first;
  first.push_back(who(1, 0.2, 0.0));
  first.push_back(who(2, 0.8, 0.0));
  deep.insert(std::move(first), rng);
  EXPECT_EQ(cell_ids(deep), Ids({2, 1}));
  EXPECT_EQ(insert_one(deep, who(3, 0.8, 0.0), rng), InsertStatus::kKeptInDepth);  // behind the equal 2
  EXPECT_EQ(cell_ids(deep), Ids({2, 3, 1}));
  EXPECT_EQ(insert_one(deep, who(4, 0.1, 0.0), rng), InsertStatus::kRejected);  // full, worst of all
  EXPECT_EQ(insert_one(deep, who(5, 0.3, 0.0), rng), InsertStatus::kKeptInDepth);
  EXPECT_EQ(cell_ids(deep), Ids({2, 3, 5}));
}

// ---------- reproducibility ----------

TEST(ReproducibilityOrdering, LowestSpreadFirstTiesByFitnessThenIncumbent) {
  const ReproducibilityRankOrdering o;
  EXPECT_EQ(o.name(), "reproducibility");
  EXPECT_DOUBLE_EQ(reproducibility(*who(9, 1.0, 0.25)), -0.25);
  Members m;
  m.push_back(who(1, 1.0, 0.3));  // incumbents
  m.push_back(who(2, 0.5, 0.2));
  m.push_back(who(3, 0.0, 0.1));  // newcomers: most reproducible, least fit
  m.push_back(who(4, 2.0, 0.3));  // ties with 1 in spread, fitter
  m.push_back(who(5, 0.5, 0.2));  // ties with 2 in both
  Rng rng(0);
  o.arrange(m, 2, 4, rng);
  EXPECT_EQ(ids(m), Ids({3, 2, 5, 4}));  // 1 falls off although it is an incumbent
}

TEST(ReproducibilityOrdering, AtDepthOneAFitterButLessReproducibleNewcomerIsRejected) {
  Rng rng(0);
  GridContainer g = one_cell(1, std::make_shared<ReproducibilityRankOrdering>());
  insert_one(g, who(1, 0.0, 0.2), rng);
  EXPECT_EQ(insert_one(g, who(2, 5.0, 0.21), rng), InsertStatus::kRejected);
  EXPECT_EQ(insert_one(g, who(3, -5.0, 0.19), rng), InsertStatus::kNewTop);
  EXPECT_EQ(insert_one(g, who(4, -5.0, 0.19), rng), InsertStatus::kRejected);  // full tie: incumbent stays
  EXPECT_EQ(insert_one(g, who(5, -4.0, 0.19), rng), InsertStatus::kNewTop);    // same spread, fitter
  EXPECT_EQ(cell_ids(g), Ids({5}));
}

// Reproducibility is minus the spread of the descriptor samples. Noise-free samples (the arm with
// fitness noise only: every descriptor sample is the same) must have exactly zero spread, or
// orderings that compare reproducibility (low_spread, reproducibility, delta, pareto_*) decide
// on floating-point rounding instead of ties. Here the fitter of two noise-free individuals must
// come first under the reproducibility rank (a tie in reproducibility, then fitness).
TEST(ReproducibilityOrdering, NoiseFreeSamplesHaveExactlyZeroSpreadSoTiesGoToFitness) {
  auto noise_free = [](std::uint64_t id, double fitness, double x, double y) {
    auto p = std::make_unique<Individual>(id, Vector::Zero(2), 2, 500, kNoParent, 0);
    const double d[2] = {x, y};
    for (int s = 0; s < 32; ++s) p->samples.add(fitness, d);
    p->recompute_estimates(FitnessEstimator::kMedian);
    return p;
  };
  const auto probe = noise_free(1, 0.0, 0.1, 0.9);
  EXPECT_EQ(probe->estimates.descriptor_spread, 0.0) << "32 identical samples of (0.1, 0.9)";
  EXPECT_EQ(noise_free(2, 0.0, 0.7, 0.3)->estimates.descriptor_spread, 0.0) << "32 identical samples of (0.7, 0.3)";
  const ReproducibilityRankOrdering o;
  Members m;
  m.push_back(noise_free(3, 0.0, 0.5, 0.5));  // incumbent, less fit
  m.push_back(noise_free(4, 1.0, 0.1, 0.9));  // newcomer, fitter, equally reproducible
  Rng rng(0);
  o.arrange(m, 1, 1, rng);
  EXPECT_EQ(ids(m), Ids({4}));
}

// ---------- weighted ----------

TEST(WeightedOrdering, ScoreIsTheWeightedSumAndWeightsFlipTheOrder) {
  // X: fit but spread out; Y: less fit, reproducible.
  const auto x = who(1, 1.0, 0.5);
  const auto y = who(2, 0.8, 0.1);
  const WeightedOrdering even(1.0, 1.0);
  EXPECT_EQ(even.name(), "weighted");
  EXPECT_DOUBLE_EQ(even.score(*x), 0.5);  // 1.0 - 0.5
  EXPECT_DOUBLE_EQ(even.score(*y), 0.7);  // 0.8 - 0.1
  const WeightedOrdering fitness_heavy(2.0, 0.25);
  EXPECT_DOUBLE_EQ(fitness_heavy.score(*x), 1.875);  // 2 - 0.125
  EXPECT_DOUBLE_EQ(fitness_heavy.score(*y), 1.575);  // 1.6 - 0.025

  Rng rng(0);
  auto arrange = [&](const WeightedOrdering& o) {
    Members m;
    m.push_back(who(1, 1.0, 0.5));
    m.push_back(who(2, 0.8, 0.1));
    o.arrange(m, 1, 2, rng);
    return ids(m);
  };
  EXPECT_EQ(arrange(even), Ids({2, 1}));
  EXPECT_EQ(arrange(fitness_heavy), Ids({1, 2}));
  EXPECT_EQ(arrange(WeightedOrdering(1.0, 0.0)), Ids({1, 2}));  // pure fitness
  EXPECT_EQ(arrange(WeightedOrdering(0.0, 1.0)), Ids({2, 1}));  // pure reproducibility
  // The crossover: X wins when w_f * 0.2 > w_r * 0.4, i.e. w_f > 2 w_r.
  EXPECT_EQ(arrange(WeightedOrdering(2.1, 1.0)), Ids({1, 2}));
  EXPECT_EQ(arrange(WeightedOrdering(1.9, 1.0)), Ids({2, 1}));
}

TEST(WeightedOrdering, EqualScoreKeepsTheIncumbentAndWeightsMustBeFinite) {
  const WeightedOrdering o(1.0, 1.0);
  Members m;
  m.push_back(who(1, 1.0, 0.5));    // score 0.5
  m.push_back(who(2, 0.75, 0.25));  // score 0.5 as well
  Rng rng(0);
  o.arrange(m, 1, 1, rng);
  EXPECT_EQ(ids(m), Ids({1}));
  EXPECT_THROW(WeightedOrdering(std::nan(""), 1.0), std::invalid_argument);
  EXPECT_THROW(WeightedOrdering(1.0, kInf), std::invalid_argument);
}

// ---------- low spread ----------

TEST(LowSpreadOrdering, ReplacesOnlyWhenStrictlyBetterInBoth) {
  const LowSpreadOrdering o;
  EXPECT_EQ(o.name(), "low_spread");
  const auto m = who(1, 1.0, 0.2);
  EXPECT_TRUE(o.replaces(*who(2, 1.5, 0.1), *m));
  EXPECT_FALSE(o.replaces(*who(3, 1.5, 0.2), *m));   // equal spread
  EXPECT_FALSE(o.replaces(*who(4, 1.0, 0.1), *m));   // equal fitness
  EXPECT_FALSE(o.replaces(*who(5, 9.0, 0.21), *m));  // far fitter, slightly less reproducible
  EXPECT_FALSE(o.replaces(*who(6, 0.99, 0.0), *m));  // perfectly reproducible, slightly less fit
  EXPECT_FALSE(o.replaces(*who(7, 1.0, 0.2), *m));   // identical

  // At depth 1, through arrange: only the newcomer better in both enters.
  Rng rng(0);
  struct Case {
    double fitness;
    double spread;
    std::uint64_t expected_top;
  };
  for (const Case& c :
       {Case{1.5, 0.1, 2}, Case{1.5, 0.2, 1}, Case{1.0, 0.1, 1}, Case{9.0, 0.21, 1}, Case{0.99, 0.0, 1}}) {
    Members cell;
    cell.push_back(who(1, 1.0, 0.2));
    cell.push_back(who(2, c.fitness, c.spread));
    o.arrange(cell, 1, 1, rng);
    EXPECT_EQ(ids(cell), Ids({c.expected_top})) << "newcomer f=" << c.fitness << " spread=" << c.spread;
  }
}

TEST(LowSpreadOrdering, InADeepCellTheNewcomerTakesTheFirstMemberItBeatsInBoth) {
  const LowSpreadOrdering o;
  Rng rng(0);
  auto cell = [] {
    Members m;
    m.push_back(who(1, 5.0, 0.5));
    m.push_back(who(2, 3.0, 0.2));
    m.push_back(who(3, 1.0, 0.3));
    return m;
  };
  // N beats 2 and 3 in both, not 1 (less fit): it takes 2's place, 2 shifts down, 3 falls off.
  Members m = cell();
  m.push_back(who(4, 4.0, 0.1));
  o.arrange(m, 3, 3, rng);
  EXPECT_EQ(ids(m), Ids({1, 4, 2}));
  // Beating the top: everyone shifts down.
  m = cell();
  m.push_back(who(5, 6.0, 0.05));
  o.arrange(m, 3, 3, rng);
  EXPECT_EQ(ids(m), Ids({5, 1, 2}));
  // Beating nobody: joins at the end when there is room, is rejected when the cell is full.
  m = cell();
  m.push_back(who(6, 0.0, 0.9));
  o.arrange(m, 3, 4, rng);
  EXPECT_EQ(ids(m), Ids({1, 2, 3, 6}));
  m = cell();
  m.push_back(who(6, 0.0, 0.9));
  o.arrange(m, 3, 3, rng);
  EXPECT_EQ(ids(m), Ids({1, 2, 3}));
  // With room, the cell is not re-sorted by fitness: 7 is fitter than 1 but less reproducible.
  m = cell();
  m.push_back(who(7, 7.0, 0.6));
  o.arrange(m, 3, 4, rng);
  EXPECT_EQ(ids(m), Ids({1, 2, 3, 7}));
}

TEST(LowSpreadOrdering, ThroughTheGridStatusesFollowTheRule) {
  Rng rng(0);
  GridContainer g = one_cell(1, std::make_shared<LowSpreadOrdering>());
  EXPECT_EQ(insert_one(g, who(1, 1.0, 0.2), rng), InsertStatus::kNewCell);
  EXPECT_EQ(insert_one(g, who(2, 2.0, 0.2), rng), InsertStatus::kRejected);
  EXPECT_EQ(insert_one(g, who(3, 1.1, 0.19), rng), InsertStatus::kNewTop);
  EXPECT_EQ(cell_ids(g), Ids({3}));
}

// ---------- delta ----------

// Thresholds and values are binary fractions, so the comparisons at the thresholds are exact.
constexpr double kDf = 0.125;
constexpr double kDr = 0.0625;

TEST(DeltaOrdering, EachRuleAcceptsItsCaseAndANearMissIsRejected) {
  const DeltaOrdering o(kDf, kDr);
  EXPECT_EQ(o.name(), "delta");
  const auto m = who(1, 1.0, 0.25);  // reproducibility -0.25
  // Rule 1: fitness gains at least delta_f, whatever the reproducibility loss (here 0.25 > delta_r).
  EXPECT_TRUE(o.replaces(*who(2, 1.0 + kDf, 0.5), *m));
  EXPECT_FALSE(o.replaces(*who(3, 1.0 + kDf / 2, 0.5), *m));  // gains less than delta_f, loses too much
  // Rule 2: fitness gains (a little) and reproducibility loses at most delta_r.
  EXPECT_TRUE(o.replaces(*who(4, 1.0078125, 0.25 + kDr), *m));
  EXPECT_TRUE(o.replaces(*who(5, 1.0078125, 0.25), *m));
  EXPECT_FALSE(o.replaces(*who(6, 1.0078125, 0.25 + kDr + 0.0078125), *m));  // loses a bit more than delta_r
  // Rule 3: reproducibility gains at least delta_r and fitness loses at most delta_f.
  EXPECT_TRUE(o.replaces(*who(7, 1.0 - kDf, 0.25 - kDr), *m));
  EXPECT_FALSE(o.replaces(*who(8, 1.0 - kDf, 0.25 - kDr + 0.0078125), *m));  // gains less than delta_r
  EXPECT_FALSE(o.replaces(*who(9, 1.0 - kDf - 0.0078125, 0.25 - kDr), *m));  // loses more than delta_f
  // Neither gains: an identical newcomer, or one better in nothing, never replaces.
  EXPECT_FALSE(o.replaces(*who(10, 1.0, 0.25), *m));
  EXPECT_FALSE(o.replaces(*who(11, 0.9, 0.3), *m));
  // A reproducibility gain below delta_r with equal fitness is not enough.
  EXPECT_FALSE(o.replaces(*who(12, 1.0, 0.25 - kDr / 2), *m));
}

TEST(DeltaOrdering, ThresholdsMoveTheDecisionAndZeroThresholdsAcceptAnyStrictGain) {
  const auto m = who(1, 1.0, 0.25);
  const auto fitter_spread = who(2, 1.25, 0.75);                          // +0.25 fitness, -0.5 reproducibility
  EXPECT_TRUE(DeltaOrdering(0.25, 0.0).replaces(*fitter_spread, *m));     // rule 1 at its threshold
  EXPECT_FALSE(DeltaOrdering(0.375, 0.25).replaces(*fitter_spread, *m));  // below delta_f, loses > delta_r
  EXPECT_TRUE(DeltaOrdering(0.375, 0.5).replaces(*fitter_spread, *m));    // rule 2 with a larger delta_r

  const DeltaOrdering zero(0.0, 0.0);
  EXPECT_TRUE(zero.replaces(*who(3, 1.0000001, 5.0), *m));   // any fitness gain (rule 1 with delta_f = 0)
  EXPECT_TRUE(zero.replaces(*who(4, 1.0, 0.2499), *m));      // equal fitness, better reproducibility
  EXPECT_FALSE(zero.replaces(*who(5, 0.9999999, 0.0), *m));  // any fitness loss
  EXPECT_FALSE(zero.replaces(*who(6, 1.0, 0.25), *m));

  EXPECT_THROW(DeltaOrdering(-0.1, 0.0), std::invalid_argument);
  EXPECT_THROW(DeltaOrdering(0.0, -0.1), std::invalid_argument);
  EXPECT_THROW(DeltaOrdering(std::nan(""), 0.0), std::invalid_argument);
  EXPECT_THROW(DeltaOrdering(0.0, kInf), std::invalid_argument);
}

TEST(DeltaOrdering, AtDepthOneThroughArrangeAndFromTheFactory) {
  AlgorithmConfig c;
  c.depth_ordering = "delta";
  c.ordering.delta_fitness = kDf;
  c.ordering.delta_reproducibility = kDr;
  const auto o = make_depth_ordering(c);
  ASSERT_EQ(o->name(), "delta");
  Rng rng(0);
  GridContainer g = one_cell(1, o);
  insert_one(g, who(1, 1.0, 0.25), rng);
  EXPECT_EQ(insert_one(g, who(2, 1.0 + kDf / 2, 0.5), rng), InsertStatus::kRejected);
  EXPECT_EQ(insert_one(g, who(3, 1.0 - kDf, 0.25 - kDr), rng), InsertStatus::kNewTop);  // rule 3
  EXPECT_EQ(cell_ids(g), Ids({3}));
  EXPECT_EQ(insert_one(g, who(4, 0.875 + kDf, 1.0), rng), InsertStatus::kNewTop);  // rule 1 against 3
  EXPECT_EQ(cell_ids(g), Ids({4}));
}

// ---------- seniority (Deep-Grid) ----------

TEST(SeniorityOrdering, ANewcomerAlwaysEntersAndTheCellIsSortedByFitness) {
  const SeniorityOrdering o;
  EXPECT_EQ(o.name(), "seniority");
  Rng rng(0);
  // Depth 1: a far worse newcomer still replaces the incumbent.
  GridContainer g = one_cell(1, std::make_shared<SeniorityOrdering>());
  insert_one(g, who(1, 1.0, 0.0), rng);
  EXPECT_EQ(insert_one(g, who(2, -100.0, 0.0), rng), InsertStatus::kNewTop);
  EXPECT_EQ(cell_ids(g), Ids({2}));
  // Room left: the newcomer joins and the cell is re-sorted best first.
  Members m;
  m.push_back(who(1, 3.0, 0.0));
  m.push_back(who(2, 1.0, 0.0));
  m.push_back(who(3, 2.0, 0.0));
  m.push_back(who(4, -1.0, 0.0));
  o.arrange(m, 2, 5, rng);
  EXPECT_EQ(ids(m), Ids({1, 3, 2, 4}));
}

TEST(SeniorityOrdering, AFullCellKeepsItsLatestArrivalsAndDropsTheOldest) {
  const SeniorityOrdering o;  // the default: Deep-Grid's latest arrivals
  Rng rng(0);
  // Incumbents born in generations 3, 1, 2 (fitness order), newcomers of generation 4.
  Members m;
  m.push_back(who(7, 9.0, 0.0));
  m.back()->birth_generation = 3;
  m.push_back(who(2, 8.0, 0.0));  // the oldest, and the second fittest
  m.back()->birth_generation = 1;
  m.push_back(who(5, 1.0, 0.0));
  m.back()->birth_generation = 2;
  m.push_back(who(11, -5.0, 0.0));
  m.back()->birth_generation = 4;
  o.arrange(m, 3, 3, rng);
  EXPECT_EQ(ids(m), Ids({7, 5, 11})) << "the oldest (2) leaves, however fit; the rest by fitness";
  // Two newcomers of one batch into a full cell of depth 2: within a generation, the later job id
  // counts as the later arrival, so both newcomers stay.
  Members n;
  n.push_back(who(3, 4.0, 0.0));
  n.back()->birth_generation = 1;
  n.push_back(who(4, 3.0, 0.0));
  n.back()->birth_generation = 1;
  n.push_back(who(9, 0.5, 0.0));
  n.back()->birth_generation = 2;
  n.push_back(who(8, 2.0, 0.0));
  n.back()->birth_generation = 2;
  o.arrange(n, 2, 2, rng);
  EXPECT_EQ(ids(n), Ids({8, 9}));
  // The same rule through the factory and the container, over many batches: after each
  // insert the cell holds exactly the `depth` newest ids.
  AlgorithmConfig c;
  c.depth_ordering = "seniority";
  c.depth = 4;
  GridContainer g = one_cell(4, make_depth_ordering(c));
  std::uint64_t id = 1;
  for (std::uint64_t gen = 0; gen < 6; ++gen) {
    std::vector<std::unique_ptr<Individual>> batch;
    for (int k = 0; k < 3; ++k) {
      batch.push_back(who(id, std::sin(static_cast<double>(id)), 0.0));
      batch.back()->birth_generation = gen;
      ++id;
    }
    g.insert(std::move(batch), rng);
    Ids held = cell_ids(g);
    std::sort(held.begin(), held.end());
    Ids newest;
    for (std::uint64_t k = (id - 1 >= 4 ? id - 4 : 1); k < id; ++k) newest.push_back(k);
    EXPECT_EQ(held, newest) << "generation " << gen;
  }
}

TEST(SeniorityOrdering, RandomReplacementOverwritesEverySlotRoughlyUniformly) {
  const SeniorityOrdering o(SeniorityOrdering::Replacement::kRandom);
  const int trials = 8000;
  std::map<std::uint64_t, int> overwritten;
  for (int seed = 0; seed < trials; ++seed) {
    Members m;
    for (std::uint64_t id = 1; id <= 4; ++id) m.push_back(who(id, 5.0 - static_cast<double>(id), 0.0));  // 4 3 2 1
    m.push_back(who(5, 2.5, 0.0));  // the newcomer, between 2 and 3
    Rng rng(static_cast<std::uint64_t>(seed));
    o.arrange(m, 4, 4, rng);
    ASSERT_EQ(m.size(), 4u);
    const Ids got = ids(m);
    ASSERT_NE(std::find(got.begin(), got.end(), 5u), got.end()) << "the newcomer must always enter";
    for (std::size_t r = 1; r < m.size(); ++r)
      ASSERT_GE(m[r - 1]->estimates.fitness, m[r]->estimates.fitness) << "seed " << seed;
    for (std::uint64_t id = 1; id <= 4; ++id)
      if (std::find(got.begin(), got.end(), id) == got.end()) ++overwritten[id];
  }
  ASSERT_EQ(overwritten.size(), 4u) << "every slot, the top included, must get overwritten";
  // Chi-square with 3 degrees of freedom: the 99.9% quantile is 16.27.
  const double expected = trials / 4.0;
  double chi2 = 0.0;
  for (const auto& [id, n] : overwritten) chi2 += (n - expected) * (n - expected) / expected;
  EXPECT_LT(chi2, 16.27);
}

}  // namespace
}  // namespace eqd
