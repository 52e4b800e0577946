// Depth orderings.
#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>

#include "extract_qd/core/depth_ordering.hpp"
#include "extract_qd/core/config_yaml.hpp"
#include "extract_qd/core/module_registry.hpp"

namespace eqd {

namespace {

// Stable insertion of each newcomer behind every member it does not beat: a stable sort that
// favours incumbents (and earlier newcomers) on ties, without a temporary buffer.
template <typename Better>
void insert_newcomers(Members& members, std::size_t incumbents, Better better) {
  for (std::size_t i = std::min(incumbents, members.size()); i < members.size(); ++i) {
    const auto begin = members.begin();
    const auto place = std::upper_bound(begin, begin + static_cast<long>(i), members[i],
                                        [&](const auto& x, const auto& m) { return better(*x, *m); });
    std::rotate(place, begin + static_cast<long>(i), begin + static_cast<long>(i) + 1);
  }
}

bool fitter(const Individual& a, const Individual& b) { return a.estimates.fitness > b.estimates.fitness; }

// Everyone past `depth` leaves, whole, for the caller to reuse.
void truncate(Members& members, std::size_t depth, Members& dropped) {
  if (members.size() <= depth) return;
  for (std::size_t i = depth; i < members.size(); ++i) dropped.push_back(std::move(members[i]));
  members.resize(depth);
}

bool dominates(const Individual& a, const Individual& b) {
  const double fa = a.estimates.fitness, fb = b.estimates.fitness;
  const double ra = reproducibility(a), rb = reproducibility(b);
  return fa >= fb && ra >= rb && (fa > fb || ra > rb);
}

}  // namespace

void FitnessRankOrdering::rank(Members& members, std::size_t incumbents, std::size_t depth, Rng&,
                               Members& dropped) const {
  insert_newcomers(members, incumbents, fitter);
  truncate(members, depth, dropped);
}

void ReproducibilityRankOrdering::rank(Members& members, std::size_t, std::size_t depth, Rng&, Members& dropped) const {
  std::stable_sort(members.begin(), members.end(), [](const auto& a, const auto& b) {
    if (reproducibility(*a) != reproducibility(*b)) return reproducibility(*a) > reproducibility(*b);
    return a->estimates.fitness > b->estimates.fitness;
  });
  truncate(members, depth, dropped);
}

WeightedOrdering::WeightedOrdering(double fitness_weight, double reproducibility_weight)
    : fitness_weight_(fitness_weight), reproducibility_weight_(reproducibility_weight) {
  if (!std::isfinite(fitness_weight_) || !std::isfinite(reproducibility_weight_))
    throw std::invalid_argument(
        "config keys 'algorithm.depth_ordering.fitness_weight' and 'reproducibility_weight' must be finite");
}

double WeightedOrdering::score(const Individual& who) const {
  return fitness_weight_ * who.estimates.fitness + reproducibility_weight_ * reproducibility(who);
}

void WeightedOrdering::rank(Members& members, std::size_t, std::size_t depth, Rng&, Members& dropped) const {
  std::stable_sort(members.begin(), members.end(),
                   [this](const auto& a, const auto& b) { return score(*a) > score(*b); });
  truncate(members, depth, dropped);
}

void ReplacementOrdering::rank(Members& members, std::size_t incumbents, std::size_t depth, Rng&,
                               Members& dropped) const {
  Members cell;
  cell.reserve(members.size());
  for (std::size_t i = 0; i < std::min(incumbents, members.size()); ++i) cell.push_back(std::move(members[i]));
  for (std::size_t i = incumbents; i < members.size(); ++i) {
    auto& newcomer = members[i];
    std::size_t place = cell.size();
    for (std::size_t k = 0; k < cell.size(); ++k) {
      if (replaces(*newcomer, *cell[k])) {
        place = k;
        break;
      }
    }
    if (place == cell.size() && cell.size() >= depth) {  // replaces nobody, no room: rejected
      dropped.push_back(std::move(newcomer));
      continue;
    }
    cell.insert(cell.begin() + static_cast<long>(place), std::move(newcomer));
    truncate(cell, depth, dropped);
  }
  members = std::move(cell);
}

bool LowSpreadOrdering::replaces(const Individual& n, const Individual& m) const {
  return n.estimates.fitness > m.estimates.fitness && reproducibility(n) > reproducibility(m);
}

DeltaOrdering::DeltaOrdering(double delta_fitness, double delta_reproducibility)
    : delta_f_(delta_fitness), delta_r_(delta_reproducibility) {
  if (!(delta_f_ >= 0.0) || !(delta_r_ >= 0.0) || !std::isfinite(delta_f_) || !std::isfinite(delta_r_))
    throw std::invalid_argument(
        "config keys 'algorithm.depth_ordering.delta_fitness' and 'delta_reproducibility' must be finite and >= 0");
}

bool DeltaOrdering::replaces(const Individual& n, const Individual& m) const {
  const double df = n.estimates.fitness - m.estimates.fitness;
  const double dr = reproducibility(n) - reproducibility(m);
  return (df >= delta_f_ && df > 0.0) || (df > 0.0 && dr >= -delta_r_) ||
         (dr >= delta_r_ && dr > 0.0 && df >= -delta_f_);
}

void SeniorityOrdering::rank(Members& members, std::size_t incumbents, std::size_t depth, Rng& rng,
                             Members& dropped) const {
  if (replacement_ == Replacement::kOldest) {
    // Newest first, then keep `depth`: the oldest arrivals leave.
    std::stable_sort(members.begin(), members.end(), [](const auto& a, const auto& b) {
      if (a->birth_generation != b->birth_generation) return a->birth_generation > b->birth_generation;
      return a->id > b->id;
    });
    truncate(members, depth, dropped);
  } else {
    Members cell;
    cell.reserve(depth);
    for (std::size_t i = 0; i < std::min(incumbents, members.size()); ++i) cell.push_back(std::move(members[i]));
    for (std::size_t i = incumbents; i < members.size(); ++i) {
      if (cell.size() < depth) {
        cell.push_back(std::move(members[i]));
      } else {
        std::uniform_int_distribution<std::size_t> slot(0, cell.size() - 1);
        std::unique_ptr<Individual>& replaced = cell[slot(rng)];
        dropped.push_back(std::move(replaced));
        replaced = std::move(members[i]);
      }
    }
    members = std::move(cell);
  }
  std::stable_sort(members.begin(), members.end(), [](const auto& a, const auto& b) { return fitter(*a, *b); });
}

SampleGatedOrdering::SampleGatedOrdering(std::uint64_t gate, bool descriptor_noise_only)
    : gate_(gate), descriptor_noise_only_(descriptor_noise_only) {
  if (gate_ < 1) throw std::invalid_argument("config key 'algorithm.depth_ordering.gate' must be at least 1");
}

void SampleGatedOrdering::rank(Members& members, std::size_t incumbents, std::size_t depth, Rng&,
                               Members& dropped) const {
  const auto counted = [this](const Individual& who) {
    return std::min<std::uint64_t>(who.samples.total_received(), gate_);
  };
  for (std::size_t i = std::min(incumbents, members.size()); i < members.size(); ++i) {
    const Individual& newcomer = *members[i];
    // Nobody below it may hold more (gated) samples; among the places left, fitness decides. A
    // newcomer whose samples agree exactly on the descriptor cannot be misplaced: not gated.
    std::size_t lowest = 0;
    const bool uncertain_place = !descriptor_noise_only_ || newcomer.estimates.descriptor_spread > 0.0;
    for (std::size_t k = 0; k < i && uncertain_place; ++k)
      if (counted(*members[k]) > counted(newcomer)) lowest = k + 1;
    std::size_t place = i;
    for (std::size_t k = lowest; k < i; ++k) {
      if (fitter(newcomer, *members[k])) {
        place = k;
        break;
      }
    }
    const auto begin = members.begin();
    std::rotate(begin + static_cast<long>(place), begin + static_cast<long>(i), begin + static_cast<long>(i) + 1);
  }
  truncate(members, depth, dropped);
}

std::vector<std::size_t> pareto_ranks(const std::vector<const Individual*>& who) {
  const std::size_t n = who.size();
  std::vector<std::size_t> rank(n, 0);
  std::vector<std::size_t> dominated_by(n, 0);
  std::vector<std::vector<std::size_t>> dominating(n);
  for (std::size_t i = 0; i < n; ++i)
    for (std::size_t j = 0; j < n; ++j)
      if (i != j && dominates(*who[i], *who[j])) {
        dominating[i].push_back(j);
        ++dominated_by[j];
      }
  std::vector<std::size_t> front;
  for (std::size_t i = 0; i < n; ++i)
    if (dominated_by[i] == 0) front.push_back(i);
  for (std::size_t level = 0; !front.empty(); ++level) {
    std::vector<std::size_t> next;
    for (std::size_t i : front) {
      rank[i] = level;
      for (std::size_t j : dominating[i])
        if (--dominated_by[j] == 0) next.push_back(j);
    }
    front.swap(next);
  }
  return rank;
}

std::vector<double> crowding_distances(const std::vector<const Individual*>& front) {
  const std::size_t n = front.size();
  std::vector<double> distance(n, 0.0);
  if (n <= 2) return std::vector<double>(n, std::numeric_limits<double>::infinity());
  for (int objective = 0; objective < 2; ++objective) {
    auto value = [&](std::size_t i) {
      return objective == 0 ? front[i]->estimates.fitness : reproducibility(*front[i]);
    };
    std::vector<std::size_t> order(n);
    for (std::size_t i = 0; i < n; ++i) order[i] = i;
    std::stable_sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) { return value(a) < value(b); });
    const double span = value(order.back()) - value(order.front());
    distance[order.front()] = distance[order.back()] = std::numeric_limits<double>::infinity();
    if (span <= 0.0) continue;
    for (std::size_t k = 1; k + 1 < n; ++k) distance[order[k]] += (value(order[k + 1]) - value(order[k - 1])) / span;
  }
  return distance;
}

void ParetoRankOrdering::rank(Members& members, std::size_t, std::size_t depth, Rng&, Members& dropped) const {
  std::vector<const Individual*> who;
  for (const auto& m : members) who.push_back(m.get());
  const std::vector<std::size_t> rank = pareto_ranks(who);
  std::vector<std::size_t> order(members.size());
  for (std::size_t i = 0; i < order.size(); ++i) order[i] = i;
  std::stable_sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) {
    if (rank[a] != rank[b]) return rank[a] < rank[b];
    return fitter(*members[a], *members[b]);
  });
  Members sorted;
  sorted.reserve(members.size());
  for (std::size_t i : order) sorted.push_back(std::move(members[i]));
  members = std::move(sorted);
  truncate(members, depth, dropped);
}

void ParetoFrontOrdering::rank(Members& members, std::size_t, std::size_t depth, Rng&, Members& dropped) const {
  std::vector<const Individual*> who;
  for (const auto& m : members) who.push_back(m.get());
  const std::vector<std::size_t> rank = pareto_ranks(who);
  Members front;
  for (std::size_t i = 0; i < members.size(); ++i) (rank[i] == 0 ? front : dropped).push_back(std::move(members[i]));
  // Too many trade-offs: drop the most crowded one at a time (recomputing distances).
  while (front.size() > depth) {
    std::vector<const Individual*> f;
    for (const auto& m : front) f.push_back(m.get());
    const std::vector<double> d = crowding_distances(f);
    const auto worst = std::min_element(d.begin(), d.end()) - d.begin();
    dropped.push_back(std::move(front[static_cast<std::size_t>(worst)]));
    front.erase(front.begin() + worst);
  }
  std::stable_sort(front.begin(), front.end(), [](const auto& a, const auto& b) { return fitter(*a, *b); });
  members = std::move(front);
}

void AdaptiveSamplingOrdering::rank(Members& members, std::size_t incumbents, std::size_t depth, Rng&,
                                    Members& dropped) const {
  insert_newcomers(members, incumbents, fitter);
  truncate(members, depth, dropped);
}

void AdaptiveSamplingOrdering::rank_or_defer(Members& members, std::size_t incumbents, std::size_t depth, Rng& rng,
                                             Members& deferred, Members& dropped) const {
  Members kept;
  kept.reserve(members.size());
  const std::size_t ordered = std::min(incumbents, members.size());
  for (std::size_t i = 0; i < ordered; ++i) kept.push_back(std::move(members[i]));
  // Elites back from their re-sampling are residents, never challengers; the newcomers of the
  // same batch are judged against them too.
  for (std::size_t i = ordered; i < members.size(); ++i) {
    if (!members[i]->returning_elite) continue;
    members[i]->returning_elite = false;
    kept.push_back(std::move(members[i]));
  }
  insert_newcomers(kept, ordered, fitter);
  truncate(kept, depth, dropped);
  // Newcomers in arrival order, each against the cell as the earlier ones left it.
  for (std::size_t i = ordered; i < members.size(); ++i) {
    if (!members[i]) continue;  // a resident moved above
    Individual& newcomer = *members[i];
    if (kept.size() < depth) {
      newcomer.required_samples = 0;
      kept.push_back(std::move(members[i]));
      insert_newcomers(kept, kept.size() - 1, fitter);
      continue;
    }
    const Individual& last = *kept.back();
    if (!(newcomer.estimates.fitness > last.estimates.fitness)) {
      // Less performing than every elite of the cell: it is dropped, and they are re-sampled.
      for (auto& m : kept) m->challenged = true;
      dropped.push_back(std::move(members[i]));
      continue;
    }
    if (newcomer.samples.total_received() >= last.samples.total_received()) {
      newcomer.required_samples = 0;
      kept.push_back(std::move(members[i]));
      insert_newcomers(kept, kept.size() - 1, fitter);
      truncate(kept, depth, dropped);
      continue;
    }
    // Better on fewer samples: it waits in the buffer for more.
    newcomer.required_samples = last.samples.total_received();
    deferred.push_back(std::move(members[i]));
  }
  (void)rng;
  members = std::move(kept);
}

// ---------- registration: each ordering's keys, reader and factory ----------

namespace {
const RegisterModule<DepthOrdering> kFitness("fitness", without_keys<DepthOrdering, FitnessRankOrdering>());
const RegisterModule<DepthOrdering> kReproducibility("reproducibility",
                                                     without_keys<DepthOrdering, ReproducibilityRankOrdering>());
const RegisterModule<DepthOrdering> kLowSpread("low_spread", without_keys<DepthOrdering, LowSpreadOrdering>());
const RegisterModule<DepthOrdering> kParetoRank("pareto_rank", without_keys<DepthOrdering, ParetoRankOrdering>());
const RegisterModule<DepthOrdering> kParetoFront("pareto_front", without_keys<DepthOrdering, ParetoFrontOrdering>());
const RegisterModule<DepthOrdering> kAdaptive("adaptive", without_keys<DepthOrdering, AdaptiveSamplingOrdering>());
const RegisterModule<DepthOrdering> kWeighted("weighted",
                                              {{"fitness_weight", "reproducibility_weight"},
                                               [](const ConfigReader& r, AlgorithmConfig& c) {
                                                 c.ordering.fitness_weight =
                                                     r.real("fitness_weight", c.ordering.fitness_weight);
                                                 c.ordering.reproducibility_weight = r.real(
                                                     "reproducibility_weight", c.ordering.reproducibility_weight);
                                               },
                                               [](const AlgorithmConfig& c) {
                                                 return std::make_shared<WeightedOrdering>(
                                                     c.ordering.fitness_weight, c.ordering.reproducibility_weight);
                                               }});
const RegisterModule<DepthOrdering> kDelta(
    "delta", {{"delta_fitness", "delta_reproducibility"},
              [](const ConfigReader& r, AlgorithmConfig& c) {
                c.ordering.delta_fitness = r.real_in("delta_fitness", c.ordering.delta_fitness, 0.0, 1e12);
                c.ordering.delta_reproducibility =
                    r.real_in("delta_reproducibility", c.ordering.delta_reproducibility, 0.0, 1e12);
              },
              [](const AlgorithmConfig& c) {
                return std::make_shared<DeltaOrdering>(c.ordering.delta_fitness, c.ordering.delta_reproducibility);
              }});
// Deep-Grid keeps a cell's latest arrivals (Flageat & Cully 2020; the authors' container).
const RegisterModule<DepthOrdering> kSeniority("seniority", {{"replacement"},
                                                             [](const ConfigReader& r, AlgorithmConfig& c) {
                                                               c.ordering.seniority_replacement = r.choice(
                                                                   "replacement", c.ordering.seniority_replacement,
                                                                   {"oldest", "random"});
                                                             },
                                                             [](const AlgorithmConfig& c) {
                                                               return std::make_shared<SeniorityOrdering>(
                                                                   c.ordering.seniority_replacement == "random"
                                                                       ? SeniorityOrdering::Replacement::kRandom
                                                                       : SeniorityOrdering::Replacement::kOldest);
                                                             }});
const RegisterModule<DepthOrdering> kSampleGated("sample_gated",
                                                 {{"gate", "descriptor_noise_only"},
                                                  [](const ConfigReader& r, AlgorithmConfig& c) {
                                                    c.ordering.gate = r.count("gate", c.ordering.gate, 1);
                                                    c.ordering.gate_descriptor_noise_only = r.boolean(
                                                        "descriptor_noise_only", c.ordering.gate_descriptor_noise_only);
                                                  },
                                                  [](const AlgorithmConfig& c) {
                                                    return std::make_shared<SampleGatedOrdering>(
                                                        c.ordering.gate, c.ordering.gate_descriptor_noise_only);
                                                  }});
}  // namespace

}  // namespace eqd
