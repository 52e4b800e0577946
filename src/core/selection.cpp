// Selection operators: which elites become parents.
#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>

#include "extract_qd/core/selection.hpp"
#include "extract_qd/core/module_registry.hpp"

namespace eqd {

namespace {
// Draws `count` parents: a cell uniformly from `cells`, then `within(cell, rng)` picks its member.
template <typename Within>
std::vector<const Individual*> draw_parents(const GridContainer& container, const std::vector<std::size_t>& cells,
                                            std::size_t count, Rng& rng, Within within) {
  if (cells.empty()) throw std::logic_error("selection from an empty container");
  std::uniform_int_distribution<std::size_t> pick(0, cells.size() - 1);
  std::vector<const Individual*> parents;
  parents.reserve(count);
  for (std::size_t i = 0; i < count; ++i) parents.push_back(within(container.cells()[cells[pick(rng)]], rng));
  return parents;
}

const Individual* top_of(const GridContainer::Cell& cell, Rng&) { return cell.front().get(); }
}  // namespace

std::vector<const Individual*> UniformTopSelection::select(const GridContainer& container, std::size_t count,
                                                           Rng& rng) const {
  return draw_parents(container, container.filled_cell_indices(), count, rng, top_of);
}

namespace {
const Individual* weighted_pick(const std::vector<const Individual*>& who, const std::vector<double>& weight,
                                Rng& rng) {
  double total = 0.0;
  for (double w : weight) total += w;
  std::uniform_real_distribution<double> u(0.0, total);
  if (!(total > 0.0)) return who[std::uniform_int_distribution<std::size_t>(0, who.size() - 1)(rng)];
  double x = u(rng);
  for (std::size_t i = 0; i < who.size(); ++i) {
    x -= weight[i];
    if (x < 0.0) return who[i];
  }
  return who.back();
}
}  // namespace

std::vector<const Individual*> FitnessProportionalDepthSelection::select(const GridContainer& container,
                                                                         std::size_t count, Rng& rng) const {
  std::vector<const Individual*> who;
  std::vector<double> weight;
  return draw_parents(container, container.filled_cell_indices(), count, rng,
                      [&](const GridContainer::Cell& cell, Rng& r) {
                        who.clear();
                        weight.clear();
                        double lowest = std::numeric_limits<double>::infinity();
                        for (const auto& m : cell) lowest = std::min(lowest, m->estimates.fitness);
                        for (const auto& m : cell) {
                          who.push_back(m.get());
                          weight.push_back(m->estimates.fitness - lowest + 1e-9);
                        }
                        return weighted_pick(who, weight, r);
                      });
}

std::vector<std::size_t> empty_neighbours(const GridContainer& container, std::size_t cell) {
  const std::vector<int>& n = container.geometry().cells_per_dimension();
  std::vector<std::size_t> stride(n.size(), 1);
  for (std::size_t k = n.size(); k-- > 1;) stride[k - 1] = stride[k] * static_cast<std::size_t>(n[k]);
  std::vector<std::size_t> out;
  for (std::size_t k = 0; k < n.size(); ++k) {
    const std::size_t coordinate = (cell / stride[k]) % static_cast<std::size_t>(n[k]);
    if (coordinate > 0 && !container.top(cell - stride[k])) out.push_back(cell - stride[k]);
    if (coordinate + 1 < static_cast<std::size_t>(n[k]) && !container.top(cell + stride[k]))
      out.push_back(cell + stride[k]);
  }
  return out;
}

std::vector<std::size_t> EdgeSelection::edge_cells(const GridContainer& container) {
  std::vector<std::size_t> out;
  for (std::size_t cell : container.filled_cell_indices())
    if (!empty_neighbours(container, cell).empty()) out.push_back(cell);
  return out;
}

std::vector<const Individual*> EdgeSelection::select(const GridContainer& container, std::size_t count,
                                                     Rng& rng) const {
  std::vector<std::size_t> cells = edge_cells(container);
  if (cells.empty()) cells = container.filled_cell_indices();
  return draw_parents(container, cells, count, rng, top_of);
}

std::vector<const Individual*> CrowdingSelection::select(const GridContainer& container, std::size_t count,
                                                         Rng& rng) const {
  return draw_parents(container, container.filled_cell_indices(), count, rng,
                      [](const GridContainer::Cell& cell, Rng& r) {
                        std::vector<const Individual*> front;
                        for (const auto& m : cell) front.push_back(m.get());
                        std::vector<double> d = crowding_distances(front);
                        double largest = 0.0;
                        for (double v : d)
                          if (std::isfinite(v)) largest = std::max(largest, v);
                        for (double& v : d)
                          if (!std::isfinite(v)) v = largest > 0.0 ? 2.0 * largest : 1.0;
                        return weighted_pick(front, d, r);
                      });
}

// ---------- registration ----------

namespace {
const RegisterModule<Selection> kUniform("uniform", without_keys<Selection, UniformTopSelection>());
const RegisterModule<Selection> kFitnessProportional("fitness_proportional",
                                                     without_keys<Selection, FitnessProportionalDepthSelection>());
const RegisterModule<Selection> kEdge("edge", without_keys<Selection, EdgeSelection>());
const RegisterModule<Selection> kCrowding("crowding", without_keys<Selection, CrowdingSelection>());
}  // namespace

}  // namespace eqd
