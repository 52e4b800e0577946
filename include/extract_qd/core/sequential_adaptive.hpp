#pragma once
// Adapt-ME as the Extract-QD paper ran it: Justesen et al.'s sequential Adaptive-Sampling
// MAP-Elites, one decision after another, within each generation's budget of S samples.
//
// Each generation emits a batch of offspring from the container, then considers them one by one
// until the budget runs out. A candidate is evaluated once and compared with the last elite of its
// cell (the d-th member, d = depth):
//   - a cell with room takes it;
//   - a candidate no better than that elite is dropped, and every elite of the cell is re-sampled
//     once; elites that stay enter again by fitness, elites that prove to belong elsewhere drift:
//     each is considered in its new cell by the same rules before the candidate goes on;
//   - a better candidate enters only once it has at least as many samples as that elite; until
//     then it is sampled again, one sample at a time, and judged again after each.
// Decisions need results, so the engine asks for them in rounds (one job, or the d elites of a
// cell) and continues when they are in; it never looks at arrival order or at who evaluated
// what, so the archive does not depend on the number of workers. Work a generation's budget
// cannot finish carries over, unchanged, to the next generation. See docs/methods.md.
#include <cstdint>
#include <utility>
#include <memory>
#include <vector>

#include "extract_qd/core/grid.hpp"
#include "extract_qd/core/individual.hpp"

namespace eqd {

struct SequentialAdaptiveOptions {
  std::uint64_t first_samples = 1;  // N: samples of a candidate's first evaluation
  FitnessEstimator estimator = FitnessEstimator::kMean;
  // Departures of the authors' code from the paper, off by default (docs/methods.md):
  bool emptied_slots_count_as_full = false;
  bool resample_full_elites = true;
  std::size_t buffer_capacity = 500;  // full buffer = this many samples held (resample_full_elites)
};

// What the engine needs evaluated next: `samples` samples of `who` (owned by the engine).
struct SampleRequest {
  Individual* who = nullptr;
  std::uint32_t samples = 1;
  bool first_evaluation = false;  // a candidate's first evaluation (counted as offspring)
};

class SequentialAdaptiveSampling {
 public:
  SequentialAdaptiveSampling(SequentialAdaptiveOptions options, std::size_t cells);

  // Starts a generation of `budget` samples over `candidates` (fresh offspring, in order).
  void begin_generation(std::vector<std::unique_ptr<Individual>> candidates, std::uint64_t budget);
  // The next round's requests (their samples already accounted in the budget), or empty when the
  // generation is over. Call after begin_generation and after every completed round.
  std::vector<SampleRequest> next_round(GridContainer& container, Rng& rng);
  // Called once every request of the round has its samples added (a failed evaluation adds none).
  void round_done(GridContainer& container, Rng& rng);

  std::uint64_t spent() const { return spent_; }
  std::uint64_t first_evaluations() const { return first_evaluations_; }
  std::uint64_t resamples() const { return spent_ - first_evaluation_samples_; }
  // This generation's entries of candidates and drifted elites that filled an empty cell or
  // became its top (re-sampled elites going back into their own cell are not counted).
  std::uint64_t new_cells() const { return new_cells_; }
  std::uint64_t new_tops() const { return new_tops_; }
  // Candidates and drifted elites whose consideration continues next generation, bottom first.
  std::size_t carried() const { return stack_.size(); }
  std::size_t phantom_slots(std::size_t cell) const { return phantoms_.at(cell); }

  // Checkpoint state between generations: the carried work (phase code, individual), bottom of
  // the stack first, and the phantom slots per cell.
  std::vector<std::pair<std::uint8_t, const Individual*>> carried_work() const;
  const std::vector<std::size_t>& phantoms() const { return phantoms_; }
  // Restores what carried_work() and phantoms() returned; throws std::runtime_error on bad codes.
  void restore(std::vector<std::pair<std::uint8_t, std::unique_ptr<Individual>>> work,
               std::vector<std::size_t> phantoms);

 private:
  enum class Phase : std::uint8_t {
    kFirstEvaluation = 0,  // a fresh candidate, not evaluated yet
    kDecide = 1,           // judge against its cell with the samples it has
    kAwaitCell = 2,        // its cell's elites are being re-sampled
    kAfterCell = 3,        // drifted elites considered; judge once more, never re-sample again
    kAwaitSample = 4,      // one more sample of the candidate itself is being taken
  };
  struct Frame {
    std::unique_ptr<Individual> who;
    Phase phase;
    std::size_t cell = 0;  // kAwaitCell: the cell being re-sampled
  };

  // One step of the top frame; returns requests when it needs evaluations, or empty when the
  // frame finished (or changed phase) without needing any.
  bool step(GridContainer& container, Rng& rng, std::vector<SampleRequest>& requests);
  bool decide(Frame& frame, bool may_resample_cell, GridContainer& container, Rng& rng,
              std::vector<SampleRequest>& requests);
  void finish_cell(GridContainer& container, Rng& rng);
  void enter(std::unique_ptr<Individual> who, std::size_t cell, GridContainer& container, Rng& rng);
  bool fits(std::uint64_t samples) const { return spent_ + samples <= budget_; }
  void charge(std::uint64_t samples) { spent_ += samples; }

  SequentialAdaptiveOptions options_;
  std::vector<std::size_t> phantoms_;  // per cell: emptied slots that count as full (authors' code)
  std::vector<Frame> stack_;           // the candidate being considered and, above it, drifted elites
  std::vector<std::unique_ptr<Individual>> candidates_;
  std::size_t next_candidate_ = 0;
  std::uint64_t budget_ = 0;
  std::uint64_t spent_ = 0;
  std::uint64_t first_evaluations_ = 0;
  std::uint64_t first_evaluation_samples_ = 0;
  std::uint64_t new_cells_ = 0;
  std::uint64_t new_tops_ = 0;
  std::vector<std::unique_ptr<Individual>> cell_members_;  // kAwaitCell: taken out for re-sampling
  bool exhausted_ = false;
};

}  // namespace eqd
