// GridGeometry and GridContainer: cell mapping, batch insertion statuses, ranking, truncation, take.
#include <gtest/gtest.h>

#include "test_support.hpp"

#include <algorithm>
#include <cmath>
#include <memory>
#include <stdexcept>
#include <vector>

#include "extract_qd/core/depth_ordering.hpp"
#include "extract_qd/core/grid.hpp"

namespace eqd {
namespace {

using test::vec;

Bounds unit_box(int dim) { return {Vector::Zero(dim), Vector::Ones(dim)}; }

// An individual whose estimates are set by hand (one fake sample so it looks evaluated).
std::unique_ptr<Individual> ind(std::uint64_t id, double fitness, const Vector& descriptor) {
  auto p = std::make_unique<Individual>(id, Vector::Constant(2, static_cast<double>(id)), descriptor.size(), 10,
                                        kNoParent, 0);
  p->samples.add(fitness, descriptor.data());
  p->recompute_estimates(FitnessEstimator::kMedian);
  return p;
}

template <typename... T>
std::vector<std::unique_ptr<Individual>> list(T&&... items) {
  std::vector<std::unique_ptr<Individual>> v;
  (v.push_back(std::forward<T>(items)), ...);
  return v;
}

std::vector<std::uint64_t> ids_in(const GridContainer& g, std::size_t cell) {
  std::vector<std::uint64_t> out;
  for (const auto& s : g.cells()[cell]) out.push_back(s->id);
  return out;
}

GridContainer make_grid(std::vector<int> cells, std::size_t depth) {
  const Bounds box = unit_box(static_cast<int>(cells.size()));
  return GridContainer(GridGeometry(box, std::move(cells)), depth, std::make_shared<FitnessRankOrdering>());
}

using S = InsertStatus;

// ---------- GridGeometry ----------

TEST(GridGeometry, CellOfUsesFloorOfPTimesN) {
  const GridGeometry g(unit_box(1), {10});
  EXPECT_EQ(g.num_cells(), 10u);
  EXPECT_EQ(g.cell_of(vec({0.0})), 0u);
  EXPECT_EQ(g.cell_of(vec({0.05})), 0u);
  EXPECT_EQ(g.cell_of(vec({0.099})), 0u);
  EXPECT_EQ(g.cell_of(vec({0.25})), 2u);   // floor(2.5), not round(2.5)
  EXPECT_EQ(g.cell_of(vec({0.375})), 3u);  // floor(3.75) = 3; rounding would give 4
  EXPECT_EQ(g.cell_of(vec({0.999})), 9u);
}

TEST(GridGeometry, ExactEdgesAndClamping) {
  const GridGeometry g(unit_box(1), {16});
  EXPECT_EQ(g.cell_of(vec({0.0})), 0u);
  EXPECT_EQ(g.cell_of(vec({1.0})), 15u);  // the upper edge belongs to the last cell
  EXPECT_EQ(g.cell_of(vec({0.5})), 8u);   // an inner edge opens the next cell
  EXPECT_EQ(g.cell_of(vec({-0.3})), 0u);
  EXPECT_EQ(g.cell_of(vec({1.7})), 15u);
  EXPECT_EQ(g.cell_of(vec({-1e3})), 0u);
  EXPECT_EQ(g.cell_of(vec({1e3})), 15u);
}

TEST(GridGeometry, CellOfIsTheClampedFloorAtAndAroundEveryEdge) {
  // The definition, with std::floor, against cell_of on values at, just below and just above each
  // bin edge of a few grids (with awkward bounds), and on random values in and out of bounds.
  for (const int n : {1, 3, 7, 16, 50}) {
    const Bounds box{vec({-0.3}), vec({0.7})};
    const GridGeometry g(box, {n});
    const auto expected = [&](double d) {
      const double scaled = std::floor((d - box.lower[0]) / (box.upper[0] - box.lower[0]) * n);
      return static_cast<std::size_t>(std::clamp(scaled, 0.0, static_cast<double>(n - 1)));
    };
    std::vector<double> values;
    for (int k = 0; k <= n; ++k) {
      const double edge = box.lower[0] + (box.upper[0] - box.lower[0]) * k / n;
      values.insert(values.end(), {edge, std::nextafter(edge, -1e9), std::nextafter(edge, 1e9)});
    }
    Rng rng(static_cast<std::uint64_t>(n));
    std::uniform_real_distribution<double> wide(-1.5, 1.5);
    for (int k = 0; k < 2000; ++k) values.push_back(wide(rng));
    for (double d : values) EXPECT_EQ(g.cell_of(vec({d})), expected(d)) << "n " << n << " d " << d;
  }
}

TEST(GridGeometry, FarOutOfBoundsDescriptorGoesToTheNearestEdgeCell) {
  // floor(unit * n) beyond INT_MAX must still clamp to the last cell (the cast to int must not overflow).
  const GridGeometry g(unit_box(1), {16});
  EXPECT_EQ(g.cell_of(vec({1e12})), 15u);
  EXPECT_EQ(g.cell_of(vec({-1e12})), 0u);
}

TEST(GridGeometry, NonUnitBoundsAndRowMajorIndex) {
  // Dimension 0: [-1, 1] in 4 bins of width 0.5; dimension 1: [10, 40] in 3 bins of width 10.
  const GridGeometry g({vec({-1.0, 10.0}), vec({1.0, 40.0})}, {4, 3});
  EXPECT_EQ(g.num_cells(), 12u);
  EXPECT_EQ(g.dimension(), 2u);
  // bins (1, 2) -> 1 * 3 + 2 = 5 (the first dimension is the slowest).
  EXPECT_EQ(g.cell_of(vec({-0.25, 35.0})), 5u);
  // bins (3, 0) -> 9
  EXPECT_EQ(g.cell_of(vec({0.75, 12.0})), 9u);
  // bins (0, 1) -> 1
  EXPECT_EQ(g.cell_of(vec({-1.0, 20.0})), 1u);
  // clamped both ways: bins (3, 0)
  EXPECT_EQ(g.cell_of(vec({5.0, -100.0})), 9u);
  EXPECT_EQ(g.cell_of(vec({1.0, 40.0})), 11u);
}

TEST(GridGeometry, CellCenterIsTheMiddleOfTheBinAndMapsBack) {
  const GridGeometry g({vec({-1.0, 10.0}), vec({1.0, 40.0})}, {4, 3});
  const Vector c5 = g.cell_center(5);  // bins (1, 2)
  EXPECT_DOUBLE_EQ(c5[0], -0.25);
  EXPECT_DOUBLE_EQ(c5[1], 35.0);
  const Vector c0 = g.cell_center(0);
  EXPECT_DOUBLE_EQ(c0[0], -0.75);
  EXPECT_DOUBLE_EQ(c0[1], 15.0);
  for (std::size_t c = 0; c < g.num_cells(); ++c) EXPECT_EQ(g.cell_of(g.cell_center(c)), c) << "cell " << c;

  const GridGeometry arm(unit_box(2), {16, 16});
  EXPECT_EQ(arm.num_cells(), 256u);
  EXPECT_EQ(arm.cell_of(vec({1.0, 0.5})), 15u * 16u + 8u);
  const Vector c = arm.cell_center(15 * 16 + 8);
  EXPECT_DOUBLE_EQ(c[0], 15.5 / 16.0);
  EXPECT_DOUBLE_EQ(c[1], 8.5 / 16.0);
}

TEST(GridGeometry, BadGeometryThrows) {
  EXPECT_THROW(GridGeometry(unit_box(2), {4}), std::invalid_argument);                       // too few entries
  EXPECT_THROW(GridGeometry(unit_box(1), {4, 4}), std::invalid_argument);                    // too many
  EXPECT_THROW(GridGeometry(unit_box(2), {4, 0}), std::invalid_argument);                    // zero bins
  EXPECT_THROW(GridGeometry(unit_box(1), {-3}), std::invalid_argument);                      // negative bins
  EXPECT_THROW(GridGeometry({vec({1.0}), vec({1.0})}, {4}), std::invalid_argument);          // empty interval
  EXPECT_THROW(GridGeometry({vec({2.0}), vec({1.0})}, {4}), std::invalid_argument);          // reversed
  EXPECT_THROW(GridGeometry({vec({0.0, 0.0}), vec({1.0})}, {4, 4}), std::invalid_argument);  // size mismatch
  EXPECT_THROW(GridGeometry({Vector(), Vector()}, {}), std::invalid_argument);               // dimension 0
  EXPECT_THROW(GridGeometry({vec({std::nan("")}), vec({1.0})}, {4}), std::invalid_argument);
}

// ---------- GridContainer ----------

TEST(GridContainer, ConstructorValidates) {
  EXPECT_THROW(GridContainer(GridGeometry(unit_box(1), {4}), 0, std::make_shared<FitnessRankOrdering>()),
               std::invalid_argument);
  EXPECT_THROW(GridContainer(GridGeometry(unit_box(1), {4}), 1, nullptr), std::invalid_argument);
  GridContainer g = make_grid({4, 2}, 3);
  EXPECT_EQ(g.capacity(), 24u);
  EXPECT_EQ(g.size(), 0u);
  EXPECT_EQ(g.filled_cells(), 0u);
  EXPECT_EQ(g.top(0), nullptr);
}

TEST(GridContainer, InsertStatusesInInputOrder) {
  GridContainer g = make_grid({4}, 2);  // cells [0, .25), [.25, .5), [.5, .75), [.75, 1]
  Rng rng(1);
  auto first = g.insert(list(ind(1, 0.5, vec({0.1})), ind(2, 0.5, vec({0.6}))), rng);
  EXPECT_EQ(first.status, (std::vector<S>{S::kNewCell, S::kNewCell}));
  EXPECT_EQ(first.count(S::kNewCell), 2u);

  // Cell 0 holds {1 (0.5)}, cell 2 holds {2 (0.5)}; depth 2.
  auto second = g.insert(list(ind(3, 0.9, vec({0.2})),    // beats 1 -> new top
                              ind(4, 0.1, vec({0.65})),   // below 2 -> kept at rank 1
                              ind(5, 0.3, vec({0.9})),    // empty cell 3 -> new cell
                              ind(6, 0.05, vec({0.7}))),  // cell 2 is full with better ones -> rejected
                         rng);
  EXPECT_EQ(second.status, (std::vector<S>{S::kNewTop, S::kKeptInDepth, S::kNewCell, S::kRejected}));
  EXPECT_EQ(second.count(S::kRejected), 1u);
  EXPECT_EQ(ids_in(g, 0), (std::vector<std::uint64_t>{3, 1}));
  EXPECT_EQ(ids_in(g, 2), (std::vector<std::uint64_t>{2, 4}));
  EXPECT_EQ(ids_in(g, 3), (std::vector<std::uint64_t>{5}));
  EXPECT_EQ(g.size(), 5u);
  EXPECT_EQ(g.filled_cells(), 3u);
  EXPECT_EQ(g.filled_cell_indices(), (std::vector<std::size_t>{0, 2, 3}));
  EXPECT_EQ(g.top(0)->id, 3u);
  EXPECT_EQ(g.top(1), nullptr);
}

TEST(GridContainer, CellIsReRankedBestFirstAndTruncatedToDepth) {
  GridContainer g = make_grid({2}, 3);
  Rng rng(1);
  g.insert(list(ind(1, 0.2, vec({0.1})), ind(2, 0.8, vec({0.2}))), rng);
  EXPECT_EQ(ids_in(g, 0), (std::vector<std::uint64_t>{2, 1}));
  auto s = g.insert(list(ind(3, 0.5, vec({0.3})), ind(4, 1.0, vec({0.4})), ind(5, 0.1, vec({0.0}))), rng);
  // 4 (1.0) > 2 (0.8) > 3 (0.5) > 1 (0.2) > 5 (0.1); depth 3 drops 1 and 5.
  EXPECT_EQ(ids_in(g, 0), (std::vector<std::uint64_t>{4, 2, 3}));
  EXPECT_EQ(s.status, (std::vector<S>{S::kKeptInDepth, S::kNewTop, S::kRejected}));
  EXPECT_EQ(g.size(), 3u);
  EXPECT_EQ(g.filled_cells(), 1u);
  for (std::size_t r = 1; r < g.cells()[0].size(); ++r)
    EXPECT_GE(g.cells()[0][r - 1]->estimates.fitness, g.cells()[0][r]->estimates.fitness);
}

TEST(GridContainer, TiesKeepTheIncumbent) {
  GridContainer g = make_grid({1}, 1);
  Rng rng(1);
  g.insert(list(ind(1, 0.5, vec({0.5}))), rng);
  auto s = g.insert(list(ind(2, 0.5, vec({0.4}))), rng);
  EXPECT_EQ(s.status, (std::vector<S>{S::kRejected}));
  EXPECT_EQ(g.top(0)->id, 1u);

  // With depth 2 the equal newcomer goes below the incumbent.
  GridContainer deep = make_grid({1}, 2);
  deep.insert(list(ind(1, 0.5, vec({0.5}))), rng);
  auto t = deep.insert(list(ind(2, 0.5, vec({0.4}))), rng);
  EXPECT_EQ(t.status, (std::vector<S>{S::kKeptInDepth}));
  EXPECT_EQ(ids_in(deep, 0), (std::vector<std::uint64_t>{1, 2}));
}

TEST(GridContainer, TwoNewcomersIntoOneEmptyCell) {
  GridContainer g = make_grid({2}, 1);
  Rng rng(1);
  auto s = g.insert(list(ind(1, 0.1, vec({0.1})), ind(2, 0.7, vec({0.3}))), rng);
  EXPECT_EQ(s.status, (std::vector<S>{S::kRejected, S::kNewCell}));
  EXPECT_EQ(g.top(0)->id, 2u);
  EXPECT_EQ(g.size(), 1u);
  EXPECT_EQ(g.filled_cells(), 1u);

  // Equal newcomers into an empty cell: the first in input order wins.
  GridContainer h = make_grid({2}, 2);
  auto t = h.insert(list(ind(1, 0.4, vec({0.9})), ind(2, 0.4, vec({0.8})), ind(3, 0.4, vec({0.7}))), rng);
  EXPECT_EQ(t.status, (std::vector<S>{S::kNewCell, S::kKeptInDepth, S::kRejected}));
  EXPECT_EQ(ids_in(h, 1), (std::vector<std::uint64_t>{1, 2}));
}

TEST(GridContainer, OutOfBoundsCandidatesGoToEdgeCells) {
  GridContainer g = make_grid({4, 4}, 1);
  Rng rng(1);
  auto s = g.insert(list(ind(1, 0.0, vec({-5.0, 7.0})), ind(2, 0.0, vec({1.0, 1.0}))), rng);
  EXPECT_EQ(s.status, (std::vector<S>{S::kNewCell, S::kNewCell}));
  EXPECT_EQ(g.top(0 * 4 + 3)->id, 1u);
  EXPECT_EQ(g.top(15)->id, 2u);
}

TEST(GridContainer, NullCandidateThrows) {
  GridContainer g = make_grid({2}, 1);
  Rng rng(1);
  std::vector<std::unique_ptr<Individual>> v;
  v.push_back(nullptr);
  EXPECT_THROW(g.insert(std::move(v), rng), std::invalid_argument);
}

TEST(GridContainer, TakeShiftsLowerRanksUp) {
  GridContainer g = make_grid({2}, 3);
  Rng rng(1);
  g.insert(list(ind(1, 0.9, vec({0.1})), ind(2, 0.5, vec({0.1})), ind(3, 0.1, vec({0.1})), ind(4, 0.3, vec({0.9}))),
           rng);
  ASSERT_EQ(ids_in(g, 0), (std::vector<std::uint64_t>{1, 2, 3}));
  EXPECT_EQ(g.size(), 4u);

  auto taken = g.take(0, 0);
  EXPECT_EQ(taken->id, 1u);
  EXPECT_EQ(ids_in(g, 0), (std::vector<std::uint64_t>{2, 3}));
  EXPECT_EQ(g.top(0)->id, 2u);
  EXPECT_EQ(g.size(), 3u);
  EXPECT_EQ(g.filled_cells(), 2u);

  EXPECT_EQ(g.take(0, 1)->id, 3u);
  EXPECT_EQ(g.take(0, 0)->id, 2u);
  EXPECT_EQ(g.size(), 1u);
  EXPECT_EQ(g.filled_cells(), 1u);
  EXPECT_EQ(g.top(0), nullptr);
  EXPECT_EQ(g.filled_cell_indices(), (std::vector<std::size_t>{1}));

  EXPECT_THROW(g.take(0, 0), std::out_of_range);
  EXPECT_THROW(g.take(1, 1), std::out_of_range);
  EXPECT_THROW(g.take(5, 0), std::out_of_range);

  // A taken individual can come back.
  std::vector<std::unique_ptr<Individual>> back;
  back.push_back(std::move(taken));
  auto s = g.insert(std::move(back), rng);
  EXPECT_EQ(s.status, (std::vector<S>{S::kNewCell}));
  EXPECT_EQ(g.top(0)->id, 1u);
  EXPECT_EQ(g.size(), 2u);
}

TEST(GridContainer, TakeAllEmptiesEverything) {
  GridContainer g = make_grid({4}, 2);
  Rng rng(1);
  g.insert(list(ind(1, 0.9, vec({0.1})), ind(2, 0.5, vec({0.1})), ind(3, 0.1, vec({0.6})), ind(4, 0.3, vec({0.9}))),
           rng);
  ASSERT_EQ(g.size(), 4u);
  auto all = g.take_all();
  ASSERT_EQ(all.size(), 4u);
  std::vector<std::uint64_t> ids;
  for (const auto& p : all) ids.push_back(p->id);
  std::sort(ids.begin(), ids.end());
  EXPECT_EQ(ids, (std::vector<std::uint64_t>{1, 2, 3, 4}));
  EXPECT_EQ(g.size(), 0u);
  EXPECT_EQ(g.filled_cells(), 0u);
  EXPECT_TRUE(g.filled_cell_indices().empty());
  for (std::size_t c = 0; c < 4; ++c) EXPECT_TRUE(g.cells()[c].empty());
}

}  // namespace
}  // namespace eqd
