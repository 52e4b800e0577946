#include "extract_qd/core/grid.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

namespace eqd {

GridGeometry::GridGeometry(Bounds descriptor_bounds, std::vector<int> cells_per_dimension)
    : bounds_(std::move(descriptor_bounds)), cells_per_dimension_(std::move(cells_per_dimension)) {
  const std::size_t dim = bounds_.dimension();
  if (dim == 0) throw std::invalid_argument("grid: descriptor dimension must be at least 1");
  if (static_cast<std::size_t>(bounds_.upper.size()) != dim)
    throw std::invalid_argument("grid: descriptor lower and upper bounds differ in dimension");
  if (cells_per_dimension_.size() != dim)
    throw std::invalid_argument("grid: cells_per_dimension has " + std::to_string(cells_per_dimension_.size()) +
                                " entries but the descriptor has " + std::to_string(dim) + " dimensions");
  num_cells_ = 1;
  for (std::size_t i = 0; i < dim; ++i) {
    if (cells_per_dimension_[i] < 1) throw std::invalid_argument("grid: cells_per_dimension entries must be >= 1");
    if (!std::isfinite(bounds_.lower[static_cast<Eigen::Index>(i)]) ||
        !std::isfinite(bounds_.upper[static_cast<Eigen::Index>(i)]))
      throw std::invalid_argument("grid: descriptor bounds must be finite in dimension " + std::to_string(i));
    if (!(bounds_.upper[static_cast<Eigen::Index>(i)] > bounds_.lower[static_cast<Eigen::Index>(i)]))
      throw std::invalid_argument("grid: descriptor upper bound must exceed lower bound in dimension " +
                                  std::to_string(i));
    num_cells_ *= static_cast<std::size_t>(cells_per_dimension_[i]);
  }
}

std::size_t GridGeometry::cell_of(const Vector& descriptor) const {
  std::size_t index = 0;
  for (std::size_t i = 0; i < dimension(); ++i) {
    const auto e = static_cast<Eigen::Index>(i);
    const int n = cells_per_dimension_[i];
    const double unit = (descriptor[e] - bounds_.lower[e]) / (bounds_.upper[e] - bounds_.lower[e]);
    // Clamp in double before the cast: far out-of-bounds values would overflow an int.
    // NaN (never inserted: results are validated) lands in bin 0. The cast truncates, which is
    // floor(unit * n) for every value it sees (positive, below n - 1), without the libm call.
    const double scaled = unit * n;
    const int bin = !(scaled > 0.0) ? 0 : scaled >= n - 1 ? n - 1 : static_cast<int>(scaled);
    index = index * static_cast<std::size_t>(n) + static_cast<std::size_t>(bin);
  }
  return index;
}

Vector GridGeometry::cell_center(std::size_t cell) const {
  Vector center(static_cast<Eigen::Index>(dimension()));
  for (std::size_t k = dimension(); k-- > 0;) {
    const auto e = static_cast<Eigen::Index>(k);
    const auto n = static_cast<std::size_t>(cells_per_dimension_[k]);
    const std::size_t bin = cell % n;
    cell /= n;
    center[e] = bounds_.lower[e] +
                (static_cast<double>(bin) + 0.5) / static_cast<double>(n) * (bounds_.upper[e] - bounds_.lower[e]);
  }
  return center;
}

std::size_t InsertSummary::count(InsertStatus s) const {
  return static_cast<std::size_t>(std::count(status.begin(), status.end(), s));
}

GridContainer::GridContainer(GridGeometry geometry, std::size_t depth, std::shared_ptr<const DepthOrdering> ordering)
    : geometry_(std::move(geometry)), depth_(depth), ordering_(std::move(ordering)) {
  if (depth_ < 1) throw std::invalid_argument("grid: depth must be at least 1");
  if (!ordering_) throw std::invalid_argument("grid: a depth ordering is required");
  cells_.resize(geometry_.num_cells());
}

InsertSummary GridContainer::insert(std::vector<Slot> candidates, Rng& rng, std::vector<Slot>* dropped) {
  std::vector<Slot> bin;
  std::vector<Slot>& leaving = dropped ? *dropped : bin;
  if (!dropped) bin.reserve(candidates.size());
  if (depth_ == 1 && ordering_->ranks_by_fitness_only()) return insert_fittest(candidates, leaving);
  InsertSummary summary;
  summary.status.assign(candidates.size(), InsertStatus::kRejected);
  // Group candidates by cell, keeping input order within a cell.
  std::vector<std::pair<std::size_t, std::size_t>> by_cell;  // (cell, candidate index)
  by_cell.reserve(candidates.size());
  for (std::size_t i = 0; i < candidates.size(); ++i) {
    if (!candidates[i]) throw std::invalid_argument("grid: null candidate");
    by_cell.emplace_back(geometry_.cell_of(candidates[i]->estimates.descriptor), i);
  }
  std::sort(by_cell.begin(), by_cell.end());  // (cell, index) pairs are unique: same order as a stable sort

  std::vector<const Individual*> newcomers;
  for (std::size_t begin = 0; begin < by_cell.size();) {
    const std::size_t cell_index = by_cell[begin].first;
    std::size_t end = begin;
    while (end < by_cell.size() && by_cell[end].first == cell_index) ++end;

    Cell& cell = cells_[cell_index];
    const bool was_empty = cell.empty();
    const std::size_t incumbents = cell.size();
    size_ -= incumbents;
    newcomers.clear();
    for (std::size_t k = begin; k < end; ++k) {
      newcomers.push_back(candidates[by_cell[k].second].get());
      cell.push_back(std::move(candidates[by_cell[k].second]));
    }
    const std::size_t pending_before = pending_.size();
    ordering_->arrange_or_defer(cell, incumbents, depth_, rng, pending_, &leaving);
    for (std::size_t k = depth_; k < cell.size(); ++k) leaving.push_back(std::move(cell[k]));
    if (cell.size() > depth_) cell.resize(depth_);
    size_ += cell.size();
    if (was_empty && !cell.empty()) ++filled_cells_;

    for (std::size_t k = pending_before; k < pending_.size(); ++k) {
      for (std::size_t j = begin; j < end; ++j)
        if (newcomers[j - begin] == pending_[k].get()) summary.status[by_cell[j].second] = InsertStatus::kDeferred;
    }
    for (std::size_t k = begin; k < end; ++k) {
      const Individual* who = newcomers[k - begin];
      for (std::size_t rank = 0; rank < cell.size(); ++rank) {
        if (cell[rank].get() != who) continue;
        InsertStatus& s = summary.status[by_cell[k].second];
        if (rank > 0)
          s = InsertStatus::kKeptInDepth;
        else
          s = was_empty ? InsertStatus::kNewCell : InsertStatus::kNewTop;
        break;
      }
    }
    begin = end;
  }
  return summary;
}

InsertSummary GridContainer::insert_fittest(std::vector<Slot>& candidates, std::vector<Slot>& leaving) {
  InsertSummary summary;
  summary.status.assign(candidates.size(), InsertStatus::kRejected);
  // Every candidate is checked before anything moves, as in insert().
  candidate_cells_.resize(candidates.size());
  for (std::size_t i = 0; i < candidates.size(); ++i) {
    if (!candidates[i]) throw std::invalid_argument("grid: null candidate");
    candidate_cells_[i] = geometry_.cell_of(candidates[i]->estimates.descriptor);
  }
  if (marks_.size() != cells_.size()) marks_.assign(cells_.size(), BatchMark{});
  const std::uint64_t batch = ++batches_;
  // In input order each candidate meets the cell's current top and takes its place only when
  // strictly fitter: the fittest of the cell and the batch, the earliest among equals, which is
  // where FitnessRankOrdering's ranking of the whole group puts first.
  for (std::size_t i = 0; i < candidates.size(); ++i) {
    const std::size_t c = candidate_cells_[i];
    Cell& cell = cells_[c];
    BatchMark& mark = marks_[c];
    if (mark.batch != batch) mark = BatchMark{batch, 0, false, cell.empty()};
    if (cell.empty()) {
      cell.push_back(std::move(candidates[i]));
      ++size_;
      ++filled_cells_;
    } else if (candidates[i]->estimates.fitness > cell.front()->estimates.fitness) {
      if (mark.holder_is_new) summary.status[mark.holder] = InsertStatus::kRejected;
      leaving.push_back(std::move(cell.front()));
      cell.front() = std::move(candidates[i]);
    } else {
      leaving.push_back(std::move(candidates[i]));
      continue;
    }
    mark.holder = i;
    mark.holder_is_new = true;
    summary.status[i] = mark.started_empty ? InsertStatus::kNewCell : InsertStatus::kNewTop;
  }
  return summary;
}

GridContainer::Slot GridContainer::take(std::size_t cell_index, std::size_t rank) {
  Cell& cell = cells_.at(cell_index);
  if (rank >= cell.size()) throw std::out_of_range("grid: no individual at that rank");
  Slot out = std::move(cell[rank]);
  cell.erase(cell.begin() + static_cast<long>(rank));
  --size_;
  if (cell.empty()) --filled_cells_;
  return out;
}

std::vector<GridContainer::Slot> GridContainer::take_all() {
  std::vector<Slot> out;
  out.reserve(size_);
  for (Cell& cell : cells_) {
    for (Slot& s : cell) out.push_back(std::move(s));
    cell.clear();
  }
  size_ = 0;
  filled_cells_ = 0;
  return out;
}

std::vector<GridContainer::Slot> GridContainer::take_pending(std::size_t count) {
  count = std::min(count, pending_.size());
  std::vector<Slot> out(std::make_move_iterator(pending_.begin()),
                        std::make_move_iterator(pending_.begin() + static_cast<long>(count)));
  pending_.erase(pending_.begin(), pending_.begin() + static_cast<long>(count));
  return out;
}

void GridContainer::restore_pending(std::vector<Slot> pending) {
  if (!pending_.empty()) throw std::logic_error("grid: restore_pending on a non-empty buffer");
  pending_ = std::move(pending);
}

void GridContainer::restore_cell(std::size_t cell_index, std::vector<Slot> members) {
  Cell& cell = cells_.at(cell_index);
  if (!cell.empty()) throw std::logic_error("grid: restore_cell on a non-empty cell");
  if (members.size() > depth_) throw std::runtime_error("checkpoint cell holds more individuals than the depth");
  if (members.empty()) return;
  size_ += members.size();
  ++filled_cells_;
  cell = std::move(members);
}

std::vector<std::size_t> GridContainer::filled_cell_indices() const {
  std::vector<std::size_t> out;
  out.reserve(filled_cells_);
  for (std::size_t i = 0; i < cells_.size(); ++i)
    if (!cells_[i].empty()) out.push_back(i);
  return out;
}

}  // namespace eqd
