#pragma once
// Private to src/pg: the float32 networks of the TD3 learner and the random draws it makes.
// Every draw comes from an eqd::Rng through the helpers below (never torch's global generator,
// never a std distribution whose output the standard library may change), so a seed gives the
// same bits on every build.
#include <cstddef>
#include <cstdint>
#include <iosfwd>
#include <memory>
#include <string>
#include <vector>

#include <torch/torch.h>

#include "extract_qd/core/random.hpp"
#include "extract_qd/core/types.hpp"

namespace eqd::pg {

// --- random draws ------------------------------------------------------------------------

// Uniform in [0, 1) from the top 53 bits of one draw.
double uniform01(Rng& rng);
// Uniform integer in [0, n), n >= 1, without modulo bias (rejection of the incomplete tail).
std::uint64_t uniform_index(Rng& rng, std::uint64_t n);
// n standard normal values (Box-Muller; both values of each pair are used, an odd last pair's
// second value is dropped). Keeps no state between calls, so the Rng alone is the state.
void fill_standard_normal(Rng& rng, float* out, std::size_t n);

// --- networks ----------------------------------------------------------------------------

enum class Activation {
  kReluHiddenTanhOutput,    // the task's MLP actor with ReLU hidden layers (QDax's MLP default)
  kTanhEverywhere,          // the task's MLP actor with tanh hidden layers: tanh after every layer
  kReluHiddenLinearOutput,  // a critic: ReLU hidden layers, linear output
};

// The actor activation that computes what tasks/mlp.hpp computes for `policy`.
Activation actor_activation(const PolicySpec& policy);

// A fully connected network whose parameters are registered as w0, b0, w1, b1, ... so that
// parameters() lists them in the genotype order of tasks/mlp.hpp (each weight is outputs x
// inputs, row-major: torch::nn::Linear's layout). Parameters start at zero; nothing here
// touches torch's generator.
class Network : public torch::nn::Module {
 public:
  // sizes: input, hidden..., output; each >= 1.
  Network(std::vector<int> sizes, Activation activation);

  torch::Tensor forward(const torch::Tensor& input) const;

  const std::vector<int>& sizes() const { return sizes_; }
  std::size_t parameter_count() const { return parameter_count_; }

  // PyTorch's default Linear initialisation: weights and biases U(-1/sqrt(fan_in), +1/sqrt(fan_in)),
  // drawn layer by layer (weights row-major, then the bias) from `rng`.
  void initialise_uniform_fan_in(Rng& rng);

  // The parameters as a genotype (float values widened to double) and back (rounded to float).
  Vector genotype() const;
  void set_genotype(const Vector& genotype);

  // Raw float copies of every parameter, in order; set_values expects parameter_count() values.
  std::vector<float> values() const;
  void set_values(const float* values);

  void copy_from(const Network& other);
  // this <- tau * online + (1 - tau) * this, parameter by parameter.
  void soft_update_from(const Network& online, double tau);
  // Whether backward passes compute gradients for these parameters.
  void set_trainable(bool trainable);

 private:
  std::vector<int> sizes_;
  Activation activation_;
  std::size_t parameter_count_ = 0;
  std::vector<torch::Tensor> weights_;
  std::vector<torch::Tensor> biases_;
};

// Freezes a network's parameters for one scope (an actor step must not build gradients of the
// critic it climbs), and unfreezes them on exit, exceptions included.
class FrozenScope {
 public:
  explicit FrozenScope(Network& network) : network_(network) { network_.set_trainable(false); }
  ~FrozenScope() { network_.set_trainable(true); }
  FrozenScope(const FrozenScope&) = delete;
  FrozenScope& operator=(const FrozenScope&) = delete;

 private:
  Network& network_;
};

// --- Adam state ---------------------------------------------------------------------------

// Adam's per-parameter state (step count, first and second moments), bit for bit, in the order
// of `parameters`; our own format, so no torch parser ever sees checkpoint bytes.
void write_adam_state(std::ostream& out, const torch::optim::Adam& optimizer,
                      const std::vector<torch::Tensor>& parameters);
// A fresh Adam (learning_rate) over `parameters` holding the state read from `in`. Throws
// std::runtime_error "checkpoint is damaged (<what> ...)" / "checkpoint is truncated".
std::unique_ptr<torch::optim::Adam> read_adam_state(std::istream& in, const std::vector<torch::Tensor>& parameters,
                                                    double learning_rate, const std::string& what);

// Q(observation, action) of a critic: its input is the two concatenated along dimension 1.
torch::Tensor critic_value(const Network& critic, const torch::Tensor& observations, const torch::Tensor& actions);

}  // namespace eqd::pg
