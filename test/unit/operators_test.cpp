// Operators: depth ordering, selection, variation and extraction.
#include <gtest/gtest.h>

#include "test_support.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <map>
#include <memory>
#include <set>
#include <stdexcept>
#include <vector>

#include "extract_qd/core/depth_ordering.hpp"
#include "extract_qd/core/extraction.hpp"
#include "extract_qd/core/grid.hpp"
#include "extract_qd/core/selection.hpp"
#include "extract_qd/core/variation.hpp"

namespace eqd {
namespace {

using test::vec;

std::unique_ptr<Individual> ind(std::uint64_t id, double fitness, double descriptor) {
  auto p = std::make_unique<Individual>(id, Vector::Constant(2, static_cast<double>(id)), 1, 10, kNoParent, 0);
  p->samples.add(fitness, &descriptor);
  p->recompute_estimates(FitnessEstimator::kMedian);
  return p;
}

// 1-D grid of `cells` cells over [0, 1]; cell c gets `per_cell[c]` individuals of decreasing fitness.
// Ids: 100 * cell + rank + 1, so the id tells where an individual came from.
GridContainer filled_grid(std::size_t cells, std::size_t depth, const std::vector<std::size_t>& per_cell) {
  GridContainer g(GridGeometry({Vector::Zero(1), Vector::Ones(1)}, {static_cast<int>(cells)}), depth,
                  std::make_shared<FitnessRankOrdering>());
  std::vector<std::unique_ptr<Individual>> all;
  for (std::size_t c = 0; c < per_cell.size(); ++c)
    for (std::size_t r = 0; r < per_cell[c]; ++r)
      all.push_back(ind(100 * c + r + 1, 1.0 - 0.1 * static_cast<double>(r), (c + 0.5) / static_cast<double>(cells)));
  Rng rng(0);
  g.insert(std::move(all), rng);
  return g;
}

struct Moments {
  double mean = 0.0;
  double sd = 0.0;
};
Moments moments(const std::vector<double>& v) {
  Moments m;
  for (double x : v) m.mean += x;
  m.mean /= static_cast<double>(v.size());
  for (double x : v) m.sd += (x - m.mean) * (x - m.mean);
  m.sd = std::sqrt(m.sd / static_cast<double>(v.size() - 1));
  return m;
}

Bounds wide(int dim) { return {Vector::Constant(dim, -10.0), Vector::Constant(dim, 10.0)}; }

// ---------- depth ordering ----------

TEST(FitnessRankOrdering, SortsBestFirstTruncatesAndKeepsIncumbentsOnTies) {
  FitnessRankOrdering o;
  EXPECT_EQ(o.name(), "fitness");
  std::vector<std::unique_ptr<Individual>> m;
  m.push_back(ind(1, 0.5, 0.1));  // incumbent
  m.push_back(ind(2, 0.2, 0.1));  // incumbent
  m.push_back(ind(3, 0.5, 0.1));  // newcomer, ties with 1
  m.push_back(ind(4, 0.9, 0.1));  // newcomer
  m.push_back(ind(5, 0.1, 0.1));  // newcomer
  Rng rng(0);
  o.arrange(m, 2, 3, rng);
  ASSERT_EQ(m.size(), 3u);
  EXPECT_EQ(m[0]->id, 4u);
  EXPECT_EQ(m[1]->id, 1u);
  EXPECT_EQ(m[2]->id, 3u);
}

// ---------- selection ----------

TEST(UniformTopSelection, PicksOnlyTopsUniformly) {
  // Cells 1, 4, 6 and 9 of 10 are filled, each with 3 individuals.
  const GridContainer g = filled_grid(10, 3, {0, 3, 0, 0, 3, 0, 3, 0, 0, 3});
  UniformTopSelection sel;
  Rng rng(42);
  const std::size_t draws = 40000;
  const auto parents = sel.select(g, draws, rng);
  ASSERT_EQ(parents.size(), draws);
  std::map<std::uint64_t, std::size_t> counts;
  for (const Individual* p : parents) ++counts[p->id];
  // Only the tops (rank 0: ids 101, 401, 601, 901).
  EXPECT_EQ(counts.size(), 4u);
  for (std::uint64_t id : {101u, 401u, 601u, 901u}) EXPECT_GT(counts[id], 0u) << id;
  // Chi-square with 3 degrees of freedom: the 99.9% quantile is 16.3.
  const double expected = static_cast<double>(draws) / 4.0;
  double chi2 = 0.0;
  for (const auto& [id, n] : counts) chi2 += (n - expected) * (n - expected) / expected;
  EXPECT_LT(chi2, 16.3);
  EXPECT_EQ(sel.select(g, 0, rng).size(), 0u);
}

TEST(UniformTopSelection, EmptyContainerThrows) {
  const GridContainer g = filled_grid(4, 1, {});
  UniformTopSelection sel;
  Rng rng(1);
  EXPECT_THROW(sel.select(g, 1, rng), std::logic_error);
}

// ---------- variation ----------

TEST(GaussianVariation, PerturbationHasMeanZeroAndStdSigma) {
  const GaussianVariation v(0.1);
  EXPECT_EQ(v.parents_per_offspring(), 1u);
  EXPECT_DOUBLE_EQ(v.sigma(), 0.1);
  const Vector parent = vec({0.5, -0.3, 2.0});
  Rng rng(7);
  const int n = 20000;
  std::vector<std::vector<double>> delta(3);
  for (int i = 0; i < n; ++i) {
    const Vector child = v.vary({&parent}, wide(3), rng);
    ASSERT_EQ(child.size(), 3);
    for (int k = 0; k < 3; ++k) delta[k].push_back(child[k] - parent[k]);
  }
  for (int k = 0; k < 3; ++k) {
    const Moments m = moments(delta[k]);
    EXPECT_NEAR(m.mean, 0.0, 4 * 0.1 / std::sqrt(n)) << "dimension " << k;
    EXPECT_NEAR(m.sd, 0.1, 0.003) << "dimension " << k;
  }
}

TEST(GaussianVariation, ZeroSigmaCopiesAndClipsToBounds) {
  const GaussianVariation zero(0.0);
  Rng rng(3);
  const Vector p = vec({0.25, 0.75});
  const Bounds unit{Vector::Zero(2), Vector::Ones(2)};
  EXPECT_EQ(zero.vary({&p}, unit, rng), p);
  // A parent outside the bounds comes back clipped.
  const Vector out = vec({-0.5, 1.5});
  EXPECT_EQ(zero.vary({&out}, unit, rng), vec({0.0, 1.0}));

  const GaussianVariation big(1.0);
  const Vector edge = vec({0.99, 0.01});
  int at_upper = 0;
  int at_lower = 0;
  const int n = 4000;
  for (int i = 0; i < n; ++i) {
    const Vector c = big.vary({&edge}, unit, rng);
    ASSERT_TRUE((c.array() >= 0.0).all() && (c.array() <= 1.0).all()) << c.transpose();
    at_upper += c[0] == 1.0;
    at_lower += c[1] == 0.0;
  }
  // P(0.99 + N(0,1) > 1) = P(Z > 0.01) = 0.496.
  EXPECT_NEAR(at_upper / static_cast<double>(n), 0.496, 0.04);
  EXPECT_NEAR(at_lower / static_cast<double>(n), 0.496, 0.04);
}

TEST(GaussianVariation, InvalidSigmaThrows) {
  EXPECT_THROW(GaussianVariation(-0.1), std::invalid_argument);
  EXPECT_THROW(GaussianVariation(std::nan("")), std::invalid_argument);
  EXPECT_THROW(GaussianVariation{std::numeric_limits<double>::infinity()}, std::invalid_argument);
}

TEST(IsoLineDDVariation, LineComponentLiesAlongX2MinusX1) {
  const IsoLineDDVariation v(0.0, 0.1);
  EXPECT_EQ(v.parents_per_offspring(), 2u);
  const Vector x1 = vec({0.2, 0.2, 0.2});
  const Vector x2 = vec({0.6, 0.2, 0.8});  // x2 - x1 = (0.4, 0, 0.6)
  const Vector dir = x2 - x1;
  Rng rng(11);
  std::vector<double> t;
  for (int i = 0; i < 20000; ++i) {
    const Vector d = v.vary({&x1, &x2}, wide(3), rng) - x1;
    // Parallel: d = t * dir, so d[1] = 0 and d[0] / 0.4 = d[2] / 0.6.
    ASSERT_DOUBLE_EQ(d[1], 0.0);
    const double t0 = d[0] / dir[0];
    ASSERT_NEAR(d[2] / dir[2], t0, 1e-12);
    t.push_back(t0);
  }
  const Moments m = moments(t);
  EXPECT_NEAR(m.mean, 0.0, 4 * 0.1 / std::sqrt(20000.0));
  EXPECT_NEAR(m.sd, 0.1, 0.003);
}

TEST(IsoLineDDVariation, IsoAndLineVariancesAdd) {
  const double s_iso = 0.05;
  const double s_line = 0.1;
  const IsoLineDDVariation v(s_iso, s_line);
  const Vector x1 = vec({0.2, 0.2, 0.2});
  const Vector x2 = vec({0.6, 0.2, 0.8});
  Rng rng(5);
  const int n = 40000;
  std::vector<std::vector<double>> d(3);
  double cov02 = 0.0;
  for (int i = 0; i < n; ++i) {
    const Vector c = v.vary({&x1, &x2}, wide(3), rng) - x1;
    for (int k = 0; k < 3; ++k) d[k].push_back(c[k]);
    cov02 += c[0] * c[2];
  }
  cov02 /= n;
  // var_k = s_iso^2 + s_line^2 (x2 - x1)_k^2: dimension 0: 0.0025 + 0.0016, 1: 0.0025, 2: 0.0025 + 0.0036.
  EXPECT_NEAR(moments(d[0]).sd, std::sqrt(0.0041), 0.002);
  EXPECT_NEAR(moments(d[1]).sd, 0.05, 0.002);
  EXPECT_NEAR(moments(d[2]).sd, std::sqrt(0.0061), 0.002);
  // One line scalar for all dimensions: cov(d0, d2) = s_line^2 * 0.4 * 0.6 = 0.0024.
  EXPECT_NEAR(cov02, 0.0024, 0.0002);
  for (int k = 0; k < 3; ++k) EXPECT_NEAR(moments(d[k]).mean, 0.0, 0.002);
}

TEST(IsoLineDDVariation, IsoOnlyIsGaussianAndChildIsClipped) {
  const IsoLineDDVariation iso(0.02, 0.0);
  const Vector x1 = vec({0.5, 0.5});
  const Vector x2 = vec({0.9, 0.1});
  Rng rng(9);
  std::vector<double> d0;
  const Bounds unit{Vector::Zero(2), Vector::Ones(2)};
  for (int i = 0; i < 20000; ++i) d0.push_back(iso.vary({&x1, &x2}, unit, rng)[0] - 0.5);
  EXPECT_NEAR(moments(d0).sd, 0.02, 0.0006);

  const IsoLineDDVariation big(0.5, 2.0);
  const Vector a = vec({0.95, 0.05});
  const Vector b = vec({0.0, 1.0});
  int clipped = 0;
  for (int i = 0; i < 2000; ++i) {
    const Vector c = big.vary({&a, &b}, unit, rng);
    ASSERT_TRUE((c.array() >= 0.0).all() && (c.array() <= 1.0).all()) << c.transpose();
    clipped += (c[0] == 0.0 || c[0] == 1.0);
  }
  EXPECT_GT(clipped, 500);
  // Identical parents: only the iso part moves the child.
  const IsoLineDDVariation line_only(0.0, 0.3);
  EXPECT_EQ(line_only.vary({&a, &a}, unit, rng), a);
}

TEST(IsoLineDDVariation, InvalidSigmasThrow) {
  EXPECT_THROW(IsoLineDDVariation(-0.001, 0.05), std::invalid_argument);
  EXPECT_THROW(IsoLineDDVariation(0.005, -0.05), std::invalid_argument);
  EXPECT_THROW(IsoLineDDVariation(std::nan(""), 0.05), std::invalid_argument);
  EXPECT_THROW(IsoLineDDVariation(0.005, std::numeric_limits<double>::infinity()), std::invalid_argument);
  EXPECT_NO_THROW(IsoLineDDVariation(0.0, 0.0));
}

// ---------- extraction ----------

TEST(RandomExponentialExtraction, ExtractsExactlyCountDistinctAndRemovesThem) {
  GridContainer g = filled_grid(10, 3, {3, 1, 0, 2, 3, 3, 0, 1, 3, 3});  // 19 individuals
  ASSERT_EQ(g.size(), 19u);
  const RandomExponentialExtraction ex(7);
  EXPECT_EQ(ex.count(), 7u);
  EXPECT_EQ(ex.max_extracts(g), 7u);
  Rng rng(3);
  const auto out = ex.extract(g, rng);
  ASSERT_EQ(out.size(), 7u);
  std::set<std::uint64_t> ids;
  for (const auto& p : out) ids.insert(p->id);
  EXPECT_EQ(ids.size(), 7u);
  EXPECT_EQ(g.size(), 12u);
  for (const auto& cell : g.cells())
    for (const auto& s : cell) EXPECT_EQ(ids.count(s->id), 0u) << "extracted " << s->id << " still in the grid";
  // Returned in (cell, rank) order; remaining cells are still ranked best first.
  for (std::size_t i = 1; i < out.size(); ++i) EXPECT_LT(out[i - 1]->id, out[i]->id);
  for (const auto& cell : g.cells())
    for (std::size_t r = 1; r < cell.size(); ++r) EXPECT_GE(cell[r - 1]->estimates.fitness, cell[r]->estimates.fitness);
}

TEST(RandomExponentialExtraction, CountAboveSizeTakesEverything) {
  GridContainer g = filled_grid(4, 2, {2, 0, 1, 2});
  const RandomExponentialExtraction ex(100);
  EXPECT_EQ(ex.max_extracts(g), 8u);  // capped by capacity 4 x 2
  Rng rng(1);
  const auto out = ex.extract(g, rng);
  ASSERT_EQ(out.size(), 5u);
  std::vector<std::uint64_t> ids;
  for (const auto& p : out) ids.push_back(p->id);
  EXPECT_EQ(ids, (std::vector<std::uint64_t>{1, 2, 201, 301, 302}));
  EXPECT_EQ(g.size(), 0u);
  EXPECT_EQ(g.filled_cells(), 0u);
  const RandomExponentialExtraction zero(0);
  GridContainer h = filled_grid(4, 2, {2, 0, 1, 2});
  EXPECT_TRUE(zero.extract(h, rng).empty());
  EXPECT_EQ(h.size(), 5u);
}

TEST(RandomExponentialExtraction, RankZeroIsEMoreLikelyThanRankOne) {
  const RandomExponentialExtraction ex(1);
  Rng rng(2024);
  const int trials = 20000;
  int rank0 = 0;
  int rank1 = 0;
  for (int t = 0; t < trials; ++t) {
    GridContainer g = filled_grid(1, 2, {2});
    const auto out = ex.extract(g, rng);
    ASSERT_EQ(out.size(), 1u);
    ASSERT_EQ(g.size(), 1u);
    if (out[0]->id == 1)
      ++rank0;
    else if (out[0]->id == 2)
      ++rank1;
  }
  EXPECT_EQ(rank0 + rank1, trials);
  // P(rank 0) = 1 / (1 + e^-1) = 0.7311; the ratio of counts estimates e.
  EXPECT_NEAR(rank0 / static_cast<double>(trials), 1.0 / (1.0 + std::exp(-1.0)), 0.012);
  EXPECT_NEAR(static_cast<double>(rank0) / rank1, std::exp(1.0), 0.2);
}

TEST(RandomExponentialExtraction, DepthThreeProbabilitiesFollowExpMinusRank) {
  const RandomExponentialExtraction ex(1);
  Rng rng(77);
  const int trials = 20000;
  int count[3] = {0, 0, 0};
  for (int t = 0; t < trials; ++t) {
    GridContainer g = filled_grid(1, 3, {3});
    ++count[ex.extract(g, rng)[0]->id - 1];
  }
  const double z = 1.0 + std::exp(-1.0) + std::exp(-2.0);
  EXPECT_NEAR(count[0] / static_cast<double>(trials), 1.0 / z, 0.015);
  EXPECT_NEAR(count[1] / static_cast<double>(trials), std::exp(-1.0) / z, 0.015);
  EXPECT_NEAR(count[2] / static_cast<double>(trials), std::exp(-2.0) / z, 0.01);
}

TEST(RandomExponentialExtraction, TopsAreFavouredAcrossCells) {
  // 50 cells of depth 2: extracting 25 of 100 slots; rank 0 slots are favoured.
  const RandomExponentialExtraction ex(25);
  Rng rng(8);
  int tops = 0;
  int total = 0;
  for (int t = 0; t < 200; ++t) {
    GridContainer g = filled_grid(50, 2, std::vector<std::size_t>(50, 2));
    for (const auto& p : ex.extract(g, rng)) {
      tops += (p->id % 100) == 1;
      ++total;
    }
  }
  EXPECT_EQ(total, 200 * 25);
  // Efraimidis-Spirakis keeps the k smallest E_i / w_i, E_i ~ Exp(1): with threshold tau solving
  // 50 (1 - e^-tau) + 50 (1 - e^(-tau/e)) = 25, tau = 0.434 and the expected share of tops is 0.705
  // (uniform sampling would give 0.5).
  const double share = tops / static_cast<double>(total);
  EXPECT_NEAR(share, 0.705, 0.02);
}

TEST(WholeContainerExtraction, EmptiesTheContainer) {
  GridContainer g = filled_grid(5, 3, {3, 0, 2, 1, 3});
  const WholeContainerExtraction ex;
  EXPECT_EQ(ex.name(), "whole_container");
  EXPECT_EQ(ex.max_extracts(g), 15u);
  Rng rng(0);
  const auto out = ex.extract(g, rng);
  EXPECT_EQ(out.size(), 9u);
  EXPECT_EQ(g.size(), 0u);
  EXPECT_EQ(g.filled_cells(), 0u);
  std::set<std::uint64_t> ids;
  for (const auto& p : out) ids.insert(p->id);
  EXPECT_EQ(ids.size(), 9u);
}

TEST(NoExtraction, TakesNothing) {
  GridContainer g = filled_grid(5, 3, {3, 0, 2, 1, 3});
  const NoExtraction ex;
  Rng rng(0);
  EXPECT_EQ(ex.max_extracts(g), 0u);
  EXPECT_TRUE(ex.extract(g, rng).empty());
  EXPECT_EQ(g.size(), 9u);
}

}  // namespace
}  // namespace eqd
