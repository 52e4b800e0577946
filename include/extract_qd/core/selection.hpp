#pragma once
#include <string>
#include <vector>

#include "extract_qd/core/grid.hpp"
#include "extract_qd/core/random.hpp"

namespace eqd {

// Chooses parents (copied, never removed) from the container.
class Selection {
 public:
  virtual ~Selection() = default;
  virtual std::string name() const = 0;
  // Returns `count` parents; the container must not be empty.
  virtual std::vector<const Individual*> select(const GridContainer& container, std::size_t count, Rng& rng) const = 0;
};

// Uniform over filled cells, taking the top of each cell's depth.
class UniformTopSelection final : public Selection {
 public:
  std::string name() const override { return "uniform"; }
  std::vector<const Individual*> select(const GridContainer& container, std::size_t count, Rng& rng) const override;
};

// Deep-Grid: uniform over filled cells, then fitness-proportional within the cell's depth
// (weights fitness - min + epsilon, so negative fitness works; equal fitness gives uniform).
class FitnessProportionalDepthSelection final : public Selection {
 public:
  std::string name() const override { return "fitness_proportional"; }
  std::vector<const Individual*> select(const GridContainer& container, std::size_t count, Rng& rng) const override;
};

// ARIA: uniform over filled cells that touch an empty cell (a neighbour at +-1 in one
// dimension), top of depth; uniform over all filled cells when none does.
// Empty cells at +-1 in one dimension of `cell`.
std::vector<std::size_t> empty_neighbours(const GridContainer& container, std::size_t cell);

class EdgeSelection final : public Selection {
 public:
  std::string name() const override { return "edge"; }
  std::vector<const Individual*> select(const GridContainer& container, std::size_t count, Rng& rng) const override;
  static std::vector<std::size_t> edge_cells(const GridContainer& container);
};

// MOME-X: uniform over filled cells, then within the cell's front with probability proportional
// to crowding distance (boundary members count as twice the largest finite distance).
class CrowdingSelection final : public Selection {
 public:
  std::string name() const override { return "crowding"; }
  std::vector<const Individual*> select(const GridContainer& container, std::size_t count, Rng& rng) const override;
};

}  // namespace eqd
