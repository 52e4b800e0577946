#pragma once
#include <Eigen/Core>
#include <cstdint>
#include <string>
#include <vector>

namespace eqd {

using Vector = Eigen::VectorXd;

// Box bounds of a genotype or descriptor space.
struct Bounds {
  Vector lower;
  Vector upper;
  std::size_t dimension() const { return static_cast<std::size_t>(lower.size()); }
  Vector clip(const Vector& x) const { return x.cwiseMax(lower).cwiseMin(upper); }
};

// What the optimiser must know about a task; evaluation itself lives in tasks/.
struct TaskSpec {
  std::string name;
  Bounds genotype;          // variation clips offspring to these
  Bounds initial_genotype;  // random initial genotypes are uniform in these; empty = `genotype`
  Bounds descriptor;
  std::vector<int> cells_per_dimension;  // uniform bins over descriptor bounds
  double fitness_offset = 0.0;           // added to each fitness in QD-scores
};

}  // namespace eqd
