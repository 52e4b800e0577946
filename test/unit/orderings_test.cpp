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

namespace eqd {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

// An individual of a 1-D descriptor space at `descriptor` with `samples` samples of `fitness`
// (so its median and mean are `fitness`), then the descriptor spread set to `spread`.
std::unique_ptr<Individual> who(std::uint64_t id, double fitness, double spread, std::size_t samples = 1,
                                double descriptor = 0.5) {
  auto p = std::make_unique<Individual>(id, Vector::Constant(2, static_cast<double>(id)), 1, 50, kNoParent, 0);
  for (std::size_t s = 0; s < samples; ++s) p->samples.add(fitness, &descriptor);
  p->recompute_estimates(FitnessEstimator::kMedian);
  p->estimates.descriptor_spread = spread;
  return p;
}

std::vector<std::uint64_t> ids(const Members& m) {
  std::vector<std::uint64_t> out;
  for (const auto& p : m) out.push_back(p ? p->id : 0);
  return out;
}

using Ids = std::vector<std::uint64_t>;

// A one-cell grid of the given depth and ordering (descriptor space [0, 1], one bin).
GridContainer one_cell(std::size_t depth, std::shared_ptr<const DepthOrdering> ordering) {
  return GridContainer(GridGeometry({Vector::Zero(1), Vector::Ones(1)}, {1}), depth, std::move(ordering));
}

std::vector<std::unique_ptr<Individual>> batch(std::unique_ptr<Individual> a) {
  std::vector<std::unique_ptr<Individual>> v;
  v.push_back(std::move(a));
  return v;
}

InsertStatus insert_one(GridContainer& g, std::unique_ptr<Individual> a, Rng& rng) {
  return g.insert(batch(std::move(a)), rng).status.at(0);
}

Ids cell_ids(const GridContainer& g, std::size_t cell = 0) { return ids(g.cells()[cell]); }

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

// ---------- Pareto rank ----------

// A (5, -0.5), B (3, -0.1), F (4, -0.3) are non-dominated; C (4, -0.6) is dominated by A and F;
// D (2, -0.2) by B; E (1, -0.7) by everyone, C and D included, so it is on the third front.
Members pareto_set() {
  Members m;
  m.push_back(who(1, 5.0, 0.5));  // A
  m.push_back(who(2, 3.0, 0.1));  // B
  m.push_back(who(3, 4.0, 0.6));  // C
  m.push_back(who(4, 2.0, 0.2));  // D
  m.push_back(who(5, 1.0, 0.7));  // E
  m.push_back(who(6, 4.0, 0.3));  // F
  return m;
}

TEST(ParetoRanks, HandMadeSetHasKnownRanks) {
  const Members m = pareto_set();
  std::vector<const Individual*> v;
  for (const auto& p : m) v.push_back(p.get());
  EXPECT_EQ(pareto_ranks(v), (std::vector<std::size_t>{0, 0, 1, 1, 2, 0}));
  // Identical points do not dominate each other; equal fitness with better reproducibility does.
  const auto a = who(1, 1.0, 0.5);
  const auto b = who(2, 1.0, 0.5);
  const auto c = who(3, 1.0, 0.25);
  EXPECT_EQ(pareto_ranks({a.get(), b.get()}), (std::vector<std::size_t>{0, 0}));
  EXPECT_EQ(pareto_ranks({a.get(), b.get(), c.get()}), (std::vector<std::size_t>{1, 1, 0}));
  EXPECT_TRUE(pareto_ranks({}).empty());
}

TEST(ParetoRankOrdering, OrdersByRankThenFitnessAndTruncates) {
  const ParetoRankOrdering o;
  EXPECT_EQ(o.name(), "pareto_rank");
  Rng rng(0);
  Members m = pareto_set();
  o.arrange(m, 2, 10, rng);
  EXPECT_EQ(ids(m), Ids({1, 6, 2, 3, 4, 5}));  // rank 0: A F B; rank 1: C D; rank 2: E
  m = pareto_set();
  o.arrange(m, 2, 4, rng);
  EXPECT_EQ(ids(m), Ids({1, 6, 2, 3}));
  // The fittest of all (C is fitter than B) still comes after the whole first front.
  m = pareto_set();
  o.arrange(m, 6, 3, rng);
  EXPECT_EQ(ids(m), Ids({1, 6, 2}));
}

// ---------- Pareto front (MOME-X) ----------

// A front of (fitness, reproducibility): P1 (0, 0), P2 (1, -0.25), P3 (3, -0.5), P4 (4, -1).
// Spans: fitness 4, reproducibility 1. Crowding: P2 = (3 - 0) / 4 + (0 - -0.5) / 1 = 1.25,
// P3 = (4 - 1) / 4 + (-0.25 - -1) / 1 = 1.5, P1 and P4 +inf.
Members front4() {
  Members m;
  m.push_back(who(1, 0.0, 0.0));
  m.push_back(who(2, 1.0, 0.25));
  m.push_back(who(3, 3.0, 0.5));
  m.push_back(who(4, 4.0, 1.0));
  return m;
}

TEST(CrowdingDistances, ExtremesAreInfiniteInteriorExact) {
  Members m = front4();
  std::vector<const Individual*> v;
  for (const auto& p : m) v.push_back(p.get());
  const std::vector<double> d = crowding_distances(v);
  ASSERT_EQ(d.size(), 4u);
  EXPECT_EQ(d[0], kInf);
  EXPECT_DOUBLE_EQ(d[1], 1.25);
  EXPECT_DOUBLE_EQ(d[2], 1.5);
  EXPECT_EQ(d[3], kInf);
  // The input order does not matter.
  std::reverse(v.begin(), v.end());
  const std::vector<double> r = crowding_distances(v);
  EXPECT_EQ(r[0], kInf);
  EXPECT_DOUBLE_EQ(r[1], 1.5);
  EXPECT_DOUBLE_EQ(r[2], 1.25);
  EXPECT_EQ(r[3], kInf);
  // Five points: an extra P5 (2, -0.375) between P2 and P3.
  const auto p5 = who(5, 2.0, 0.375);
  std::vector<const Individual*> five{m[0].get(), m[1].get(), p5.get(), m[2].get(), m[3].get()};
  const std::vector<double> f = crowding_distances(five);
  EXPECT_DOUBLE_EQ(f[1], (2.0 - 0.0) / 4 + (0.0 - -0.375) / 1);   // 0.875
  EXPECT_DOUBLE_EQ(f[2], (3.0 - 1.0) / 4 + (-0.25 - -0.5) / 1);   // 0.75
  EXPECT_DOUBLE_EQ(f[3], (4.0 - 2.0) / 4 + (-0.375 - -1.0) / 1);  // 1.125
  // Two members or fewer: all extremes.
  EXPECT_EQ(crowding_distances({m[0].get(), m[1].get()}), (std::vector<double>{kInf, kInf}));
  EXPECT_EQ(crowding_distances({m[0].get()}), (std::vector<double>{kInf}));
}

TEST(ParetoFrontOrdering, KeepsOnlyTheNonDominatedOrderedByFitness) {
  const ParetoFrontOrdering o;
  EXPECT_EQ(o.name(), "pareto_front");
  Rng rng(0);
  Members m = pareto_set();
  o.arrange(m, 2, 8, rng);
  EXPECT_EQ(ids(m), Ids({1, 6, 2}));  // A F B, by fitness; C D E dominated and dropped
  // A newcomer dominating the whole front replaces it.
  m = pareto_set();
  m.push_back(who(7, 6.0, 0.05));
  o.arrange(m, 6, 8, rng);
  EXPECT_EQ(ids(m), Ids({7}));
}

TEST(ParetoFrontOrdering, BoundedFrontDropsTheMostCrowded) {
  const ParetoFrontOrdering o;
  Rng rng(0);
  Members m = front4();
  m.push_back(who(9, 0.5, 0.9));  // dominated by P2 (1, -0.25): dropped before any crowding
  o.arrange(m, 4, 3, rng);
  EXPECT_EQ(ids(m), Ids({4, 3, 1}));  // P2 (1.25) was more crowded than P3 (1.5)
  // The five-point front (P5 (2, -0.375) added): P5 is the most crowded (0.75, against P2 0.875
  // and P3 1.125), so depth 4 drops only P5. Depth 2 then drops P2 (1.25 against P3 1.5,
  // recomputed on P1 P2 P3 P4), then P3, the only interior point left.
  m = front4();
  m.push_back(who(5, 2.0, 0.375));
  o.arrange(m, 4, 4, rng);
  EXPECT_EQ(ids(m), Ids({4, 3, 2, 1}));
  m = front4();
  m.push_back(who(5, 2.0, 0.375));
  o.arrange(m, 4, 2, rng);
  EXPECT_EQ(ids(m), Ids({4, 1}));
}

TEST(ParetoFrontOrdering, ThroughTheGrid) {
  Rng rng(0);
  GridContainer g = one_cell(8, std::make_shared<ParetoFrontOrdering>());
  EXPECT_EQ(insert_one(g, who(1, 1.0, 0.5), rng), InsertStatus::kNewCell);
  EXPECT_EQ(insert_one(g, who(2, 0.5, 0.1), rng), InsertStatus::kKeptInDepth);  // a trade-off
  EXPECT_EQ(insert_one(g, who(3, 0.4, 0.2), rng), InsertStatus::kRejected);     // dominated by 2
  EXPECT_EQ(insert_one(g, who(4, 2.0, 0.6), rng), InsertStatus::kNewTop);       // fittest trade-off
  EXPECT_EQ(cell_ids(g), Ids({4, 1, 2}));
  EXPECT_EQ(insert_one(g, who(5, 1.5, 0.05), rng), InsertStatus::kKeptInDepth);  // dominates 1 and 2
  EXPECT_EQ(cell_ids(g), Ids({4, 5}));
  EXPECT_EQ(g.size(), 2u);
}

// ---------- adaptive (Adapt-ME) ----------

// The parallel Adapt-ME (preset adapt_me_parallel) judges each newcomer against the last elite
// of its cell (the paper's rules; the old form challenged elites a newcomer *beat*, reversed).
TEST(AdaptiveOrdering, ABetterNewcomerOnFewerSamplesWaitsAndChallengesNobody) {
  Rng rng(0);
  GridContainer g = one_cell(1, std::make_shared<AdaptiveSamplingOrdering>());
  EXPECT_EQ(insert_one(g, who(1, 1.0, 0.0, 3), rng), InsertStatus::kNewCell);
  EXPECT_EQ(insert_one(g, who(2, 2.0, 0.0, 1), rng), InsertStatus::kDeferred);
  ASSERT_EQ(g.pending().size(), 1u);
  EXPECT_EQ(g.pending()[0]->id, 2u);
  EXPECT_EQ(g.pending()[0]->required_samples, 3u);  // the elite's count
  EXPECT_EQ(cell_ids(g), Ids({1}));
  EXPECT_FALSE(g.cells()[0][0]->challenged);
  // A second one waits behind the first.
  EXPECT_EQ(insert_one(g, who(3, 1.5, 0.0, 2), rng), InsertStatus::kDeferred);
  ASSERT_EQ(g.pending().size(), 2u);
  EXPECT_EQ(g.pending()[1]->id, 3u);
}

TEST(AdaptiveOrdering, ANewcomerNoBetterThanTheLastEliteIsDroppedAndTheCellChallenged) {
  Rng rng(0);
  GridContainer g = one_cell(2, std::make_shared<AdaptiveSamplingOrdering>());
  insert_one(g, who(1, 1.0, 0.0, 3), rng);
  // Room: kept in depth whatever its samples, nobody challenged.
  EXPECT_EQ(insert_one(g, who(2, 0.5, 0.0, 1), rng), InsertStatus::kKeptInDepth);
  for (const auto& m : g.cells()[0]) EXPECT_FALSE(m->challenged) << m->id;
  // Full, and worse than the last elite (2): rejected, both elites challenged.
  EXPECT_EQ(insert_one(g, who(3, 0.1, 0.0, 1), rng), InsertStatus::kRejected);
  EXPECT_EQ(cell_ids(g), Ids({1, 2}));
  EXPECT_TRUE(g.pending().empty());
  for (const auto& m : g.cells()[0]) EXPECT_TRUE(m->challenged) << m->id;
  // Better than the last elite (1 sample) with as many samples: enters, the last elite leaves.
  EXPECT_EQ(insert_one(g, who(5, 2.0, 0.0, 1), rng), InsertStatus::kNewTop);
  EXPECT_EQ(cell_ids(g), Ids({5, 1}));
  EXPECT_TRUE(g.pending().empty());
  EXPECT_EQ(g.cells()[0][0]->required_samples, 0u);
  // Equal fitness is no better: rejected at depth 1, and the elite challenged.
  GridContainer one = one_cell(1, std::make_shared<AdaptiveSamplingOrdering>());
  insert_one(one, who(1, 1.0, 0.0, 3), rng);
  EXPECT_EQ(insert_one(one, who(4, 1.0, 0.0, 9), rng), InsertStatus::kRejected);
  EXPECT_TRUE(one.pending().empty());
  EXPECT_TRUE(one.cells()[0][0]->challenged);
}

TEST(AdaptiveOrdering, OnlyTheLastEliteDecides) {
  Rng rng(0);
  GridContainer g = one_cell(3, std::make_shared<AdaptiveSamplingOrdering>());
  std::vector<std::unique_ptr<Individual>> cell;
  cell.push_back(who(1, 3.0, 0.0, 5));
  cell.push_back(who(2, 2.0, 0.0, 2));
  cell.push_back(who(3, 1.0, 0.0, 1));
  g.insert(std::move(cell), rng);
  ASSERT_EQ(cell_ids(g), Ids({1, 2, 3}));
  // Beats 3 (1 sample) on as many samples: enters between 1 and 2, whatever 1 and 2 hold.
  EXPECT_EQ(insert_one(g, who(4, 2.5, 0.0, 1), rng), InsertStatus::kKeptInDepth);
  EXPECT_EQ(cell_ids(g), Ids({1, 4, 2}));
  for (const auto& m : g.cells()[0]) EXPECT_FALSE(m->challenged) << m->id;
  // Now the last elite is 2 (2 samples): a 1-sample newcomer above it must wait for 2.
  EXPECT_EQ(insert_one(g, who(5, 9.0, 0.0, 1), rng), InsertStatus::kDeferred);
  EXPECT_EQ(g.pending().at(0)->required_samples, 2u);
}

TEST(AdaptiveOrdering, ABufferedNewcomerIsJudgedAgainOnItsReturn) {
  const AdaptiveSamplingOrdering o;
  Rng rng(0);
  // Enough samples (4 of 3) and better: enters, waiting cleared.
  Members m;
  m.push_back(who(1, 1.0, 0.0, 3));
  auto back = who(2, 2.0, 0.0, 4);
  back->required_samples = 3;
  m.push_back(std::move(back));
  Members deferred;
  o.arrange_or_defer(m, 1, 1, rng, deferred);
  EXPECT_TRUE(deferred.empty());
  ASSERT_EQ(ids(m), Ids({2}));
  EXPECT_EQ(m[0]->required_samples, 0u);
  // Not enough yet (2 of 5) and still better: waits again for the elite's count.
  m.clear();
  m.push_back(who(1, 1.0, 0.0, 5));
  back = who(3, 2.0, 0.0, 2);
  back->required_samples = 5;
  m.push_back(std::move(back));
  o.arrange_or_defer(m, 1, 1, rng, deferred);
  ASSERT_EQ(ids(deferred), Ids({3}));
  EXPECT_EQ(deferred[0]->required_samples, 5u);
  ASSERT_EQ(ids(m), Ids({1}));
  EXPECT_FALSE(m[0]->challenged);
  // No longer better: dropped, and the elite challenged.
  deferred.clear();
  m.clear();
  m.push_back(who(1, 1.0, 0.0, 5));
  back = who(4, 0.5, 0.0, 2);
  back->required_samples = 5;
  m.push_back(std::move(back));
  o.arrange_or_defer(m, 1, 1, rng, deferred);
  EXPECT_TRUE(deferred.empty());
  ASSERT_EQ(ids(m), Ids({1}));
  EXPECT_TRUE(m[0]->challenged);
}

// ---------- sample_gated (beyond EME) ----------

TEST(SampleGatedOrdering, ANewcomerNeverRanksAboveAMemberWithMoreGatedSamples) {
  const SampleGatedOrdering o(4);
  EXPECT_EQ(o.name(), "sample_gated");
  Rng rng(0);
  // Incumbents: 1 (fitness 1.0, 6 samples) over 2 (0.5, 1 sample).
  Members m;
  m.push_back(who(1, 1.0, 0.0, 6));
  m.push_back(who(2, 0.5, 0.0, 1));
  m.push_back(who(3, 3.0, 0.0, 2));  // fitter than both, 2 samples: below 1 (4 counted), above 2
  o.arrange(m, 2, 3, rng);
  EXPECT_EQ(ids(m), Ids({1, 3, 2}));
  // With as many gated samples (the gate caps the elite's 6 at 4) it takes the top.
  m.push_back(who(4, 2.0, 0.0, 4));
  o.arrange(m, 3, 3, rng);
  EXPECT_EQ(ids(m), Ids({4, 1, 3})) << "4 counts 4 samples, as many as 1: fitness puts it on top";
  // A less fit newcomer goes below by fitness whatever its samples; the last falls off.
  m.push_back(who(5, -1.0, 0.0, 50));
  o.arrange(m, 3, 3, rng);
  EXPECT_EQ(ids(m), Ids({4, 1, 3}));
  EXPECT_THROW(SampleGatedOrdering(0), std::invalid_argument);
}

TEST(SampleGatedOrdering, FromTheFactoryWithItsGate) {
  AlgorithmConfig c;
  c.depth_ordering = "sample_gated";
  c.ordering.gate = 2;
  const auto o = make_depth_ordering(c);
  ASSERT_EQ(o->name(), "sample_gated");
  Rng rng(0);
  GridContainer g = one_cell(3, o);
  insert_one(g, who(1, 1.0, 0.0, 5), rng);
  // 2 samples reach the gate of 2: the fitter newcomer takes the top.
  EXPECT_EQ(insert_one(g, who(2, 2.0, 0.0, 2), rng), InsertStatus::kNewTop);
  // 1 sample does not: below both, though fitter than both.
  EXPECT_EQ(insert_one(g, who(3, 9.0, 0.0, 1), rng), InsertStatus::kKeptInDepth);
  EXPECT_EQ(cell_ids(g), Ids({2, 1, 3}));
}

TEST(AdaptiveOrdering, PlainArrangeIsFitnessRank) {
  const AdaptiveSamplingOrdering o;
  EXPECT_EQ(o.name(), "adaptive");
  Members m;
  m.push_back(who(1, 1.0, 0.0, 9));
  m.push_back(who(2, 2.0, 0.0, 1));
  m.push_back(who(3, 1.0, 0.0, 1));
  Rng rng(0);
  o.arrange(m, 1, 2, rng);
  EXPECT_EQ(ids(m), Ids({2, 1}));
  EXPECT_FALSE(m[1]->challenged);
}

}  // namespace
}  // namespace eqd
