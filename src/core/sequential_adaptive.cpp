#include "extract_qd/core/sequential_adaptive.hpp"

#include <limits>
#include <stdexcept>
#include <string>

namespace eqd {

SequentialAdaptiveSampling::SequentialAdaptiveSampling(SequentialAdaptiveOptions options, std::size_t cells)
    : options_(options), phantoms_(cells, 0) {
  if (options_.first_samples < 1) throw std::invalid_argument("sequential Adapt-ME needs at least one first sample");
}

void SequentialAdaptiveSampling::begin_generation(std::vector<std::unique_ptr<Individual>> candidates,
                                                  std::uint64_t budget) {
  candidates_ = std::move(candidates);
  next_candidate_ = 0;
  budget_ = budget;
  spent_ = 0;
  first_evaluations_ = 0;
  first_evaluation_samples_ = 0;
  new_cells_ = 0;
  new_tops_ = 0;
  exhausted_ = false;
  // Carried frames resume where they stopped; none waits for results between generations.
  for (const Frame& f : stack_)
    if (f.phase == Phase::kAwaitCell || f.phase == Phase::kAwaitSample || f.phase == Phase::kFirstEvaluation)
      throw std::logic_error("sequential Adapt-ME: a carried frame is waiting for results");
}

std::vector<SampleRequest> SequentialAdaptiveSampling::next_round(GridContainer& container, Rng& rng) {
  std::vector<SampleRequest> requests;
  while (!exhausted_) {
    if (stack_.empty()) {
      if (next_candidate_ >= candidates_.size()) {
        exhausted_ = true;
        break;
      }
      stack_.push_back(Frame{std::move(candidates_[next_candidate_++]), Phase::kFirstEvaluation, 0});
    }
    if (step(container, rng, requests)) return requests;
  }
  candidates_.clear();  // offspring the budget never reached are dropped, as in the authors' code
  return requests;
}

bool SequentialAdaptiveSampling::step(GridContainer& container, Rng& rng, std::vector<SampleRequest>& requests) {
  Frame& frame = stack_.back();
  switch (frame.phase) {
    case Phase::kFirstEvaluation: {
      if (!fits(options_.first_samples)) {
        stack_.pop_back();  // never evaluated: like an offspring the budget did not reach
        exhausted_ = true;
        return false;
      }
      charge(options_.first_samples);
      ++first_evaluations_;
      first_evaluation_samples_ += options_.first_samples;
      requests.push_back({frame.who.get(), static_cast<std::uint32_t>(options_.first_samples), true});
      frame.phase = Phase::kDecide;
      return true;
    }
    case Phase::kDecide: return decide(frame, true, container, rng, requests);
    case Phase::kAfterCell: return decide(frame, false, container, rng, requests);
    case Phase::kAwaitCell:
    case Phase::kAwaitSample: break;
  }
  throw std::logic_error("sequential Adapt-ME: stepped a frame that waits for results");
}

bool SequentialAdaptiveSampling::decide(Frame& frame, bool may_resample_cell, GridContainer& container, Rng& rng,
                                        std::vector<SampleRequest>& requests) {
  Individual& x = *frame.who;
  if (x.samples.size() == 0) {  // its first evaluation failed: dropped like a failed offspring
    stack_.pop_back();
    return false;
  }
  const std::size_t c = container.geometry().cell_of(x.estimates.descriptor);
  const auto& cell = container.cells()[c];
  const std::size_t depth = container.depth();
  if (cell.size() + phantoms_[c] < depth) {
    enter(std::move(frame.who), c, container, rng);
    stack_.pop_back();
    return false;
  }
  // The last elite of the cell; an emptied slot of the authors' code reads as a full buffer of -inf.
  const bool phantom = phantoms_[c] > 0;
  const double last_fitness = phantom ? -std::numeric_limits<double>::infinity() : cell.back()->estimates.fitness;
  const std::uint64_t last_samples = phantom ? options_.buffer_capacity : cell.back()->samples.total_received();
  if (!(x.estimates.fitness > last_fitness)) {
    const bool last_full = !phantom && cell.back()->samples.size() >= options_.buffer_capacity;
    if (may_resample_cell && !phantom && (options_.resample_full_elites || !last_full)) {
      if (!fits(cell.size())) {
        exhausted_ = true;  // the frame carries over and re-samples the cell next generation
        return false;
      }
      charge(cell.size());
      cell_members_.clear();
      while (!container.cells()[c].empty()) cell_members_.push_back(container.take(c, 0));
      for (const auto& m : cell_members_) requests.push_back({m.get(), 1, false});
      frame.phase = Phase::kAwaitCell;
      frame.cell = c;
      return true;
    }
    stack_.pop_back();  // less performing than the cell's last elite: dropped
    return false;
  }
  if (x.samples.total_received() >= last_samples) {
    enter(std::move(frame.who), c, container, rng);
    stack_.pop_back();
    return false;
  }
  if (!fits(1)) {
    exhausted_ = true;
    return false;
  }
  charge(1);
  requests.push_back({&x, 1, false});
  frame.phase = Phase::kAwaitSample;
  return true;
}

void SequentialAdaptiveSampling::round_done(GridContainer& container, Rng& rng) {
  if (stack_.empty()) return;
  Frame& frame = stack_.back();
  if (frame.phase == Phase::kAwaitSample) {
    frame.phase = Phase::kDecide;
  } else if (frame.phase == Phase::kAwaitCell) {
    finish_cell(container, rng);
  }
}

void SequentialAdaptiveSampling::finish_cell(GridContainer& container, Rng& rng) {
  const std::size_t c = stack_.back().cell;
  stack_.back().phase = Phase::kAfterCell;
  std::vector<std::unique_ptr<Individual>> stay;
  std::vector<std::unique_ptr<Individual>> drifted;
  for (auto& m : cell_members_) {
    if (container.geometry().cell_of(m->estimates.descriptor) == c)
      stay.push_back(std::move(m));
    else
      drifted.push_back(std::move(m));
  }
  cell_members_.clear();
  if (options_.emptied_slots_count_as_full) phantoms_[c] = container.depth() - stay.size();
  if (!stay.empty()) container.insert(std::move(stay), rng);
  // Drifted elites are considered in rank order, each before the one below it and before the
  // candidate that triggered the re-sampling.
  for (auto it = drifted.rbegin(); it != drifted.rend(); ++it)
    stack_.push_back(Frame{std::move(*it), Phase::kDecide, 0});
}

void SequentialAdaptiveSampling::enter(std::unique_ptr<Individual> who, std::size_t cell, GridContainer& container,
                                       Rng& rng) {
  if (phantoms_[cell] > 0 && container.cells()[cell].size() + phantoms_[cell] >= container.depth())
    --phantoms_[cell];  // the newcomer takes an emptied slot (the authors' top-k puts -inf last)
  std::vector<std::unique_ptr<Individual>> one;
  one.push_back(std::move(who));
  const InsertStatus status = container.insert(std::move(one), rng).status.front();
  new_cells_ += status == InsertStatus::kNewCell ? 1 : 0;
  new_tops_ += status == InsertStatus::kNewTop ? 1 : 0;
}

std::vector<std::pair<std::uint8_t, const Individual*>> SequentialAdaptiveSampling::carried_work() const {
  std::vector<std::pair<std::uint8_t, const Individual*>> out;
  for (const Frame& f : stack_) out.emplace_back(static_cast<std::uint8_t>(f.phase), f.who.get());
  return out;
}

void SequentialAdaptiveSampling::restore(std::vector<std::pair<std::uint8_t, std::unique_ptr<Individual>>> work,
                                         std::vector<std::size_t> phantoms) {
  if (!stack_.empty()) throw std::logic_error("sequential Adapt-ME: restore into a running engine");
  if (phantoms.size() != phantoms_.size())
    throw std::runtime_error("checkpoint is damaged (phantom slots for " + std::to_string(phantoms.size()) +
                             " cells, the grid has " + std::to_string(phantoms_.size()) + ")");
  for (auto& [code, who] : work) {
    const auto phase = static_cast<Phase>(code);
    if (phase != Phase::kDecide && phase != Phase::kAfterCell)
      throw std::runtime_error("checkpoint is damaged (carried Adapt-ME work in phase " + std::to_string(code) + ")");
    if (!who) throw std::runtime_error("checkpoint is damaged (empty carried Adapt-ME work)");
    stack_.push_back(Frame{std::move(who), phase, 0});
  }
  phantoms_ = std::move(phantoms);
}

}  // namespace eqd
