// Helpers of the depth-ordering tests (orderings_test.cpp, orderings_pareto_adaptive_test.cpp):
// hand-made individuals and one-cell grids.
#pragma once

#include <cstdint>
#include <limits>
#include <memory>
#include <utility>
#include <vector>

#include "extract_qd/core/depth_ordering.hpp"
#include "extract_qd/core/grid.hpp"

namespace eqd {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

// An individual of a 1-D descriptor space at `descriptor` with `samples` samples of `fitness`
// (so its median and mean are `fitness`), then the descriptor spread set to `spread`.
inline std::unique_ptr<Individual> who(std::uint64_t id, double fitness, double spread, std::size_t samples = 1,
                                       double descriptor = 0.5) {
  auto p = std::make_unique<Individual>(id, Vector::Constant(2, static_cast<double>(id)), 1, 50, kNoParent, 0);
  for (std::size_t s = 0; s < samples; ++s) p->samples.add(fitness, &descriptor);
  p->recompute_estimates(FitnessEstimator::kMedian);
  p->estimates.descriptor_spread = spread;
  return p;
}

inline std::vector<std::uint64_t> ids(const Members& m) {
  std::vector<std::uint64_t> out;
  for (const auto& p : m) out.push_back(p ? p->id : 0);
  return out;
}

using Ids = std::vector<std::uint64_t>;

// A one-cell grid of the given depth and ordering (descriptor space [0, 1], one bin).
inline GridContainer one_cell(std::size_t depth, std::shared_ptr<const DepthOrdering> ordering) {
  return GridContainer(GridGeometry({Vector::Zero(1), Vector::Ones(1)}, {1}), depth, std::move(ordering));
}

inline std::vector<std::unique_ptr<Individual>> batch(std::unique_ptr<Individual> a) {
  std::vector<std::unique_ptr<Individual>> v;
  v.push_back(std::move(a));
  return v;
}

inline InsertStatus insert_one(GridContainer& g, std::unique_ptr<Individual> a, Rng& rng) {
  return g.insert(batch(std::move(a)), rng).status.at(0);
}

inline Ids cell_ids(const GridContainer& g, std::size_t cell = 0) { return ids(g.cells()[cell]); }

}  // namespace
}  // namespace eqd
