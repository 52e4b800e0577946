#pragma once
#include <memory>
#include <string>
#include <vector>

#include "extract_qd/core/individual.hpp"
#include "extract_qd/core/random.hpp"

namespace eqd {

// Decides the order of a cell's depth and who is dropped when it overflows.
class DepthOrdering {
 public:
  virtual ~DepthOrdering() = default;
  virtual std::string name() const = 0;
  // `members` holds the cell's incumbents (already ordered, first `incumbents` entries)
  // followed by newcomers in arrival order. Reorder best first and truncate to `depth`.
  virtual void arrange(std::vector<std::unique_ptr<Individual>>& members, std::size_t incumbents,
                       std::size_t depth, Rng& rng) const = 0;
};

// Highest fitness estimate first; ties keep the incumbent (stable), so an equal newcomer never
// displaces an elite.
class FitnessRankOrdering final : public DepthOrdering {
 public:
  std::string name() const override { return "fitness"; }
  void arrange(std::vector<std::unique_ptr<Individual>>& members, std::size_t incumbents,
               std::size_t depth, Rng& rng) const override;
};

}  // namespace eqd
