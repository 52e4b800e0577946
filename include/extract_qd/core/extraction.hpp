#pragma once
#include <cstdint>
#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

#include "extract_qd/core/config.hpp"

#include "extract_qd/core/grid.hpp"
#include "extract_qd/core/random.hpp"

namespace eqd {

// Per-generation evaluation split, fixed at start.
struct Budget {
  std::uint64_t sampling_size;
  std::uint64_t samples_per_offspring;
  std::uint64_t max_extracts;
  std::uint64_t offspring;  // per generation
};

// A configuration whose extraction leaves no room for one offspring within the sampling size (the
// paper's blank entries, e.g. AS on 1024 cells at S = 1024). eqd_run exits with its own code, 3.
class BudgetError : public std::invalid_argument {
 public:
  using std::invalid_argument::invalid_argument;
};

// Chooses elites to leave the container for one more sample each.
class Extraction {
 public:
  virtual ~Extraction() = default;
  virtual std::string name() const = 0;
  // Upper bound of extracts per generation from a container of `capacity` slots: the budget's.
  virtual std::size_t max_extracts_in(std::size_t capacity) const = 0;
  std::size_t max_extracts(const GridContainer& container) const { return max_extracts_in(container.capacity()); }
  // The generation's split of S (config.sampling_size) between extracts of one sample and offspring
  // of N samples; throws BudgetError naming the numbers when not even one offspring fits.
  virtual Budget plan(const AlgorithmConfig& config, std::size_t capacity) const;
  virtual std::vector<std::unique_ptr<Individual>> extract(GridContainer& container, Rng& rng) const = 0;
  // Variable extraction (Adapt-ME): offspring fill what the extracts leave of the budget, so the
  // algorithm asks how many will be extracted before it breeds.
  virtual bool fills_budget() const { return false; }
  virtual std::size_t planned_extracts(const GridContainer& container) const { return max_extracts(container); }

 protected:
  // What the extracts are, for plan()'s error ("the whole container (2048 slots = ...)").
  virtual std::string describe_extracts(const AlgorithmConfig& config, std::size_t capacity) const;
};

class NoExtraction final : public Extraction {
 public:
  std::string name() const override { return "none"; }
  std::size_t max_extracts_in(std::size_t) const override { return 0; }
  std::vector<std::unique_ptr<Individual>> extract(GridContainer&, Rng&) const override { return {}; }

 protected:
  std::string describe_extracts(const AlgorithmConfig&, std::size_t) const override { return "no extraction"; }
};

// EME: `count` elites drawn without replacement over all slots, weight exp(-depth rank).
// With `waiting_first` (extraction `waiting_first`, beyond the paper, docs/methods.md): members
// ranked below a member they are fitter than (held back by a sample gate, e.g. `sample_gated`)
// are taken first, in random order, and the rest of the count is drawn as EME's. Where no member
// waits (any fitness-ordered cell) it draws exactly what EME draws.
class RandomExponentialExtraction final : public Extraction {
 public:
  explicit RandomExponentialExtraction(std::size_t count, bool waiting_first = false);
  std::string name() const override { return waiting_first_ ? "waiting_first" : "random_exponential"; }
  std::size_t max_extracts_in(std::size_t capacity) const override;
  std::vector<std::unique_ptr<Individual>> extract(GridContainer& container, Rng& rng) const override;
  std::size_t count() const { return count_; }
  bool waiting_first() const { return waiting_first_; }

 protected:
  std::string describe_extracts(const AlgorithmConfig& config, std::size_t capacity) const override;

 private:
  std::size_t count_;
  bool waiting_first_;
};

// Whether rank `rank` of `cell` is fitter (by its estimate) than some member ranked above it.
bool waits_below_a_less_fit_member(const std::vector<std::unique_ptr<Individual>>& cell, std::size_t rank);

// Beyond EME (docs/methods.md): `count` elites drawn without replacement over all slots with
// weight floor + (P(misplaced) + P(mis-ranked)) / sqrt(n). P(misplaced) is the probability that the
// true mean descriptor lies outside the elite's cell, from the standard error of its mean
// descriptor; P(mis-ranked) is the probability that a deeper member is truly fitter than the top
// (for the top: the largest such probability in its cell; for a deeper member: its own), from
// the standard errors of the mean fitnesses. Variances shrink each individual's own estimate
// towards the archive's pooled one (an individual with one sample has only the pooled one); n is
// the individual's samples, so a border elite that stays uncertain is not re-sampled forever.
class UncertaintyExtraction final : public Extraction {
 public:
  UncertaintyExtraction(std::size_t count, double floor_weight);
  std::string name() const override { return "uncertainty"; }
  std::size_t max_extracts_in(std::size_t capacity) const override;
  std::vector<std::unique_ptr<Individual>> extract(GridContainer& container, Rng& rng) const override;
  // The weight of every slot, by cell then rank (what extract() draws with).
  std::vector<std::vector<double>> weights(const GridContainer& container) const;
  std::size_t count() const { return count_; }

 protected:
  std::string describe_extracts(const AlgorithmConfig& config, std::size_t capacity) const override;

 private:
  std::size_t count_;
  double floor_;
};

// Archive-Sampling: the whole container, every generation.
class WholeContainerExtraction final : public Extraction {
 public:
  std::string name() const override { return "whole_container"; }
  std::size_t max_extracts_in(std::size_t capacity) const override { return capacity; }
  std::vector<std::unique_ptr<Individual>> extract(GridContainer& container, Rng& rng) const override;

 protected:
  std::string describe_extracts(const AlgorithmConfig& config, std::size_t capacity) const override;
};

// Adapt-ME in parallel form: deferred newcomers (the container's buffer, oldest first) and
// challenged elites get one more sample each, at most `max_extracts` per generation; the
// offspring count varies so the generation never exceeds the sampling size.
class AdaptiveExtraction final : public Extraction {
 public:
  explicit AdaptiveExtraction(std::size_t max_extracts);
  std::string name() const override { return "adaptive"; }
  std::size_t max_extracts_in(std::size_t) const override { return max_; }
  std::vector<std::unique_ptr<Individual>> extract(GridContainer& container, Rng& rng) const override;
  bool fills_budget() const override { return true; }
  std::size_t planned_extracts(const GridContainer& container) const override;

 protected:
  std::string describe_extracts(const AlgorithmConfig& config, std::size_t capacity) const override;

 private:
  std::size_t max_;
};

// The sequential Adapt-ME's elites are re-sampled inside its rounds as its rules decide
// (sequential_adaptive.hpp), never at the start of a generation, so this extracts nothing itself;
// it names the module and bounds its re-samples at S - N for the budget.
class SequentialAdaptiveExtraction final : public Extraction {
 public:
  explicit SequentialAdaptiveExtraction(std::size_t max_resamples) : max_(max_resamples) {}
  std::string name() const override { return "adaptive_sequential"; }
  std::size_t max_extracts_in(std::size_t) const override { return max_; }
  std::vector<std::unique_ptr<Individual>> extract(GridContainer&, Rng&) const override { return {}; }
  // Every sample but one first evaluation may go to re-sampling, and all offspring are emitted
  // (the rounds decide how many are considered); a generation must be able to re-sample a whole
  // cell, or carried work could never move on.
  Budget plan(const AlgorithmConfig& config, std::size_t capacity) const override;

 private:
  std::size_t max_;
};

}  // namespace eqd
