#pragma once
#include <Eigen/Core>
#include <cstdint>
#include <string>
#include <utility>
#include <vector>

namespace eqd {

using Vector = Eigen::VectorXd;

// Box bounds of a genotype or descriptor space.
struct Bounds {
  Vector lower;
  Vector upper;
  std::size_t dimension() const { return static_cast<std::size_t>(lower.size()); }
  // Into `out`'s own memory (no allocation once it has the size); `out` may be `x`.
  void clip_into(const Vector& x, Vector& out) const { out = x.cwiseMax(lower).cwiseMin(upper); }
  Vector clip(const Vector& x) const {
    Vector out;
    clip_into(x, out);
    return out;
  }
  Vector clip(Vector&& x) const {  // in place: no allocation
    clip_into(x, x);
    return std::move(x);
  }
};

// Activation of an MLP controller's hidden layers; its output layer is always tanh. ReLU is
// QDax's MLP default, which the authors' controllers keep (set_up_brax_v1.py).
enum class HiddenActivation { kRelu, kTanh };

// The neural-network controller behind a genotype, for learned variations (policy gradient).
// The layout is tasks/mlp.hpp's: hidden layers with `hidden_activation`, a tanh output, per layer
// the row-major weight matrix (outputs x inputs) then the bias. Undefined (observation_size 0)
// for other controllers.
struct PolicySpec {
  int observation_size = 0;
  int action_size = 0;
  std::vector<int> hidden_layers;
  HiddenActivation hidden_activation = HiddenActivation::kRelu;
  bool defined() const { return observation_size > 0 && action_size > 0; }
};

// What the optimiser must know about a task; evaluation itself lives in tasks/.
struct TaskSpec {
  std::string name;
  Bounds genotype;          // variation clips offspring to these
  Bounds initial_genotype;  // random initial genotypes are uniform in these; empty = `genotype`
  Bounds descriptor;
  std::vector<int> cells_per_dimension;  // uniform bins over descriptor bounds
  double fitness_offset = 0.0;           // added to each fitness in QD-scores
  PolicySpec policy;                     // defined for MLP-controlled tasks
};

}  // namespace eqd
