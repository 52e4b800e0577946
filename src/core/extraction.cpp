// Extraction operators: which elites leave the container to be re-evaluated.
#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>

#include "extract_qd/core/extraction.hpp"

#include <sstream>

#include "extract_qd/core/config_yaml.hpp"
#include "extract_qd/core/module_registry.hpp"

namespace eqd {

RandomExponentialExtraction::RandomExponentialExtraction(std::size_t count, bool waiting_first)
    : count_(count), waiting_first_(waiting_first) {}

bool waits_below_a_less_fit_member(const std::vector<std::unique_ptr<Individual>>& cell, std::size_t rank) {
  for (std::size_t above = 0; above < rank && above < cell.size(); ++above)
    if (cell[rank]->estimates.fitness > cell[above]->estimates.fitness) return true;
  return false;
}

std::size_t RandomExponentialExtraction::max_extracts_in(std::size_t capacity) const {
  return std::min(count_, capacity);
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
    for (std::size_t r = 0; r < cells[c].size(); ++r) {
      // One draw per slot either way, so without waiting members the keys are EME's. EME's keys
      // are <= 0; a waiting member's 1 + u ranks above all of them, ties broken at random.
      const double u = positive_uniform(rng);
      const bool waiting = waiting_first_ && r > 0 && waits_below_a_less_fit_member(cells[c], r);
      slots.push_back({waiting ? 1.0 + u : std::log(u) * growth[r], c, r});
    }
  return take_largest(container, std::move(slots), count_);
}

UncertaintyExtraction::UncertaintyExtraction(std::size_t count, double floor_weight)
    : count_(count), floor_(floor_weight) {
  if (!(floor_ > 0.0) || !std::isfinite(floor_))
    throw std::invalid_argument("config key 'algorithm.extraction.floor_weight' must be finite and > 0");
}

std::size_t UncertaintyExtraction::max_extracts_in(std::size_t capacity) const { return std::min(count_, capacity); }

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

// ---------- the budget ----------

Budget Extraction::plan(const AlgorithmConfig& config, std::size_t capacity) const {
  Budget b{};
  b.sampling_size = config.sampling_size;
  b.samples_per_offspring = config.samples;
  b.max_extracts = max_extracts_in(capacity);
  if (b.max_extracts + b.samples_per_offspring > b.sampling_size) {
    std::ostringstream msg;
    msg << "budget cannot be met for algorithm '" << config.name << "': extraction '" << name() << "' re-evaluates "
        << describe_extracts(config, capacity) << " with one sample each, so " << b.max_extracts << " + "
        << b.samples_per_offspring << " samples for even one offspring exceed sampling_size " << b.sampling_size
        << "; raise algorithm.sampling_size or shrink the container (cells or algorithm.depth)";
    throw BudgetError(msg.str());
  }
  b.offspring = (b.sampling_size - b.max_extracts) / b.samples_per_offspring;
  return b;
}

std::string Extraction::describe_extracts(const AlgorithmConfig&, std::size_t capacity) const {
  return std::to_string(max_extracts_in(capacity)) + " extracted elites";
}

namespace {
std::string describe_share(std::size_t extracts, const ExtractionConfig& e) {
  return std::to_string(extracts) + " extracted elites (proportion " + std::to_string(e.proportion) +
         " of sampling_size, capped at " + std::to_string(e.max_extracts) + ")";
}
}  // namespace

std::string RandomExponentialExtraction::describe_extracts(const AlgorithmConfig& config, std::size_t capacity) const {
  return describe_share(max_extracts_in(capacity), config.extraction);
}

std::string UncertaintyExtraction::describe_extracts(const AlgorithmConfig& config, std::size_t capacity) const {
  return describe_share(max_extracts_in(capacity), config.extraction);
}

std::string WholeContainerExtraction::describe_extracts(const AlgorithmConfig& config, std::size_t capacity) const {
  return "the whole container (" + std::to_string(capacity) + " slots = cells x depth " + std::to_string(config.depth) +
         ")";
}

std::string AdaptiveExtraction::describe_extracts(const AlgorithmConfig&, std::size_t) const {
  return "up to " + std::to_string(max_) + " deferred offspring and challenged elites";
}

Budget SequentialAdaptiveExtraction::plan(const AlgorithmConfig& config, std::size_t) const {
  if (config.sampling_size < config.depth || config.sampling_size < config.samples) {
    std::ostringstream msg;
    msg << "budget cannot be met for algorithm '" << config.name << "': extraction 'adaptive_sequential' re-samples"
        << " a whole cell (algorithm.depth " << config.depth << " samples) or a first evaluation (algorithm.samples "
        << config.samples << ") within one generation, which exceeds sampling_size " << config.sampling_size
        << "; raise algorithm.sampling_size";
    throw BudgetError(msg.str());
  }
  Budget b{};
  b.sampling_size = config.sampling_size;
  b.samples_per_offspring = config.samples;
  b.max_extracts = max_;
  b.offspring = b.sampling_size / b.samples_per_offspring;
  return b;
}

// ---------- registration: each extraction's keys, reader and factory ----------

namespace {
// EME's and the uncertainty extraction's share: proportion x S, capped at max_extracts.
std::size_t extraction_share(const AlgorithmConfig& c) {
  const auto share =
      static_cast<std::uint64_t>(std::floor(c.extraction.proportion * static_cast<double>(c.sampling_size)));
  return static_cast<std::size_t>(std::min<std::uint64_t>(share, c.extraction.max_extracts));
}
// What the S - N samples a generation leaves after one first evaluation allow.
std::uint64_t room_after_one_offspring(const AlgorithmConfig& c) {
  return c.sampling_size > c.samples ? c.sampling_size - c.samples : 0;
}
void read_proportion(const ConfigReader& r, AlgorithmConfig& c) {
  c.extraction.proportion = r.real_in("proportion", c.extraction.proportion, 0.0, 1.0);
}
void read_max_extracts(const ConfigReader& r, AlgorithmConfig& c) {
  c.extraction.max_extracts = r.count("max_extracts", c.extraction.max_extracts, 0);
}
// EME's share keys, shared by every extraction that spends it.
void read_share(const ConfigReader& r, AlgorithmConfig& c) {
  read_proportion(r, c);
  read_max_extracts(r, c);
}

const RegisterModule<Extraction> kNone("none", without_keys<Extraction, NoExtraction>());
const RegisterModule<Extraction> kRandomExponential(
    "random_exponential", {{"proportion", "max_extracts"}, read_share, [](const AlgorithmConfig& c) {
                             return std::make_shared<RandomExponentialExtraction>(extraction_share(c));
                           }});
const RegisterModule<Extraction> kWaitingFirst(
    "waiting_first", {{"proportion", "max_extracts"}, read_share, [](const AlgorithmConfig& c) {
                        return std::make_shared<RandomExponentialExtraction>(extraction_share(c), true);
                      }});
const RegisterModule<Extraction> kUncertainty("uncertainty", {{"proportion", "max_extracts", "floor_weight"},
                                                              [](const ConfigReader& r, AlgorithmConfig& c) {
                                                                read_share(r, c);
                                                                c.extraction.floor_weight =
                                                                    r.real_in("floor_weight", c.extraction.floor_weight,
                                                                              1e-9, 1e9);
                                                              },
                                                              [](const AlgorithmConfig& c) {
                                                                return std::make_shared<UncertaintyExtraction>(
                                                                    extraction_share(c), c.extraction.floor_weight);
                                                              }});
const RegisterModule<Extraction> kWholeContainer("whole_container",
                                                 without_keys<Extraction, WholeContainerExtraction>());
// Adapt-ME's extracts always leave room for one offspring of N samples.
const RegisterModule<Extraction> kAdaptive("adaptive",
                                           {{"max_extracts"}, read_max_extracts, [](const AlgorithmConfig& c) {
                                              return std::make_shared<AdaptiveExtraction>(std::min<std::uint64_t>(
                                                  c.extraction.max_extracts, room_after_one_offspring(c)));
                                            }});
const RegisterModule<Extraction> kAdaptiveSequential(
    "adaptive_sequential", {{"emptied_slots_count_as_full", "resample_full_elites"},
                            [](const ConfigReader& r, AlgorithmConfig& c) {
                              c.extraction.emptied_slots_count_as_full =
                                  r.boolean("emptied_slots_count_as_full", c.extraction.emptied_slots_count_as_full);
                              c.extraction.resample_full_elites =
                                  r.boolean("resample_full_elites", c.extraction.resample_full_elites);
                            },
                            [](const AlgorithmConfig& c) {
                              return std::make_shared<SequentialAdaptiveExtraction>(room_after_one_offspring(c));
                            }});
}  // namespace

}  // namespace eqd
