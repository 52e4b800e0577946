#pragma once
// Depth orderings: how a cell ranks its members and whom it drops. "Reproducibility" is minus
// the descriptor spread (higher is more reproducible).
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "extract_qd/core/individual.hpp"
#include "extract_qd/core/random.hpp"

namespace eqd {

using Members = std::vector<std::unique_ptr<Individual>>;

inline double reproducibility(const Individual& who) { return -who.estimates.descriptor_spread; }

// Decides the order of a cell's depth and who is dropped when it overflows.
class DepthOrdering {
 public:
  virtual ~DepthOrdering() = default;
  virtual std::string name() const = 0;
  // True only for FitnessRankOrdering's rule (strictly fitter first, ties keep the earlier arrival,
  // nothing deferred): at depth 1 the container then meets each candidate with its cell's top
  // directly instead of grouping the batch by cell.
  virtual bool ranks_by_fitness_only() const { return false; }
  // `members` holds the cell's incumbents (already ordered, first `incumbents` entries)
  // followed by newcomers in arrival order. Reorder best first and truncate to `depth`. Members it
  // drops go to `dropped`, whole, if given (the generation loop reuses them for new offspring);
  // otherwise they are destroyed.
  void arrange(Members& members, std::size_t incumbents, std::size_t depth, Rng& rng,
               Members* dropped = nullptr) const {
    Members bin;
    rank(members, incumbents, depth, rng, dropped ? *dropped : bin);
  }
  // The same; orderings that hold newcomers back for more samples (Adapt-ME) move them to `deferred`.
  void arrange_or_defer(Members& members, std::size_t incumbents, std::size_t depth, Rng& rng, Members& deferred,
                        Members* dropped = nullptr) const {
    Members bin;
    rank_or_defer(members, incumbents, depth, rng, deferred, dropped ? *dropped : bin);
  }

 private:
  // What an ordering implements: `arrange` with the dropped members always handed over.
  virtual void rank(Members& members, std::size_t incumbents, std::size_t depth, Rng& rng, Members& dropped) const = 0;
  virtual void rank_or_defer(Members& members, std::size_t incumbents, std::size_t depth, Rng& rng,
                             Members& /*deferred*/, Members& dropped) const {
    rank(members, incumbents, depth, rng, dropped);
  }
};

// Highest fitness estimate first; ties keep the incumbent, so an equal newcomer never displaces an elite.
class FitnessRankOrdering final : public DepthOrdering {
 public:
  std::string name() const override { return "fitness"; }
  bool ranks_by_fitness_only() const override { return true; }

 private:
  void rank(Members& members, std::size_t incumbents, std::size_t depth, Rng& rng, Members& dropped) const override;
};

// Most reproducible (lowest descriptor spread) first; ties by fitness, then incumbent (ME-Reprod).
class ReproducibilityRankOrdering final : public DepthOrdering {
 public:
  std::string name() const override { return "reproducibility"; }

 private:
  void rank(Members& members, std::size_t incumbents, std::size_t depth, Rng& rng, Members& dropped) const override;
};

// Highest fitness_weight * fitness + reproducibility_weight * reproducibility first (ME/AS-Weighted).
class WeightedOrdering final : public DepthOrdering {
 public:
  WeightedOrdering(double fitness_weight, double reproducibility_weight);
  std::string name() const override { return "weighted"; }
  double score(const Individual& who) const;

 private:
  void rank(Members& members, std::size_t incumbents, std::size_t depth, Rng& rng, Members& dropped) const override;
  double fitness_weight_;
  double reproducibility_weight_;
};

// A newcomer takes the place of the first member it `replaces` (members below shift down, the
// last falls off a full cell); one that replaces nobody joins at the end if there is room.
class ReplacementOrdering : public DepthOrdering {
 public:
  virtual bool replaces(const Individual& newcomer, const Individual& member) const = 0;

 private:
  void rank(Members& members, std::size_t incumbents, std::size_t depth, Rng& rng, Members& dropped) const override;
};

// ME-Low-Spread: replace only when strictly better in both fitness and reproducibility.
class LowSpreadOrdering final : public ReplacementOrdering {
 public:
  std::string name() const override { return "low_spread"; }
  bool replaces(const Individual& newcomer, const Individual& member) const override;
};

// ME/AS-Delta: replace when fitness improves by at least delta_f; or fitness improves while
// reproducibility loses at most delta_r; or reproducibility improves by at least delta_r while
// fitness loses at most delta_f.
class DeltaOrdering final : public ReplacementOrdering {
 public:
  DeltaOrdering(double delta_fitness, double delta_reproducibility);
  std::string name() const override { return "delta"; }
  bool replaces(const Individual& newcomer, const Individual& member) const override;

 private:
  double delta_f_;
  double delta_r_;
};

// Deep-Grid (Flageat & Cully 2020): a newcomer always enters its cell, and the cell keeps its
// latest `depth` arrivals, ordered by fitness, so the top is the fittest of the latest arrivals.
// Arrival order is (birth generation, id): job ids grow with time. `random` instead overwrites a
// uniformly random slot of a full cell (the authors' earlier code, see docs/methods.md).
class SeniorityOrdering final : public DepthOrdering {
 public:
  enum class Replacement { kOldest, kRandom };
  explicit SeniorityOrdering(Replacement replacement = Replacement::kOldest) : replacement_(replacement) {}
  std::string name() const override { return "seniority"; }

 private:
  void rank(Members& members, std::size_t incumbents, std::size_t depth, Rng& rng, Members& dropped) const override;

  Replacement replacement_;
};

// Non-dominated sorting on (fitness, reproducibility): lower Pareto rank first, fitness within a rank.
class ParetoRankOrdering final : public DepthOrdering {
 public:
  std::string name() const override { return "pareto_rank"; }

 private:
  void rank(Members& members, std::size_t incumbents, std::size_t depth, Rng& rng, Members& dropped) const override;
};

// MOME-X: each cell keeps only its Pareto front of (fitness, reproducibility), at most `depth`
// members (the least crowded are kept), ordered by fitness so the top is the fittest trade-off.
class ParetoFrontOrdering final : public DepthOrdering {
 public:
  std::string name() const override { return "pareto_front"; }

 private:
  void rank(Members& members, std::size_t incumbents, std::size_t depth, Rng& rng, Members& dropped) const override;
};

// Adapt-ME in the parallel form of the Extract-QD appendix, with the paper's rules (section on
// adaptive-sampling approaches): each newcomer is judged against the last elite of its cell (the
// d-th member). A cell with room takes it; a newcomer no better than that elite is dropped and
// every elite of the cell is marked challenged (the adaptive extraction re-samples each once); a
// better newcomer enters only with at least as many samples as that elite, else it waits in the
// container's buffer and gets one more sample per generation. Elites back from their re-sampling
// (`returning_elite`) re-enter as residents first, so the batch's newcomers meet them too.
class AdaptiveSamplingOrdering final : public DepthOrdering {
 public:
  std::string name() const override { return "adaptive"; }

 private:
  void rank(Members& members, std::size_t incumbents, std::size_t depth, Rng& rng, Members& dropped) const override;
  void rank_or_defer(Members& members, std::size_t incumbents, std::size_t depth, Rng& rng, Members& deferred,
                     Members& dropped) const override;
};

// Fitness rank with a sample gate (beyond the paper; docs/methods.md "Beyond EME"): a newcomer
// is placed by fitness, but never above a member that holds more samples than it does, counting at
// most `gate` samples each; so a lucky newcomer on one or two samples waits below a well-sampled
// elite until re-sampling (the extraction) gives it as many. Ties keep the incumbent.
class SampleGatedOrdering final : public DepthOrdering {
 public:
  // descriptor_noise_only: gate only newcomers whose descriptor samples differ (spread > 0).
  explicit SampleGatedOrdering(std::uint64_t gate, bool descriptor_noise_only = false);
  std::string name() const override { return "sample_gated"; }
  std::uint64_t gate() const { return gate_; }

 private:
  void rank(Members& members, std::size_t incumbents, std::size_t depth, Rng& rng, Members& dropped) const override;
  std::uint64_t gate_;
  bool descriptor_noise_only_;
};

// Pareto ranks (0 = non-dominated) of (fitness, reproducibility), maximising both.
std::vector<std::size_t> pareto_ranks(const std::vector<const Individual*>& who);
// Crowding distance of each member of one front in (fitness, reproducibility); extremes get +inf.
std::vector<double> crowding_distances(const std::vector<const Individual*>& front);

}  // namespace eqd
