#include "extract_qd/tasks/mlp.hpp"

#include <cmath>
#include <stdexcept>
#include <string>

namespace eqd {

namespace {
std::vector<int> layer_sizes(int inputs, const std::vector<int>& hidden, int outputs) {
  std::vector<int> sizes{inputs};
  sizes.insert(sizes.end(), hidden.begin(), hidden.end());
  sizes.push_back(outputs);
  for (int s : sizes)
    if (s < 1) throw std::invalid_argument("MLP layer sizes must be >= 1, got " + std::to_string(s));
  return sizes;
}
}  // namespace

std::size_t Mlp::parameter_count(int inputs, const std::vector<int>& hidden, int outputs) {
  const std::vector<int> sizes = layer_sizes(inputs, hidden, outputs);
  std::size_t n = 0;
  for (std::size_t l = 0; l + 1 < sizes.size(); ++l)
    n += static_cast<std::size_t>(sizes[l] + 1) * static_cast<std::size_t>(sizes[l + 1]);
  return n;
}

Mlp::Mlp(int inputs, std::vector<int> hidden, int outputs, HiddenActivation activation)
    : inputs_(inputs),
      hidden_(std::move(hidden)),
      outputs_(outputs),
      activation_(activation),
      parameters_(parameter_count(inputs, hidden_, outputs)) {
  const std::vector<int> sizes = layer_sizes(inputs_, hidden_, outputs_);
  for (std::size_t l = 0; l + 1 < sizes.size(); ++l) {
    weights_.emplace_back(Matrix::Zero(sizes[l + 1], sizes[l]));
    biases_.emplace_back(Eigen::VectorXd::Zero(sizes[l + 1]));
    activations_.emplace_back(Eigen::VectorXd::Zero(sizes[l + 1]));
  }
}

Bounds Mlp::lecun_uniform_bounds() const {
  const auto n = static_cast<Eigen::Index>(parameters_);
  Bounds b{Vector::Zero(n), Vector::Zero(n)};
  Eigen::Index k = 0;
  for (std::size_t l = 0; l < weights_.size(); ++l) {
    const double limit = std::sqrt(3.0 / static_cast<double>(weights_[l].cols()));
    const Eigen::Index w = weights_[l].size();
    b.lower.segment(k, w).setConstant(-limit);
    b.upper.segment(k, w).setConstant(limit);
    k += w + biases_[l].size();  // biases stay [0, 0]
  }
  return b;
}

void Mlp::set_parameters(const Vector& genotype) {
  if (static_cast<std::size_t>(genotype.size()) != parameters_)
    throw std::invalid_argument("MLP genotype has " + std::to_string(genotype.size()) + " genes, expected " +
                                std::to_string(parameters_));
  const double* p = genotype.data();
  for (std::size_t l = 0; l < weights_.size(); ++l) {
    weights_[l] = Eigen::Map<const Matrix>(p, weights_[l].rows(), weights_[l].cols());
    p += weights_[l].size();
    biases_[l] = Eigen::Map<const Eigen::VectorXd>(p, biases_[l].size());
    p += biases_[l].size();
  }
}

void Mlp::forward(const double* input, double* output) {
  const Eigen::Map<const Eigen::VectorXd> x(input, inputs_);
  for (std::size_t l = 0; l < weights_.size(); ++l) {
    Eigen::VectorXd& h = activations_[l];
    if (l == 0) {
      h.noalias() = weights_[l] * x;
    } else {
      h.noalias() = weights_[l] * activations_[l - 1];
    }
    h += biases_[l];
    if (l + 1 < weights_.size() && activation_ == HiddenActivation::kRelu) {
      h = h.cwiseMax(0.0);
    } else {
      h = h.array().tanh();  // tanh hidden layers, and the output layer always
    }
  }
  Eigen::Map<Eigen::VectorXd>(output, outputs_) = activations_.back();
}

}  // namespace eqd
