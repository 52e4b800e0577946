// Depth ordering, selection, variation and extraction operators.
#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>

#include "extract_qd/core/depth_ordering.hpp"
#include "extract_qd/core/extraction.hpp"
#include "extract_qd/core/selection.hpp"
#include "extract_qd/core/variation.hpp"

namespace eqd {

void FitnessRankOrdering::arrange(std::vector<std::unique_ptr<Individual>>& members, std::size_t incumbents,
                                  std::size_t depth, Rng& /*rng*/) const {
  // Incumbents are already ordered: insert each newcomer after every member at least as fit, which
  // is what a stable sort would do (ties favour the incumbent, then the earlier newcomer) without
  // its temporary buffer.
  const auto fitter = [](double f, const std::unique_ptr<Individual>& m) { return f > m->estimates.fitness; };
  for (std::size_t i = std::min(incumbents, members.size()); i < members.size(); ++i) {
    const auto begin = members.begin();
    const auto place = std::upper_bound(begin, begin + static_cast<long>(i), members[i]->estimates.fitness, fitter);
    std::rotate(place, begin + static_cast<long>(i), begin + static_cast<long>(i) + 1);
  }
  if (members.size() > depth) members.resize(depth);
}

std::vector<const Individual*> UniformTopSelection::select(const GridContainer& container, std::size_t count,
                                                           Rng& rng) const {
  const std::vector<std::size_t> filled = container.filled_cell_indices();
  if (filled.empty()) throw std::logic_error("selection from an empty container");
  std::uniform_int_distribution<std::size_t> pick(0, filled.size() - 1);
  std::vector<const Individual*> parents;
  parents.reserve(count);
  for (std::size_t i = 0; i < count; ++i) parents.push_back(container.top(filled[pick(rng)]));
  return parents;
}

GaussianVariation::GaussianVariation(double sigma) : sigma_(sigma) {
  if (!(sigma_ >= 0.0) || !std::isfinite(sigma_))
    throw std::invalid_argument("algorithm.variation.sigma must be a finite value >= 0");
}

Vector GaussianVariation::vary(const std::vector<const Vector*>& parents, const Bounds& bounds, Rng& rng) const {
  std::normal_distribution<double> normal(0.0, 1.0);
  Vector child = *parents.at(0);
  for (Eigen::Index i = 0; i < child.size(); ++i) child[i] += sigma_ * normal(rng);
  return bounds.clip(child);
}

IsoLineDDVariation::IsoLineDDVariation(double sigma_iso, double sigma_line)
    : sigma_iso_(sigma_iso), sigma_line_(sigma_line) {
  if (!(sigma_iso_ >= 0.0) || !std::isfinite(sigma_iso_))
    throw std::invalid_argument("algorithm.variation.sigma_iso must be a finite value >= 0");
  if (!(sigma_line_ >= 0.0) || !std::isfinite(sigma_line_))
    throw std::invalid_argument("algorithm.variation.sigma_line must be a finite value >= 0");
}

Vector IsoLineDDVariation::vary(const std::vector<const Vector*>& parents, const Bounds& bounds, Rng& rng) const {
  std::normal_distribution<double> normal(0.0, 1.0);
  const Vector& x1 = *parents.at(0);
  const Vector& x2 = *parents.at(1);
  Vector child = x1;
  for (Eigen::Index i = 0; i < child.size(); ++i) child[i] += sigma_iso_ * normal(rng);
  child += sigma_line_ * normal(rng) * (x2 - x1);
  return bounds.clip(child);
}

RandomExponentialExtraction::RandomExponentialExtraction(std::size_t count) : count_(count) {}

std::size_t RandomExponentialExtraction::max_extracts(const GridContainer& container) const {
  return std::min(count_, container.capacity());
}

std::vector<std::unique_ptr<Individual>> RandomExponentialExtraction::extract(GridContainer& container,
                                                                              Rng& rng) const {
  struct Candidate {
    double key;
    std::size_t cell;
    std::size_t rank;
  };
  std::vector<Candidate> slots;
  slots.reserve(container.size());
  // Weighted sampling without replacement (Efraimidis & Spirakis): keep the k largest
  // u^(1/w); with w = exp(-rank) its log is log(u) * exp(rank).
  std::vector<double> growth(container.depth());
  for (std::size_t r = 0; r < growth.size(); ++r) growth[r] = std::exp(static_cast<double>(r));
  std::uniform_real_distribution<double> uniform(0.0, 1.0);
  const auto& cells = container.cells();
  for (std::size_t c = 0; c < cells.size(); ++c) {
    for (std::size_t r = 0; r < cells[c].size(); ++r) {
      double u = uniform(rng);
      if (u <= 0.0) u = std::numeric_limits<double>::min();
      slots.push_back({std::log(u) * growth[r], c, r});
    }
  }
  const std::size_t k = std::min(count_, slots.size());
  // A strict total order, so nth_element picks the same set a full sort would.
  std::nth_element(slots.begin(), slots.begin() + static_cast<long>(k), slots.end(),
                   [](const Candidate& a, const Candidate& b) {
                     if (a.key != b.key) return a.key > b.key;
                     return a.cell != b.cell ? a.cell < b.cell : a.rank < b.rank;
                   });
  slots.resize(k);
  // Take deeper ranks first so earlier indices stay valid; return in (cell, rank) order.
  std::sort(slots.begin(), slots.end(), [](const Candidate& a, const Candidate& b) {
    return a.cell != b.cell ? a.cell < b.cell : a.rank > b.rank;
  });
  std::vector<std::unique_ptr<Individual>> out;
  out.reserve(k);
  for (const Candidate& s : slots) out.push_back(container.take(s.cell, s.rank));
  // Within each cell we took deepest first; restore top-first order.
  for (std::size_t begin = 0; begin < k;) {
    std::size_t end = begin;
    while (end < k && slots[end].cell == slots[begin].cell) ++end;
    std::reverse(out.begin() + static_cast<long>(begin), out.begin() + static_cast<long>(end));
    begin = end;
  }
  return out;
}

std::vector<std::unique_ptr<Individual>> WholeContainerExtraction::extract(GridContainer& container, Rng&) const {
  return container.take_all();
}

}  // namespace eqd
