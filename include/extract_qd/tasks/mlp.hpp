#pragma once
// Multi-layer perceptron controller: hidden layers with ReLU (QDax's MLP default, the authors'
// controllers) or tanh, a tanh output layer, so actions lie in [-1, 1]. The genotype is the
// flattened parameters, layer after layer: first the weight matrix W_l (outputs x inputs,
// row-major: the weights into output unit 0, then into unit 1, ...), then the bias vector b_l.
// Size: sum over layers of (in_l + 1) * out_l.
#include <cstddef>
#include <vector>

#include <Eigen/Core>

#include "extract_qd/core/types.hpp"

namespace eqd {

class Mlp {
 public:
  // Throws std::invalid_argument if a size is < 1.
  Mlp(int inputs, std::vector<int> hidden, int outputs, HiddenActivation activation = HiddenActivation::kRelu);

  static std::size_t parameter_count(int inputs, const std::vector<int>& hidden, int outputs);
  std::size_t parameter_count() const { return parameters_; }
  int inputs() const { return inputs_; }
  int outputs() const { return outputs_; }
  const std::vector<int>& hidden() const { return hidden_; }
  HiddenActivation activation() const { return activation_; }

  // Bounds of a LeCun-uniform initialisation: weights into a unit with fan-in n are
  // U(-sqrt(3/n), +sqrt(3/n)) (variance 1/n), biases 0 (lower = upper = 0).
  Bounds lecun_uniform_bounds() const;

  // Copies the parameters out of a genotype; throws std::invalid_argument on a size mismatch.
  void set_parameters(const Vector& genotype);
  // output[0..outputs) = the network applied to input[0..inputs). No allocation.
  void forward(const double* input, double* output);

 private:
  using Matrix = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;
  int inputs_;
  std::vector<int> hidden_;
  int outputs_;
  HiddenActivation activation_;
  std::size_t parameters_;
  std::vector<Matrix> weights_;
  std::vector<Eigen::VectorXd> biases_;
  std::vector<Eigen::VectorXd> activations_;  // one buffer per layer output
};

}  // namespace eqd
