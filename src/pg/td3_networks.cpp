#include "td3_networks.hpp"
#include "td3_probe.hpp"

#include "extract_qd/core/binary_io.hpp"

#include <c10/util/string_utils.h>

#include <cmath>
#include <cstring>
#include <istream>
#include <limits>
#include <ostream>
#include <stdexcept>
#include <string>
#include <utility>

namespace eqd::pg {

double uniform01(Rng& rng) { return static_cast<double>(rng() >> 11) * 0x1.0p-53; }

std::uint64_t uniform_index(Rng& rng, std::uint64_t n) {
  // Accept draws below the largest multiple of n, so every residue is equally likely.
  const std::uint64_t max = std::numeric_limits<std::uint64_t>::max();
  const std::uint64_t limit = max - (max % n + 1) % n;
  std::uint64_t x = rng();
  while (x > limit) x = rng();
  return x % n;
}

void fill_standard_normal(Rng& rng, float* out, std::size_t n) {
  constexpr double kTwoPi = 6.283185307179586476925286766559;
  for (std::size_t i = 0; i < n; i += 2) {
    const double u1 = 1.0 - uniform01(rng);  // (0, 1]: log stays finite
    const double u2 = uniform01(rng);
    const double radius = std::sqrt(-2.0 * std::log(u1));
    out[i] = static_cast<float>(radius * std::cos(kTwoPi * u2));
    if (i + 1 < n) out[i + 1] = static_cast<float>(radius * std::sin(kTwoPi * u2));
  }
}

Network::Network(std::vector<int> sizes, Activation activation) : sizes_(std::move(sizes)), activation_(activation) {
  if (sizes_.size() < 2) throw std::invalid_argument("a network needs an input and an output size");
  for (int s : sizes_)
    if (s < 1) throw std::invalid_argument("network layer sizes must be >= 1, got " + std::to_string(s));
  for (std::size_t l = 0; l + 1 < sizes_.size(); ++l) {
    const std::int64_t in = sizes_[l];
    const std::int64_t out = sizes_[l + 1];
    weights_.push_back(register_parameter("w" + std::to_string(l), torch::zeros({out, in}, torch::kFloat32)));
    biases_.push_back(register_parameter("b" + std::to_string(l), torch::zeros({out}, torch::kFloat32)));
    parameter_count_ += static_cast<std::size_t>((in + 1) * out);
  }
}

Activation actor_activation(const PolicySpec& policy) {
  return policy.hidden_activation == HiddenActivation::kTanh ? Activation::kTanhEverywhere
                                                             : Activation::kReluHiddenTanhOutput;
}

torch::Tensor Network::forward(const torch::Tensor& input) const {
  torch::Tensor x = input;
  const std::size_t layers = weights_.size();
  for (std::size_t l = 0; l < layers; ++l) {
    x = torch::nn::functional::linear(x, weights_[l], biases_[l]);
    const bool hidden = l + 1 < layers;
    switch (activation_) {
      case Activation::kTanhEverywhere: x = torch::tanh(x); break;
      case Activation::kReluHiddenTanhOutput: x = hidden ? torch::relu(x) : torch::tanh(x); break;
      case Activation::kReluHiddenLinearOutput:
        if (hidden) x = torch::relu(x);
        break;
    }
  }
  return x;
}

void Network::initialise_uniform_fan_in(Rng& rng) {
  torch::NoGradGuard no_grad;
  for (std::size_t l = 0; l < weights_.size(); ++l) {
    const double bound = 1.0 / std::sqrt(static_cast<double>(sizes_[l]));
    for (torch::Tensor* t : {&weights_[l], &biases_[l]}) {
      float* p = t->data_ptr<float>();
      const auto n = static_cast<std::size_t>(t->numel());
      for (std::size_t i = 0; i < n; ++i) p[i] = static_cast<float>(-bound + 2.0 * bound * uniform01(rng));
    }
  }
}

Vector Network::genotype() const {
  Vector out(static_cast<Eigen::Index>(parameter_count_));
  Eigen::Index k = 0;
  for (const torch::Tensor& t : parameters()) {
    const float* p = t.data_ptr<float>();
    for (std::int64_t i = 0; i < t.numel(); ++i) out[k++] = static_cast<double>(p[i]);
  }
  return out;
}

void Network::set_genotype(const Vector& genotype) {
  if (static_cast<std::size_t>(genotype.size()) != parameter_count_)
    throw std::invalid_argument("genotype has " + std::to_string(genotype.size()) + " genes, the network has " +
                                std::to_string(parameter_count_) + " parameters");
  torch::NoGradGuard no_grad;
  Eigen::Index k = 0;
  for (torch::Tensor& t : parameters()) {
    float* p = t.data_ptr<float>();
    for (std::int64_t i = 0; i < t.numel(); ++i) p[i] = static_cast<float>(genotype[k++]);
  }
}

std::vector<float> Network::values() const {
  std::vector<float> out;
  out.reserve(parameter_count_);
  for (const torch::Tensor& t : parameters()) {
    const float* p = t.data_ptr<float>();
    out.insert(out.end(), p, p + t.numel());
  }
  return out;
}

void Network::set_values(const float* values) {
  torch::NoGradGuard no_grad;
  for (torch::Tensor& t : parameters()) {
    float* p = t.data_ptr<float>();
    std::copy(values, values + t.numel(), p);
    values += t.numel();
  }
}

void Network::copy_from(const Network& other) {
  torch::NoGradGuard no_grad;
  const std::vector<torch::Tensor> mine = parameters();
  const std::vector<torch::Tensor> theirs = other.parameters();
  for (std::size_t i = 0; i < mine.size(); ++i) mine[i].copy_(theirs[i]);
}

void Network::soft_update_from(const Network& online, double tau) {
  torch::NoGradGuard no_grad;
  const std::vector<torch::Tensor> mine = parameters();
  const std::vector<torch::Tensor> theirs = online.parameters();
  for (std::size_t i = 0; i < mine.size(); ++i) mine[i].mul_(1.0 - tau).add_(theirs[i], tau);
}

void Network::set_trainable(bool trainable) {
  for (torch::Tensor& t : parameters()) t.requires_grad_(trainable);
}

namespace {
// The key torch's optimisers file a parameter's state under (see torch/optim/serialize.h).
std::string state_key(const torch::Tensor& parameter) { return c10::guts::to_string(parameter.unsafeGetTensorImpl()); }

void put_tensor(std::ostream& out, const torch::Tensor& t) {
  const torch::Tensor dense = t.contiguous();
  binary::put<std::uint64_t>(out, static_cast<std::uint64_t>(dense.numel()));
  out.write(reinterpret_cast<const char*>(dense.data_ptr<float>()),
            static_cast<std::streamsize>(dense.numel() * static_cast<std::int64_t>(sizeof(float))));
}

// A tensor shaped like `like`, read back; its size must match.
torch::Tensor get_tensor(std::istream& in, const torch::Tensor& like, const std::string& what) {
  const auto n = binary::get<std::uint64_t>(in);
  if (n != static_cast<std::uint64_t>(like.numel()))
    throw std::runtime_error("checkpoint is damaged (" + what + " optimiser moment of " + std::to_string(n) +
                             " values for a parameter of " + std::to_string(like.numel()) + ")");
  torch::Tensor t = torch::empty(like.sizes(), torch::kFloat32);
  if (!in.read(reinterpret_cast<char*>(t.data_ptr<float>()), static_cast<std::streamsize>(n * sizeof(float))))
    throw std::runtime_error("checkpoint is truncated");
  return t;
}
}  // namespace

void write_adam_state(std::ostream& out, const torch::optim::Adam& optimizer,
                      const std::vector<torch::Tensor>& parameters) {
  binary::put<std::uint64_t>(out, parameters.size());
  for (const torch::Tensor& p : parameters) {
    const auto found = optimizer.state().find(state_key(p));
    if (found == optimizer.state().end()) {  // never stepped
      binary::put<std::uint8_t>(out, 0);
      continue;
    }
    const auto& state = static_cast<const torch::optim::AdamParamState&>(*found->second);
    binary::put<std::uint8_t>(out, 1);
    binary::put<std::int64_t>(out, state.step());
    put_tensor(out, state.exp_avg());
    put_tensor(out, state.exp_avg_sq());
  }
}

std::unique_ptr<torch::optim::Adam> read_adam_state(std::istream& in, const std::vector<torch::Tensor>& parameters,
                                                    double learning_rate, const std::string& what) {
  const auto count = binary::get<std::uint64_t>(in);
  if (count != parameters.size())
    throw std::runtime_error("checkpoint is damaged (" + what + " optimiser of " + std::to_string(count) +
                             " parameters, expected " + std::to_string(parameters.size()) + ")");
  auto optimizer = std::make_unique<torch::optim::Adam>(parameters, torch::optim::AdamOptions(learning_rate));
  for (const torch::Tensor& p : parameters) {
    const auto present = binary::get<std::uint8_t>(in);
    if (present > 1) throw std::runtime_error("checkpoint is damaged (" + what + " optimiser state flag)");
    if (present == 0) continue;
    auto state = std::make_unique<torch::optim::AdamParamState>();
    const auto step = binary::get<std::int64_t>(in);
    if (step < 1)
      throw std::runtime_error("checkpoint is damaged (" + what + " optimiser step " + std::to_string(step) + ")");
    state->step(step);
    state->exp_avg(get_tensor(in, p, what));
    state->exp_avg_sq(get_tensor(in, p, what));
    optimizer->state()[state_key(p)] = std::move(state);
  }
  return optimizer;
}

torch::Tensor critic_value(const Network& critic, const torch::Tensor& observations, const torch::Tensor& actions) {
  return critic.forward(torch::cat({observations, actions}, 1));
}

std::vector<float> actor_actions(const PolicySpec& policy, const Vector& genotype,
                                 const std::vector<float>& observations) {
  std::vector<int> sizes{policy.observation_size};
  sizes.insert(sizes.end(), policy.hidden_layers.begin(), policy.hidden_layers.end());
  sizes.push_back(policy.action_size);
  Network actor(sizes, actor_activation(policy));
  actor.set_genotype(genotype);
  const auto width = static_cast<std::int64_t>(policy.observation_size);
  const auto count = static_cast<std::int64_t>(observations.size()) / width;
  torch::NoGradGuard no_grad;
  const torch::Tensor input =
      torch::from_blob(const_cast<float*>(observations.data()), {count, width}, torch::kFloat32);
  const torch::Tensor output = actor.forward(input).contiguous();
  const float* p = output.data_ptr<float>();
  return std::vector<float>(p, p + output.numel());
}

}  // namespace eqd::pg
