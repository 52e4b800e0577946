// Selection, variation and extraction operators (depth orderings are in orderings.cpp).
#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>

#include "extract_qd/core/algorithm.hpp"
#include "extract_qd/core/extraction.hpp"
#include "extract_qd/core/selection.hpp"
#include "extract_qd/core/variation.hpp"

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

PolynomialVariation::PolynomialVariation(double eta, double proportion) : eta_(eta), proportion_(proportion) {
  if (!(eta_ >= 0.0) || !std::isfinite(eta_)) throw std::invalid_argument("algorithm.variation.eta must be a finite value >= 0");
  if (!(proportion_ >= 0.0 && proportion_ <= 1.0))
    throw std::invalid_argument("algorithm.variation.proportion must lie in [0, 1]");
}

Vector PolynomialVariation::vary(const std::vector<const Vector*>& parents, const Bounds& bounds, Rng& rng) const {
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  Vector child = *parents.at(0);
  const double power = 1.0 / (eta_ + 1.0);
  for (Eigen::Index i = 0; i < child.size(); ++i) {
    const double lo = bounds.lower[i];
    const double hi = bounds.upper[i];
    const double mutate = unit(rng);
    const double u = unit(rng);
    if (mutate >= proportion_ || !(hi > lo)) continue;
    const double x = std::clamp(child[i], lo, hi);
    const double d1 = (x - lo) / (hi - lo);
    const double d2 = (hi - x) / (hi - lo);
    double dq;
    if (u < 0.5) {
      const double v = 2.0 * u + (1.0 - 2.0 * u) * std::pow(1.0 - d1, eta_ + 1.0);
      dq = std::pow(v, power) - 1.0;
    } else {
      const double v = 2.0 * (1.0 - u) + 2.0 * (u - 0.5) * std::pow(1.0 - d2, eta_ + 1.0);
      dq = 1.0 - std::pow(v, power);
    }
    child[i] = x + dq * (hi - lo);
  }
  return bounds.clip(child);
}

RandomExponentialExtraction::RandomExponentialExtraction(std::size_t count) : count_(count) {}

std::size_t RandomExponentialExtraction::max_extracts(const GridContainer& container) const {
  return std::min(count_, container.capacity());
}

namespace {
struct KeyedSlot {
  double key;
  std::size_t cell;
  std::size_t rank;
};

// Takes the k slots with the largest keys out of the container, returned in (cell, rank) order.
std::vector<std::unique_ptr<Individual>> take_largest(GridContainer& container, std::vector<KeyedSlot> slots,
                                                      std::size_t count) {
  const std::size_t k = std::min(count, slots.size());
  // A strict total order, so nth_element picks the same set a full sort would.
  std::nth_element(slots.begin(), slots.begin() + static_cast<long>(k), slots.end(),
                   [](const KeyedSlot& a, const KeyedSlot& b) {
                     if (a.key != b.key) return a.key > b.key;
                     return a.cell != b.cell ? a.cell < b.cell : a.rank < b.rank;
                   });
  slots.resize(k);
  // Take deeper ranks first so earlier indices stay valid; return in (cell, rank) order.
  std::sort(slots.begin(), slots.end(), [](const KeyedSlot& a, const KeyedSlot& b) {
    return a.cell != b.cell ? a.cell < b.cell : a.rank > b.rank;
  });
  std::vector<std::unique_ptr<Individual>> out;
  out.reserve(k);
  for (const KeyedSlot& s : slots) out.push_back(container.take(s.cell, s.rank));
  // Within each cell we took deepest first; restore top-first order.
  for (std::size_t begin = 0; begin < k;) {
    std::size_t end = begin;
    while (end < k && slots[end].cell == slots[begin].cell) ++end;
    std::reverse(out.begin() + static_cast<long>(begin), out.begin() + static_cast<long>(end));
    begin = end;
  }
  return out;
}

double positive_uniform(Rng& rng) {
  std::uniform_real_distribution<double> uniform(0.0, 1.0);
  const double u = uniform(rng);
  return u <= 0.0 ? std::numeric_limits<double>::min() : u;
}
}  // namespace

std::vector<std::unique_ptr<Individual>> RandomExponentialExtraction::extract(GridContainer& container,
                                                                              Rng& rng) const {
  std::vector<KeyedSlot> slots;
  slots.reserve(container.size());
  // Weighted sampling without replacement (Efraimidis & Spirakis): keep the k largest
  // u^(1/w); with w = exp(-rank) its log is log(u) * exp(rank).
  std::vector<double> growth(container.depth());
  for (std::size_t r = 0; r < growth.size(); ++r) growth[r] = std::exp(static_cast<double>(r));
  const auto& cells = container.cells();
  for (std::size_t c = 0; c < cells.size(); ++c)
    for (std::size_t r = 0; r < cells[c].size(); ++r) slots.push_back({std::log(positive_uniform(rng)) * growth[r], c, r});
  return take_largest(container, std::move(slots), count_);
}

UncertaintyExtraction::UncertaintyExtraction(std::size_t count, double floor_weight)
    : count_(count), floor_(floor_weight) {
  if (!(floor_ > 0.0) || !std::isfinite(floor_))
    throw std::invalid_argument("config key 'algorithm.extraction.floor_weight' must be finite and > 0");
}

std::size_t UncertaintyExtraction::max_extracts(const GridContainer& container) const {
  return std::min(count_, container.capacity());
}

namespace {
double normal_cdf(double z) { return 0.5 * std::erfc(-z / std::sqrt(2.0)); }

// Unbiased variance of an individual's fitness samples (0 with fewer than two).
double fitness_variance(const Individual& who) {
  const auto& f = who.samples.fitness_values();
  if (f.size() < 2) return 0.0;
  double mean = 0.0;
  for (double v : f) mean += v;
  mean /= static_cast<double>(f.size());
  double sq = 0.0;
  for (double v : f) sq += (v - mean) * (v - mean);
  return sq / static_cast<double>(f.size() - 1);
}

// Per-dimension descriptor variance from the spread (RMS distance to the mean over all dimensions).
double descriptor_variance(const Individual& who) {
  const std::size_t n = who.samples.size();
  if (n < 2) return 0.0;
  const double s = who.estimates.descriptor_spread;
  return s * s * static_cast<double>(n) / static_cast<double>(n - 1) /
         static_cast<double>(who.samples.descriptor_dimension());
}

// Shrinks an individual's variance towards the pooled one (prior weight of two samples).
double shrunk(double own, std::size_t n, double pooled) {
  constexpr double kPrior = 2.0;
  const double dof = n >= 2 ? static_cast<double>(n - 1) : 0.0;
  return (own * dof + pooled * kPrior) / (dof + kPrior);
}

// Probability that the true mean descriptor lies in the individual's cell, per dimension product.
double probability_in_cell(const Individual& who, std::size_t cell, const GridGeometry& g, double variance) {
  const std::size_t n = std::max<std::size_t>(who.samples.size(), 1);
  const double se = std::sqrt(variance / static_cast<double>(n));
  if (!(se > 0.0)) return 1.0;
  double p = 1.0;
  std::size_t rest = cell;
  for (std::size_t k = g.dimension(); k-- > 0;) {
    const auto e = static_cast<Eigen::Index>(k);
    const auto bins = static_cast<std::size_t>(g.cells_per_dimension()[k]);
    const std::size_t bin = rest % bins;
    rest /= bins;
    const double width = (g.bounds().upper[e] - g.bounds().lower[e]) / static_cast<double>(bins);
    const double lo = g.bounds().lower[e] + width * static_cast<double>(bin);
    const double mu = who.estimates.descriptor[e];
    // Descriptors beyond the bounds go to the edge cells, so the edge bins are open.
    const double below = bin == 0 ? 0.0 : normal_cdf((lo - mu) / se);
    const double above = bin + 1 == bins ? 1.0 : normal_cdf((lo + width - mu) / se);
    p *= std::max(0.0, above - below);
  }
  return p;
}
}  // namespace

std::vector<std::vector<double>> UncertaintyExtraction::weights(const GridContainer& container) const {
  // Pooled variances over individuals with at least two samples.
  double fitness_pool = 0.0, descriptor_pool = 0.0;
  std::size_t pooled = 0;
  for (const auto& cell : container.cells())
    for (const auto& m : cell)
      if (m->samples.size() >= 2) {
        fitness_pool += fitness_variance(*m);
        descriptor_pool += descriptor_variance(*m);
        ++pooled;
      }
  if (pooled > 0) {
    fitness_pool /= static_cast<double>(pooled);
    descriptor_pool /= static_cast<double>(pooled);
  }
  std::vector<std::vector<double>> out(container.cells().size());
  for (std::size_t c = 0; c < container.cells().size(); ++c) {
    const auto& cell = container.cells()[c];
    if (cell.empty()) continue;
    std::vector<double> se2(cell.size());
    for (std::size_t r = 0; r < cell.size(); ++r) {
      const Individual& m = *cell[r];
      const std::size_t n = std::max<std::size_t>(m.samples.size(), 1);
      se2[r] = shrunk(fitness_variance(m), m.samples.size(), fitness_pool) / static_cast<double>(n);
    }
    std::vector<double> rank(cell.size(), 0.0);
    const double top = cell[0]->estimates.fitness;
    for (std::size_t r = 1; r < cell.size(); ++r) {
      const double sd = std::sqrt(se2[0] + se2[r]);
      rank[r] = sd > 0.0 ? normal_cdf((cell[r]->estimates.fitness - top) / sd) : 0.0;
      rank[0] = std::max(rank[0], rank[r]);
    }
    out[c].resize(cell.size());
    for (std::size_t r = 0; r < cell.size(); ++r) {
      const Individual& m = *cell[r];
      const double variance = shrunk(descriptor_variance(m), m.samples.size(), descriptor_pool);
      const double misplaced = 1.0 - probability_in_cell(m, c, container.geometry(), variance);
      const double n = static_cast<double>(std::max<std::size_t>(m.samples.total_received(), 1));
      out[c][r] = floor_ + (misplaced + rank[r]) / std::sqrt(n);
    }
  }
  return out;
}

std::vector<std::unique_ptr<Individual>> UncertaintyExtraction::extract(GridContainer& container, Rng& rng) const {
  const auto w = weights(container);
  std::vector<KeyedSlot> slots;
  slots.reserve(container.size());
  for (std::size_t c = 0; c < w.size(); ++c)
    for (std::size_t r = 0; r < w[c].size(); ++r) slots.push_back({std::log(positive_uniform(rng)) / w[c][r], c, r});
  return take_largest(container, std::move(slots), count_);
}

std::vector<std::unique_ptr<Individual>> WholeContainerExtraction::extract(GridContainer& container, Rng&) const {
  return container.take_all();
}

}  // namespace eqd

namespace eqd {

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

AdaptiveExtraction::AdaptiveExtraction(std::size_t max_extracts) : max_(max_extracts) {}

std::size_t AdaptiveExtraction::planned_extracts(const GridContainer& container) const {
  std::size_t n = container.pending().size();
  for (const auto& cell : container.cells())
    for (const auto& m : cell) n += m->challenged ? 1 : 0;
  return std::min(n, max_);
}

std::vector<std::unique_ptr<Individual>> AdaptiveExtraction::extract(GridContainer& container, Rng&) const {
  std::vector<std::unique_ptr<Individual>> out = container.take_pending(max_);
  // Then challenged elites in (cell, rank) order; take deeper ranks first so indices stay valid.
  std::vector<std::pair<std::size_t, std::size_t>> slots;
  for (std::size_t c = 0; c < container.cells().size(); ++c)
    for (std::size_t r = 0; r < container.cells()[c].size(); ++r)
      if (container.cells()[c][r]->challenged) slots.emplace_back(c, r);
  const std::size_t room = max_ - out.size();
  if (slots.size() > room) slots.resize(room);
  const std::size_t first = out.size();
  for (auto it = slots.rbegin(); it != slots.rend(); ++it) {
    out.push_back(container.take(it->first, it->second));
    out.back()->challenged = false;
    out.back()->returning_elite = true;
  }
  std::reverse(out.begin() + static_cast<long>(first), out.end());
  return out;
}

}  // namespace eqd

namespace eqd {

Vector Variation::vary_individuals(const std::vector<const Individual*>& parents, const GridContainer&,
                                   const Bounds& bounds, Rng& rng) const {
  std::vector<const Vector*> genotypes;
  genotypes.reserve(parents.size());
  for (const Individual* p : parents) genotypes.push_back(&p->genotype);
  return vary(genotypes, bounds, rng);
}

AriaNesVariation::AriaNesVariation(double perturbation, double learning_rate)
    : sigma_(perturbation), learning_rate_(learning_rate) {
  if (!(sigma_ > 0.0) || !std::isfinite(sigma_))
    throw std::invalid_argument("algorithm.variation.perturbation must be a finite value > 0");
  if (!(learning_rate_ > 0.0) || !std::isfinite(learning_rate_))
    throw std::invalid_argument("algorithm.variation.learning_rate must be a finite value > 0");
}

Vector AriaNesVariation::vary(const std::vector<const Vector*>&, const Bounds&, Rng&) const {
  throw std::logic_error("aria_nes varies individuals (it needs their perturbation samples), not bare genotypes");
}

Vector AriaNesVariation::step(const Individual& parent, const GridContainer& container, std::size_t target) const {
  const std::size_t dim = static_cast<std::size_t>(parent.genotype.size());
  Vector direction = Vector::Zero(parent.genotype.size());
  const SampleBuffer& samples = parent.samples;
  const std::size_t n = samples.size();
  // Without its own perturbation samples kept in order, a parent gives no gradient.
  if (n < 2 || !(parent.perturbation_sigma > 0.0) || samples.total_received() != n) return direction;
  const GridGeometry& g = container.geometry();
  const Vector centre = g.cell_center(target);
  const std::size_t ddim = samples.descriptor_dimension();
  // A sample inside the target cell scores its fitness; one outside ranks below every inside
  // sample, by its distance to the cell's centre (closer is better).
  struct Key {
    bool inside;
    double value;  // fitness inside, minus the distance outside
    std::size_t sample;
  };
  std::vector<Key> keys(n);
  for (std::size_t s = 0; s < n; ++s) {
    const Vector d = Eigen::Map<const Vector>(samples.descriptor_at(s), static_cast<Eigen::Index>(ddim));
    const bool inside = g.cell_of(d) == target;
    keys[s] = {inside, inside ? samples.fitness_values()[s] : -(d - centre).norm(), s};
  }
  std::sort(keys.begin(), keys.end(), [](const Key& a, const Key& b) {
    if (a.inside != b.inside) return !a.inside;
    return a.value != b.value ? a.value < b.value : a.sample < b.sample;
  });
  // Centred ranks in [-0.5, 0.5]; equal keys share their mean rank.
  std::vector<double> utility(n);
  for (std::size_t begin = 0; begin < n;) {
    std::size_t end = begin + 1;
    while (end < n && keys[end].inside == keys[begin].inside && keys[end].value == keys[begin].value) ++end;
    const double rank = 0.5 * static_cast<double>(begin + end - 1);
    for (std::size_t k = begin; k < end; ++k) utility[keys[k].sample] = rank / static_cast<double>(n - 1) - 0.5;
    begin = end;
  }
  for (std::size_t s = 0; s < n; ++s) {
    if (utility[s] == 0.0) continue;
    direction += utility[s] * perturbation_direction(dim, parent.perturbation_seed, static_cast<std::uint32_t>(s));
  }
  return learning_rate_ / (static_cast<double>(n) * parent.perturbation_sigma) * direction;
}

Vector AriaNesVariation::vary_individuals(const std::vector<const Individual*>& parents,
                                          const GridContainer& container, const Bounds& bounds, Rng& rng) const {
  const Individual& parent = *parents.at(0);
  // An edge parent aims at one of its empty neighbours (exploration); an inner one at its own cell.
  const std::size_t own = container.geometry().cell_of(parent.estimates.descriptor);
  const std::vector<std::size_t> empty = empty_neighbours(container, own);
  std::size_t target = own;
  if (!empty.empty()) target = empty[std::uniform_int_distribution<std::size_t>(0, empty.size() - 1)(rng)];
  return bounds.clip(parent.genotype + step(parent, container, target));
}

}  // namespace eqd
