// Selection operators of the other methods (Deep-Grid, ARIA, MOME-X) on hand-made grids with
// known draw probabilities, and the polynomial variation.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <map>
#include <memory>
#include <set>
#include <stdexcept>
#include <string>
#include <vector>

#include "extract_qd/core/algorithm.hpp"
#include "extract_qd/core/config_yaml.hpp"
#include "extract_qd/core/depth_ordering.hpp"
#include "extract_qd/core/grid.hpp"
#include "extract_qd/core/selection.hpp"
#include "extract_qd/core/variation.hpp"

namespace eqd {
namespace {

// An individual at `descriptor` (any dimension) with one sample of `fitness`, then the
// descriptor spread set to `spread` (orderings and selections read only the estimates).
std::unique_ptr<Individual> at(std::uint64_t id, double fitness, const Vector& descriptor, double spread = 0.0) {
  auto p = std::make_unique<Individual>(id, Vector::Constant(2, static_cast<double>(id)),
                                        static_cast<std::size_t>(descriptor.size()), 10, kNoParent, 0);
  p->samples.add(fitness, descriptor.data());
  p->recompute_estimates(FitnessEstimator::kMedian);
  p->estimates.descriptor_spread = spread;
  return p;
}

Vector d1(double x) { return Vector::Constant(1, x); }
Vector d2(double x, double y) {
  Vector v(2);
  v << x, y;
  return v;
}

// Counts of each id over `draws` selections.
std::map<std::uint64_t, std::size_t> tally(const Selection& s, const GridContainer& g, std::size_t draws,
                                           std::uint64_t seed) {
  Rng rng(seed);
  std::map<std::uint64_t, std::size_t> counts;
  const auto parents = s.select(g, draws, rng);
  EXPECT_EQ(parents.size(), draws);
  for (const Individual* p : parents) ++counts[p->id];
  return counts;
}

// Pearson chi-square of observed counts against expected probabilities (ids missing from
// `counts` count as zero draws).
double chi_square(const std::map<std::uint64_t, std::size_t>& counts, const std::map<std::uint64_t, double>& p,
                  std::size_t draws) {
  double chi2 = 0.0;
  for (const auto& [id, prob] : p) {
    const auto it = counts.find(id);
    const double n = it == counts.end() ? 0.0 : static_cast<double>(it->second);
    const double e = prob * static_cast<double>(draws);
    chi2 += (n - e) * (n - e) / e;
  }
  return chi2;
}

// 99.9% quantiles of chi-square.
constexpr double kChi2_2 = 13.82;
constexpr double kChi2_3 = 16.27;
constexpr double kChi2_4 = 18.47;
constexpr double kChi2_5 = 20.52;
constexpr double kChi2_15 = 37.70;

TEST(SelectionFactory, EveryNameBuildsThatSelection) {
  for (const std::string name : {"uniform", "fitness_proportional", "edge", "crowding"}) {
    AlgorithmConfig c;
    c.selection = name;
    EXPECT_EQ(make_selection(c)->name(), name);
  }
  AlgorithmConfig bad;
  bad.selection = "tournament";
  EXPECT_THROW(make_selection(bad), std::invalid_argument);
}

// ---------- fitness proportional within the depth (Deep-Grid) ----------

TEST(FitnessProportionalSelection, WithinACellFrequenciesFollowFitnessMinusMin) {
  GridContainer g(GridGeometry({Vector::Zero(1), Vector::Ones(1)}, {1}), 4, std::make_shared<FitnessRankOrdering>());
  std::vector<std::unique_ptr<Individual>> cell;
  cell.push_back(at(1, 1.0, d1(0.5)));
  cell.push_back(at(2, 0.5, d1(0.5)));
  cell.push_back(at(3, 0.25, d1(0.5)));
  cell.push_back(at(4, -1.0, d1(0.5)));  // the minimum: weight 1e-9, effectively never drawn
  Rng rng(0);
  g.insert(std::move(cell), rng);
  const FitnessProportionalDepthSelection s;
  const std::size_t draws = 40000;
  const auto counts = tally(s, g, draws, 17);
  // Weights fitness - (-1) + 1e-9: 2, 1.5, 1.25, ~0; total 4.75.
  EXPECT_EQ(counts.count(4), 0u);
  EXPECT_LT(chi_square(counts, {{1, 2.0 / 4.75}, {2, 1.5 / 4.75}, {3, 1.25 / 4.75}}, draws), kChi2_2);
  // A wrong law is clearly rejected by the same statistic (the test can fail).
  EXPECT_GT(chi_square(counts, {{1, 1.0 / 3}, {2, 1.0 / 3}, {3, 1.0 / 3}}, draws), 100.0);
}

TEST(FitnessProportionalSelection, CellsAreUniformAndEqualFitnessIsUniform) {
  // Cell 0: one member. Cell 1: fitness 3, 2, 1 (weights 2, 1, ~0). Cell 2: three equal members.
  GridContainer g(GridGeometry({Vector::Zero(1), Vector::Ones(1)}, {3}), 3, std::make_shared<FitnessRankOrdering>());
  std::vector<std::unique_ptr<Individual>> all;
  all.push_back(at(1, -7.0, d1(0.1)));
  all.push_back(at(11, 3.0, d1(0.5)));
  all.push_back(at(12, 2.0, d1(0.5)));
  all.push_back(at(13, 1.0, d1(0.5)));
  all.push_back(at(21, 0.7, d1(0.9)));
  all.push_back(at(22, 0.7, d1(0.9)));
  all.push_back(at(23, 0.7, d1(0.9)));
  Rng rng(0);
  g.insert(std::move(all), rng);
  const FitnessProportionalDepthSelection s;
  const std::size_t draws = 60000;
  const auto counts = tally(s, g, draws, 5);
  EXPECT_EQ(counts.count(13), 0u);
  const double third = 1.0 / 3.0;
  EXPECT_LT(
      chi_square(counts,
                 {{1, third}, {11, third * 2 / 3}, {12, third / 3}, {21, third / 3}, {22, third / 3}, {23, third / 3}},
                 draws),
      kChi2_5);
  Rng empty_rng(1);
  const GridContainer empty(GridGeometry({Vector::Zero(1), Vector::Ones(1)}, {3}), 3,
                            std::make_shared<FitnessRankOrdering>());
  EXPECT_THROW(s.select(empty, 1, empty_rng), std::logic_error);
}

// ---------- edge of filled cells (ARIA) ----------

// A 4 x 4 grid over [0, 1]^2: cell (i, j) has index 4 i + j and centre ((i + .5) / 4, (j + .5) / 4).
// Each filled cell gets two members: top id 100 + index, second 200 + index.
GridContainer grid4x4(const std::set<std::size_t>& filled) {
  GridContainer g(GridGeometry({Vector::Zero(2), Vector::Ones(2)}, {4, 4}), 2, std::make_shared<FitnessRankOrdering>());
  std::vector<std::unique_ptr<Individual>> all;
  for (std::size_t c : filled) {
    const double x = (static_cast<double>(c / 4) + 0.5) / 4.0;
    const double y = (static_cast<double>(c % 4) + 0.5) / 4.0;
    all.push_back(at(100 + c, 1.0, d2(x, y)));
    all.push_back(at(200 + c, 0.5, d2(x, y)));
  }
  Rng rng(0);
  g.insert(std::move(all), rng);
  EXPECT_EQ(g.filled_cells(), filled.size());
  for (std::size_t c : filled) EXPECT_EQ(g.top(c)->id, 100 + c) << "cell layout";
  return g;
}

std::vector<std::size_t> sorted(std::vector<std::size_t> v) {
  std::sort(v.begin(), v.end());
  return v;
}

TEST(EdgeSelection, EdgeCellsAreFilledCellsWithAnEmptyFourNeighbour) {
  // A 3 x 3 block in the corner (i, j < 3): the edge is the block's row i = 2 and column j = 2;
  // the grid's border does not count as empty.
  const GridContainer block = grid4x4({0, 1, 2, 4, 5, 6, 8, 9, 10});
  EXPECT_EQ(sorted(EdgeSelection::edge_cells(block)), (std::vector<std::size_t>{2, 6, 8, 9, 10}));
  // Everything but the corner (3, 3): only its two 4-neighbours; the diagonal (2, 2) is not an edge.
  std::set<std::size_t> all_but_corner;
  for (std::size_t c = 0; c < 15; ++c) all_but_corner.insert(c);
  EXPECT_EQ(sorted(EdgeSelection::edge_cells(grid4x4(all_but_corner))), (std::vector<std::size_t>{11, 14}));
  // A lone cell in the middle is an edge; a full grid has none.
  EXPECT_EQ(EdgeSelection::edge_cells(grid4x4({5})), (std::vector<std::size_t>{5}));
  std::set<std::size_t> full;
  for (std::size_t c = 0; c < 16; ++c) full.insert(c);
  EXPECT_TRUE(EdgeSelection::edge_cells(grid4x4(full)).empty());
  // A checkerboard: every filled cell touches an empty one.
  EXPECT_EQ(sorted(EdgeSelection::edge_cells(grid4x4({0, 2, 5, 7, 8, 10, 13, 15}))),
            (std::vector<std::size_t>{0, 2, 5, 7, 8, 10, 13, 15}));
}

TEST(EdgeSelection, OneDimensionalGrid) {
  // Cells 0, 1 and 3 of 5 filled: 1 and 3 border the empty 2, 3 also the empty 4; 0 does not.
  GridContainer g(GridGeometry({Vector::Zero(1), Vector::Ones(1)}, {5}), 1, std::make_shared<FitnessRankOrdering>());
  std::vector<std::unique_ptr<Individual>> all;
  for (std::size_t c : {0u, 1u, 3u}) all.push_back(at(c + 1, 0.0, d1((c + 0.5) / 5.0)));
  Rng rng(0);
  g.insert(std::move(all), rng);
  EXPECT_EQ(EdgeSelection::edge_cells(g), (std::vector<std::size_t>{1, 3}));
}

TEST(EdgeSelection, PicksTopsOfEdgeCellsUniformly) {
  const GridContainer block = grid4x4({0, 1, 2, 4, 5, 6, 8, 9, 10});
  const EdgeSelection s;
  const std::size_t draws = 20000;
  const auto counts = tally(s, block, draws, 3);
  std::map<std::uint64_t, double> p;
  for (std::size_t c : {2u, 6u, 8u, 9u, 10u}) p[100 + c] = 0.2;
  EXPECT_EQ(counts.size(), 5u) << "only the tops of the five edge cells";
  for (const auto& [id, n] : counts) EXPECT_EQ(p.count(id), 1u) << "picked " << id << " (" << n << " times)";
  EXPECT_LT(chi_square(counts, p, draws), kChi2_4);
}

TEST(EdgeSelection, FullGridFallsBackToAllFilledCells) {
  std::set<std::size_t> full;
  for (std::size_t c = 0; c < 16; ++c) full.insert(c);
  const GridContainer g = grid4x4(full);
  const EdgeSelection s;
  const std::size_t draws = 32000;
  const auto counts = tally(s, g, draws, 8);
  std::map<std::uint64_t, double> p;
  for (std::size_t c = 0; c < 16; ++c) p[100 + c] = 1.0 / 16;
  EXPECT_EQ(counts.size(), 16u);
  EXPECT_LT(chi_square(counts, p, draws), kChi2_15);
  Rng rng(1);
  const GridContainer empty = grid4x4({});
  EXPECT_THROW(s.select(empty, 1, rng), std::logic_error);
}

// ---------- crowding distance within fronts (MOME-X) ----------

// One cell's front of (fitness, reproducibility): P1 (0, 0), P2 (1, -0.25), P3 (3, -0.5), P4 (4, -1).
// Crowding distances: P1, P4 +inf; P2 1.25; P3 1.5. Boundary members weigh twice the largest
// finite distance: 3. Weights 3, 1.25, 1.5, 3 (total 8.75).
void add_front(std::vector<std::unique_ptr<Individual>>& all, double descriptor) {
  all.push_back(at(1, 0.0, d1(descriptor), 0.0));
  all.push_back(at(2, 1.0, d1(descriptor), 0.25));
  all.push_back(at(3, 3.0, d1(descriptor), 0.5));
  all.push_back(at(4, 4.0, d1(descriptor), 1.0));
}

TEST(CrowdingSelection, BoundaryMembersArePickedMoreOftenWithTheDocumentedWeights) {
  GridContainer g(GridGeometry({Vector::Zero(1), Vector::Ones(1)}, {1}), 8, std::make_shared<ParetoFrontOrdering>());
  std::vector<std::unique_ptr<Individual>> all;
  add_front(all, 0.5);
  Rng rng(0);
  g.insert(std::move(all), rng);
  ASSERT_EQ(g.size(), 4u);
  const CrowdingSelection s;
  const std::size_t draws = 40000;
  const auto counts = tally(s, g, draws, 21);
  EXPECT_LT(chi_square(counts, {{1, 3.0 / 8.75}, {2, 1.25 / 8.75}, {3, 1.5 / 8.75}, {4, 3.0 / 8.75}}, draws), kChi2_3);
  EXPECT_GT(counts.at(1), counts.at(3));
  EXPECT_GT(counts.at(4), counts.at(3));
  EXPECT_GT(counts.at(3), counts.at(2));  // the more crowded interior member is picked least
  // Uniform weights would be rejected.
  EXPECT_GT(chi_square(counts, {{1, 0.25}, {2, 0.25}, {3, 0.25}, {4, 0.25}}, draws), 100.0);
}

TEST(CrowdingSelection, SmallFrontsAreUniformAndCellsAreUniform) {
  // Cell 0: a front of two (both extremes: uniform). Cell 1: a single member.
  GridContainer g(GridGeometry({Vector::Zero(1), Vector::Ones(1)}, {2}), 8, std::make_shared<ParetoFrontOrdering>());
  std::vector<std::unique_ptr<Individual>> all;
  all.push_back(at(1, 1.0, d1(0.25), 0.5));
  all.push_back(at(2, 0.5, d1(0.25), 0.1));
  all.push_back(at(3, 0.0, d1(0.75), 0.0));
  Rng rng(0);
  g.insert(std::move(all), rng);
  ASSERT_EQ(g.size(), 3u);
  const CrowdingSelection s;
  const std::size_t draws = 30000;
  const auto counts = tally(s, g, draws, 4);
  EXPECT_LT(chi_square(counts, {{1, 0.25}, {2, 0.25}, {3, 0.5}}, draws), kChi2_2);
  Rng empty_rng(1);
  const GridContainer empty(GridGeometry({Vector::Zero(1), Vector::Ones(1)}, {2}), 8,
                            std::make_shared<ParetoFrontOrdering>());
  EXPECT_THROW(s.select(empty, 1, empty_rng), std::logic_error);
}

// ---------- polynomial variation ----------

// E|child - parent| for a gene at the centre of [0, 1]: with c = 0.5^(eta + 1) and p = 1 / (eta + 1),
// |dq| = 1 - (c + (1 - c) t)^p for t uniform on [0, 1] (both halves of u are symmetric), so
// E|dq| = 1 - (1 - c^(p + 1)) / ((p + 1) (1 - c)).
double expected_centre_step(double eta) {
  const double c = std::pow(0.5, eta + 1.0);
  const double p = 1.0 / (eta + 1.0);
  return 1.0 - (1.0 - std::pow(c, p + 1.0)) / ((p + 1.0) * (1.0 - c));
}

struct StepStats {
  double mean = 0.0;
  double standard_error = 0.0;
};

StepStats centre_steps(double eta, std::uint64_t seed) {
  const PolynomialVariation v(eta, 1.0);
  const Bounds unit{Vector::Zero(4), Vector::Ones(4)};
  const Vector parent = Vector::Constant(4, 0.5);
  Rng rng(seed);
  std::vector<double> steps;
  for (int i = 0; i < 5000; ++i) {
    const Vector child = v.vary({&parent}, unit, rng);
    for (int k = 0; k < 4; ++k) steps.push_back(std::abs(child[k] - parent[k]));
  }
  StepStats s;
  for (double x : steps) s.mean += x;
  s.mean /= static_cast<double>(steps.size());
  double var = 0.0;
  for (double x : steps) var += (x - s.mean) * (x - s.mean);
  var /= static_cast<double>(steps.size() - 1);
  s.standard_error = std::sqrt(var / static_cast<double>(steps.size()));
  return s;
}

TEST(PolynomialVariation, MeanStepMatchesTheDistributionAndShrinksWithEta) {
  const PolynomialVariation v(20.0, 1.0);
  EXPECT_EQ(v.name(), "polynomial");
  EXPECT_EQ(v.parents_per_offspring(), 1u);
  EXPECT_NEAR(expected_centre_step(20.0), 1.0 / 22.0, 1e-5);  // far from the bounds: 1 / (eta + 2)
  double previous = 1.0;
  for (const double eta : {1.0, 5.0, 20.0, 100.0}) {
    const StepStats s = centre_steps(eta, 31);
    EXPECT_NEAR(s.mean, expected_centre_step(eta), 5.0 * s.standard_error) << "eta " << eta;
    EXPECT_LT(s.mean, previous) << "eta " << eta << " must give smaller steps than the previous, smaller eta";
    previous = s.mean;
  }
  EXPECT_LT(centre_steps(100.0, 2).mean * 3.0, centre_steps(5.0, 3).mean);
}

TEST(PolynomialVariation, ChildrenStayInBoundsEvenFromTheEdges) {
  Bounds b{Vector(3), Vector(3)};
  b.lower << -2.0, 0.0, 10.0;
  b.upper << 3.0, 1.0, 10.5;
  Vector parent(3);
  parent << -1.99, 0.999, 10.25;
  for (const double eta : {0.0, 1.0, 20.0}) {
    const PolynomialVariation v(eta, 1.0);
    Rng rng(static_cast<std::uint64_t>(eta) + 1);
    int moved_towards_near_bound = 0;
    int on_a_bound = 0;
    for (int i = 0; i < 4000; ++i) {
      const Vector c = v.vary({&parent}, b, rng);
      ASSERT_TRUE((c.array() >= b.lower.array()).all() && (c.array() <= b.upper.array()).all())
          << "eta " << eta << ": " << c.transpose();
      moved_towards_near_bound += c[0] < parent[0];
      on_a_bound += (c.array() == b.lower.array()).any() || (c.array() == b.upper.array()).any();
    }
    // Bounded by construction, not by clipping: steps towards a near bound happen (about half of
    // them) but shrink with the distance left, so no child lands exactly on a bound.
    EXPECT_NEAR(moved_towards_near_bound, 2000, 200) << "eta " << eta;
    EXPECT_EQ(on_a_bound, 0) << "eta " << eta;
  }
  // A parent outside the bounds comes back inside.
  const PolynomialVariation v(20.0, 1.0);
  Rng rng(5);
  Vector outside(3);
  outside << -5.0, 2.0, 10.25;
  const Vector c = v.vary({&outside}, b, rng);
  EXPECT_TRUE((c.array() >= b.lower.array()).all() && (c.array() <= b.upper.array()).all()) << c.transpose();
}

TEST(PolynomialVariation, ProportionSetsTheShareOfMutatedGenes) {
  const Bounds unit{Vector::Zero(10), Vector::Ones(10)};
  Vector parent(10);
  parent << 0.1, 0.2, 0.3, 0.4, 0.5, 0.6, 0.7, 0.8, 0.9, 0.55;
  Rng rng(12);
  const PolynomialVariation none(20.0, 0.0);
  for (int i = 0; i < 200; ++i) ASSERT_EQ(none.vary({&parent}, unit, rng), parent);
  const PolynomialVariation half(20.0, 0.5);
  int changed = 0;
  const int children = 4000;
  for (int i = 0; i < children; ++i) {
    const Vector c = half.vary({&parent}, unit, rng);
    for (int k = 0; k < 10; ++k) changed += c[k] != parent[k];
  }
  // Binomial(40000, 0.5): sd 100.
  EXPECT_NEAR(changed, children * 10 / 2, 500);
  const PolynomialVariation all(20.0, 1.0);
  int unchanged = 0;
  for (int i = 0; i < 500; ++i) {
    const Vector c = all.vary({&parent}, unit, rng);
    for (int k = 0; k < 10; ++k) unchanged += c[k] == parent[k];
  }
  EXPECT_EQ(unchanged, 0);
}

TEST(PolynomialVariation, InvalidParametersThrowAndTheFactoryBuildsIt) {
  EXPECT_THROW(PolynomialVariation(-1.0, 0.5), std::invalid_argument);
  EXPECT_THROW(PolynomialVariation(std::nan(""), 0.5), std::invalid_argument);
  EXPECT_THROW(PolynomialVariation(20.0, 1.5), std::invalid_argument);
  EXPECT_THROW(PolynomialVariation(20.0, -0.1), std::invalid_argument);
  AlgorithmConfig c;
  c.variation.type = "polynomial";
  c.variation.eta = 15.0;
  c.variation.proportion = 0.3;
  EXPECT_EQ(make_variation(c)->name(), "polynomial");
  const YAML::Node node = YAML::Load("{variation: {type: polynomial, eta: 10, proportion: 0.2}}");
  const AlgorithmConfig parsed = algorithm_config_from_yaml(node);
  EXPECT_EQ(parsed.variation.type, "polynomial");
  EXPECT_DOUBLE_EQ(parsed.variation.eta, 10.0);
  EXPECT_DOUBLE_EQ(parsed.variation.proportion, 0.2);
  EXPECT_THROW(algorithm_config_from_yaml(YAML::Load("{variation: {type: polynomial, sigma: 0.1}}")),
               std::invalid_argument);
}

}  // namespace
}  // namespace eqd
