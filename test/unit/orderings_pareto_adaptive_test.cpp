// Depth orderings on small hand-made cells, continued: Pareto rank and front (MOME-X), the parallel
// Adapt-ME, and the sample gate (beyond EME). Helpers in orderings_support.hpp.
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
