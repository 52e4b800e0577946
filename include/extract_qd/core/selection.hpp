#pragma once
#include <string>
#include <vector>

#include "extract_qd/core/grid.hpp"
#include "extract_qd/core/random.hpp"

namespace eqd {

// Chooses parents (copied, never removed) from the container.
class Selection {
 public:
  virtual ~Selection() = default;
  virtual std::string name() const = 0;
  // Returns `count` parents; the container must not be empty.
  virtual std::vector<const Individual*> select(const GridContainer& container, std::size_t count,
                                                Rng& rng) const = 0;
};

// Uniform over filled cells, taking the top of each cell's depth.
class UniformTopSelection final : public Selection {
 public:
  std::string name() const override { return "uniform"; }
  std::vector<const Individual*> select(const GridContainer& container, std::size_t count,
                                        Rng& rng) const override;
};

}  // namespace eqd
