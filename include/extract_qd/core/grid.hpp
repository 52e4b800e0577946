#pragma once
#include <memory>
#include <string>
#include <vector>

#include "extract_qd/core/depth_ordering.hpp"
#include "extract_qd/core/individual.hpp"
#include "extract_qd/core/random.hpp"
#include "extract_qd/core/types.hpp"

namespace eqd {

// Uniform bins over the descriptor bounds; a descriptor outside the bounds goes to the edge cell.
class GridGeometry {
 public:
  GridGeometry(Bounds descriptor_bounds, std::vector<int> cells_per_dimension);

  std::size_t num_cells() const { return num_cells_; }
  std::size_t dimension() const { return bounds_.dimension(); }
  const Bounds& bounds() const { return bounds_; }
  const std::vector<int>& cells_per_dimension() const { return cells_per_dimension_; }

  // floor((d - lower) / (upper - lower) * n) per dimension, clamped, row-major over dimensions.
  std::size_t cell_of(const Vector& descriptor) const;
  Vector cell_center(std::size_t cell) const;

 private:
  Bounds bounds_;
  std::vector<int> cells_per_dimension_;
  std::size_t num_cells_ = 0;
};

enum class InsertStatus { kNewCell, kNewTop, kKeptInDepth, kRejected, kDeferred };

struct InsertSummary {
  std::vector<InsertStatus> status;  // one per candidate, in input order
  std::size_t count(InsertStatus s) const;
};

// Grid of C cells, each holding up to `depth` individuals ordered best first.
class GridContainer {
 public:
  using Slot = std::unique_ptr<Individual>;
  using Cell = std::vector<Slot>;

  GridContainer(GridGeometry geometry, std::size_t depth, std::shared_ptr<const DepthOrdering> ordering);

  // Candidates enter their cells together; each touched cell is re-ranked and truncated to depth.
  // Whoever that drops (rejected candidates, evicted members) goes to `dropped`, whole, if given,
  // so the caller can reuse them for new offspring; otherwise they are destroyed.
  InsertSummary insert(std::vector<Slot> candidates, Rng& rng, std::vector<Slot>* dropped = nullptr);

  // Newcomers the ordering held back for more samples (Adapt-ME's buffer), oldest first.
  const std::vector<Slot>& pending() const { return pending_; }
  std::vector<Slot> take_pending(std::size_t count);
  void restore_pending(std::vector<Slot> pending);  // checkpoint restore only

  // Removes and returns the individual at (cell, rank); lower ranks shift up.
  Slot take(std::size_t cell, std::size_t rank);
  std::vector<Slot> take_all();
  // Puts individuals back into an empty cell in the given order (checkpoint restore only).
  void restore_cell(std::size_t cell, std::vector<Slot> members);

  const GridGeometry& geometry() const { return geometry_; }
  std::size_t depth() const { return depth_; }
  std::size_t capacity() const { return geometry_.num_cells() * depth_; }
  const std::vector<Cell>& cells() const { return cells_; }
  const Individual* top(std::size_t cell) const { return cells_[cell].empty() ? nullptr : cells_[cell].front().get(); }
  std::size_t filled_cells() const { return filled_cells_; }
  std::size_t size() const { return size_; }  // individuals over all depths
  // Indices of non-empty cells, ascending.
  std::vector<std::size_t> filled_cell_indices() const;

 private:
  // insert() at depth 1 under ranks_by_fitness_only(): the same cells, statuses and drops.
  InsertSummary insert_fittest(std::vector<Slot>& candidates, std::vector<Slot>& leaving);

  // Per-cell bookkeeping of insert_fittest, kept between calls (no allocation per batch).
  struct BatchMark {
    std::uint64_t batch = 0;     // the last batch that touched the cell
    std::size_t holder = 0;      // that batch's candidate now on top, if it came from the batch
    bool holder_is_new = false;  // the top came from that batch
    bool started_empty = false;  // the cell was empty when that batch began
  };

  GridGeometry geometry_;
  std::size_t depth_;
  std::shared_ptr<const DepthOrdering> ordering_;
  std::vector<Cell> cells_;
  std::vector<Slot> pending_;
  std::size_t filled_cells_ = 0;
  std::size_t size_ = 0;
  std::vector<BatchMark> marks_;
  std::vector<std::size_t> candidate_cells_;
  std::uint64_t batches_ = 0;
};

}  // namespace eqd
