// The TD3 learner of the `pga` variation (PGA-ME's emitter, as in QDax's PGAMEEmitter).
//
// Choices the header leaves open:
//  * Rewards are stored unscaled; reward_scaling multiplies them in the critic target.
//  * The greedy actor and all three target networks are updated after the critic steps whose
//    0-based index, counted over the learner's whole life, is a multiple of policy_delay (so the
//    very first critic step is followed by an actor step, as QDax's `steps % policy_delay == 0`),
//    on that critic step's batch.
//  * Draw order of one critic step: batch_size row indices, then batch_size x action_size
//    normals of the target policy smoothing. Of one improve() step: batch_size row indices.
//  * Threads: every learner made calls at::set_num_threads(config.threads), which is process
//    global (the last learner made wins). Same seed, calls and thread count give the same bits.
//    Different thread counts do not: Debian's OpenBLAS is the OpenMP build, whose thread count
//    is torch's (both follow the OpenMP setting, so BLAS cannot be kept serial under a threaded
//    torch), and its threaded sgemm rounds differently from the serial one (a 256x256x256
//    product differs by ~4e-5). Threads 1 and 2 agree to float rounding (tested).
//  * The learner is not thread safe; one caller at a time.
#include <cmath>
#include <istream>
#include <limits>
#include <memory>
#include <ostream>
#include <sstream>
#include <stdexcept>
#include <string>
#include <type_traits>
#include <utility>
#include <vector>

#include <torch/torch.h>

#include "extract_qd/core/binary_io.hpp"
#include "extract_qd/core/policy_gradient.hpp"
#include "extract_qd/core/policy_gradient_plugin.hpp"
#include "extract_qd/tasks/mlp.hpp"
#include "replay_buffer.hpp"
#include "td3_networks.hpp"

namespace eqd {

namespace {

using pg::Activation;
using pg::Network;

const char* const kStateTag = "eqd-td3-learner 2";
constexpr std::uint64_t kInitialisationStream = 1;  // derive_seed keys of the learner's streams
constexpr std::uint64_t kTrainingStream = 2;

std::vector<int> layer_sizes(int inputs, const std::vector<int>& hidden, int outputs) {
  std::vector<int> sizes{inputs};
  sizes.insert(sizes.end(), hidden.begin(), hidden.end());
  sizes.push_back(outputs);
  return sizes;
}

std::unique_ptr<torch::optim::Adam> make_adam(const std::vector<torch::Tensor>& parameters, double learning_rate) {
  return std::make_unique<torch::optim::Adam>(parameters, torch::optim::AdamOptions(learning_rate));
}

void put_floats(std::ostream& out, const std::vector<float>& values) {
  binary::put<std::uint64_t>(out, values.size());
  out.write(reinterpret_cast<const char*>(values.data()), static_cast<std::streamsize>(values.size() * sizeof(float)));
}

std::vector<float> get_floats(std::istream& in, std::size_t expected, const std::string& what) {
  const auto n = binary::get<std::uint64_t>(in);
  if (n != expected)
    throw std::runtime_error("checkpoint is damaged (" + what + " has " + std::to_string(n) + " parameters, expected " +
                             std::to_string(expected) + ")");
  std::vector<float> values(n);
  if (!in.read(reinterpret_cast<char*>(values.data()), static_cast<std::streamsize>(n * sizeof(float))))
    throw std::runtime_error("checkpoint is truncated");
  return values;
}

void put_sizes(std::ostream& out, const std::vector<int>& sizes) {
  binary::put<std::uint64_t>(out, sizes.size());
  for (int s : sizes) binary::put<std::int32_t>(out, s);
}

std::vector<int> get_sizes(std::istream& in) {
  const auto n = binary::get<std::uint64_t>(in);
  if (n > 1024) throw std::runtime_error("checkpoint is damaged (" + std::to_string(n) + " network layers)");
  std::vector<int> sizes(n);
  for (int& s : sizes) s = binary::get<std::int32_t>(in);
  return sizes;
}

std::string sizes_text(const std::vector<int>& sizes) {
  std::string text;
  for (int s : sizes) text += (text.empty() ? "" : "-") + std::to_string(s);
  return text;
}

class Td3Learner final : public PolicyGradientLearner {
 public:
  Td3Learner(const PolicyGradientConfig& config, const PolicySpec& policy, const Vector& initial_actor,
             std::uint64_t seed)
      : config_(config),
        actor_sizes_(layer_sizes(policy.observation_size, policy.hidden_layers, policy.action_size)),
        critic_sizes_(layer_sizes(policy.observation_size + policy.action_size, config.critic_hidden_layers, 1)),
        critic1_(std::make_shared<Network>(critic_sizes_, Activation::kReluHiddenLinearOutput)),
        critic2_(std::make_shared<Network>(critic_sizes_, Activation::kReluHiddenLinearOutput)),
        target_critic1_(std::make_shared<Network>(critic_sizes_, Activation::kReluHiddenLinearOutput)),
        target_critic2_(std::make_shared<Network>(critic_sizes_, Activation::kReluHiddenLinearOutput)),
        actor_activation_(pg::actor_activation(policy)),
        greedy_(std::make_shared<Network>(actor_sizes_, actor_activation_)),
        target_greedy_(std::make_shared<Network>(actor_sizes_, actor_activation_)),
        buffer_(static_cast<std::size_t>(config.replay_buffer_size), policy.observation_size, policy.action_size),
        rng_(derive_seed(seed, kTrainingStream)) {
    Rng initialisation(derive_seed(seed, kInitialisationStream));
    critic1_->initialise_uniform_fan_in(initialisation);
    critic2_->initialise_uniform_fan_in(initialisation);
    target_critic1_->copy_from(*critic1_);
    target_critic2_->copy_from(*critic2_);
    greedy_->set_genotype(initial_actor);
    target_greedy_->copy_from(*greedy_);
    critic_optimizer_ = make_adam(critic_parameters(), config_.critic_learning_rate);
    greedy_optimizer_ = make_adam(greedy_->parameters(), config_.greedy_learning_rate);
  }

  void add(const Trajectory& trajectory) override { buffer_.add(trajectory); }
  std::size_t buffer_size() const override { return buffer_.size(); }

  TrainingStats train() override {
    TrainingStats stats;
    if (!ready()) return stats;
    for (std::uint64_t step = 0; step < config_.critic_training_steps; ++step) {
      const pg::TransitionBatch batch = buffer_.sample(rng_, batch_size());
      const double loss = critic_step(batch);
      if (stats.critic_steps == 0) stats.first_critic_loss = loss;
      stats.last_critic_loss = loss;
      if (critic_steps_ % config_.policy_delay == 0) {
        stats.greedy_actor_value = greedy_actor_step(batch);
        update_targets();
      }
      ++critic_steps_;
      ++stats.critic_steps;
    }
    return stats;
  }

  Vector improve(const Vector& parent, const Bounds& bounds) override {
    check_genotype(parent, "parent");
    if (bounds.dimension() != 0 && bounds.dimension() != static_cast<std::size_t>(parent.size()))
      throw std::invalid_argument("policy-gradient bounds have " + std::to_string(bounds.dimension()) +
                                  " dimensions, the parent " + std::to_string(parent.size()));
    auto clipped = [&bounds](const Vector& x) { return bounds.dimension() == 0 ? x : bounds.clip(x); };
    if (!ready() || config_.pg_training_steps == 0) return clipped(parent);

    Network actor(actor_sizes_, actor_activation_);
    actor.set_genotype(parent);
    torch::optim::Adam optimizer(actor.parameters(), torch::optim::AdamOptions(config_.policy_learning_rate));
    pg::FrozenScope frozen(*critic1_);  // QDax climbs the online Q1; it is not trained here
    for (std::uint64_t step = 0; step < config_.pg_training_steps; ++step) {
      const torch::Tensor observations = buffer_.sample_observations(rng_, batch_size());
      const torch::Tensor loss = -pg::critic_value(*critic1_, observations, actor.forward(observations)).mean();
      optimizer.zero_grad();
      loss.backward();
      optimizer.step();
    }
    return clipped(actor.genotype());
  }

  Vector greedy_actor() const override { return greedy_->genotype(); }

  double critic_value(const Vector& genotype, std::size_t n) const override {
    check_genotype(genotype, "genotype");
    n = std::min(n, buffer_.size());
    if (n == 0) return std::numeric_limits<double>::quiet_NaN();  // no state to average over
    torch::NoGradGuard no_grad;
    Network actor(actor_sizes_, actor_activation_);
    actor.set_genotype(genotype);
    // In chunks, to bound the activations' memory; summed in double, in order, by us.
    constexpr std::size_t kChunk = 4096;
    double total = 0.0;
    for (std::size_t begin = 0; begin < n; begin += kChunk) {
      const torch::Tensor observations = buffer_.observation_rows(begin, std::min(n, begin + kChunk));
      const torch::Tensor q = pg::critic_value(*critic1_, observations, actor.forward(observations)).contiguous();
      const float* values = q.data_ptr<float>();
      for (std::int64_t i = 0; i < q.numel(); ++i) total += static_cast<double>(values[i]);
    }
    return total / static_cast<double>(n);
  }

  void write_state(std::ostream& out) const override {
    binary::put_string(out, kStateTag);
    put_sizes(out, actor_sizes_);
    put_sizes(out, critic_sizes_);
    binary::put<std::uint64_t>(out, critic_steps_);
    std::ostringstream rng_text;
    rng_text << rng_;
    binary::put_string(out, rng_text.str());
    for (const auto& network : networks()) put_floats(out, network.second->values());
    pg::write_adam_state(out, *critic_optimizer_, critic_parameters());
    pg::write_adam_state(out, *greedy_optimizer_, greedy_->parameters());
    buffer_.write_state(out);
  }

  // Everything is read and checked before anything changes, so a bad checkpoint leaves the
  // learner as it was.
  void read_state(std::istream& in) override {
    if (binary::get_string(in, 64) != kStateTag)
      throw std::runtime_error("checkpoint is damaged (not a TD3 learner state)");
    const std::vector<int> actor_sizes = get_sizes(in);
    const std::vector<int> critic_sizes = get_sizes(in);
    if (actor_sizes != actor_sizes_ || critic_sizes != critic_sizes_)
      throw std::runtime_error("checkpoint is damaged (TD3 learner with actor " + sizes_text(actor_sizes) +
                               " and critics " + sizes_text(critic_sizes) + "; this one has " +
                               sizes_text(actor_sizes_) + " and " + sizes_text(critic_sizes_) + ")");
    const auto critic_steps = binary::get<std::uint64_t>(in);
    Rng rng;
    std::istringstream rng_text(binary::get_string(in, 1 << 20));
    if (!(rng_text >> rng)) throw std::runtime_error("checkpoint is damaged (TD3 learner random generator)");
    std::vector<std::vector<float>> values;
    for (const auto& network : networks())
      values.push_back(get_floats(in, network.second->parameter_count(), network.first));
    auto critic_optimizer = pg::read_adam_state(in, critic_parameters(), config_.critic_learning_rate, "critic");
    auto greedy_optimizer =
        pg::read_adam_state(in, greedy_->parameters(), config_.greedy_learning_rate, "greedy actor");
    buffer_.read_state(in);  // last: it changes nothing when it throws, and nothing below throws

    critic_steps_ = critic_steps;
    rng_ = rng;
    const auto all = networks();
    for (std::size_t i = 0; i < all.size(); ++i) all[i].second->set_values(values[i].data());
    critic_optimizer_ = std::move(critic_optimizer);
    greedy_optimizer_ = std::move(greedy_optimizer);
  }

 private:
  bool ready() const { return buffer_.size() >= batch_size(); }
  std::size_t batch_size() const { return static_cast<std::size_t>(config_.batch_size); }

  void check_genotype(const Vector& genotype, const char* what) const {
    if (static_cast<std::size_t>(genotype.size()) != greedy_->parameter_count())
      throw std::invalid_argument(std::string("policy-gradient ") + what + " has " + std::to_string(genotype.size()) +
                                  " genes, the task's policy has " + std::to_string(greedy_->parameter_count()) +
                                  " parameters");
  }

  std::vector<torch::Tensor> critic_parameters() const {
    std::vector<torch::Tensor> both = critic1_->parameters();
    const std::vector<torch::Tensor> second = critic2_->parameters();
    both.insert(both.end(), second.begin(), second.end());
    return both;
  }

  // Every network, named, in checkpoint order.
  std::vector<std::pair<std::string, Network*>> networks() const {
    return {{"critic 1", critic1_.get()},
            {"critic 2", critic2_.get()},
            {"target critic 1", target_critic1_.get()},
            {"target critic 2", target_critic2_.get()},
            {"greedy actor", greedy_.get()},
            {"target greedy actor", target_greedy_.get()}};
  }

  // One Adam step of both critics towards the clipped double-Q target; returns the loss.
  double critic_step(const pg::TransitionBatch& batch) {
    torch::Tensor target;
    {
      torch::NoGradGuard no_grad;
      torch::Tensor noise =
          torch::empty({static_cast<std::int64_t>(batch_size()), actor_sizes_.back()}, torch::kFloat32);
      pg::fill_standard_normal(rng_, noise.data_ptr<float>(), static_cast<std::size_t>(noise.numel()));
      noise = (noise * config_.policy_noise).clamp(-config_.noise_clip, config_.noise_clip);
      const torch::Tensor next_actions = (target_greedy_->forward(batch.next_observations) + noise).clamp(-1.0, 1.0);
      const torch::Tensor next_q =
          torch::min(pg::critic_value(*target_critic1_, batch.next_observations, next_actions),
                     pg::critic_value(*target_critic2_, batch.next_observations, next_actions));
      target = batch.rewards * config_.reward_scaling + (1.0 - batch.dones) * next_q * config_.discount;
    }
    const torch::Tensor loss = torch::mse_loss(pg::critic_value(*critic1_, batch.observations, batch.actions), target) +
                               torch::mse_loss(pg::critic_value(*critic2_, batch.observations, batch.actions), target);
    critic_optimizer_->zero_grad();
    loss.backward();
    critic_optimizer_->step();
    return loss.item<double>();
  }

  // One Adam step of the greedy actor up Q1; returns mean Q1(s, greedy(s)) before the step.
  double greedy_actor_step(const pg::TransitionBatch& batch) {
    pg::FrozenScope frozen(*critic1_);
    const torch::Tensor value =
        pg::critic_value(*critic1_, batch.observations, greedy_->forward(batch.observations)).mean();
    const torch::Tensor loss = -value;
    greedy_optimizer_->zero_grad();
    loss.backward();
    greedy_optimizer_->step();
    return value.item<double>();
  }

  void update_targets() {
    const double tau = config_.soft_tau_update;
    target_critic1_->soft_update_from(*critic1_, tau);
    target_critic2_->soft_update_from(*critic2_, tau);
    target_greedy_->soft_update_from(*greedy_, tau);
  }

  PolicyGradientConfig config_;
  std::vector<int> actor_sizes_;
  std::vector<int> critic_sizes_;
  std::shared_ptr<Network> critic1_;
  std::shared_ptr<Network> critic2_;
  std::shared_ptr<Network> target_critic1_;
  std::shared_ptr<Network> target_critic2_;
  Activation actor_activation_;  // the task MLP's: every actor computes what the task computes
  std::shared_ptr<Network> greedy_;
  std::shared_ptr<Network> target_greedy_;
  std::unique_ptr<torch::optim::Adam> critic_optimizer_;
  std::unique_ptr<torch::optim::Adam> greedy_optimizer_;
  pg::ReplayBuffer buffer_;
  Rng rng_;                         // replay batches and target-policy noise
  std::uint64_t critic_steps_ = 0;  // critic steps ever made: paces the delayed updates
};

// --- validation --------------------------------------------------------------------------

const std::string kKeyPrefix = "algorithm.variation.policy_gradient.";

[[noreturn]] void bad_key(const std::string& key, const std::string& why) {
  throw std::invalid_argument("config key '" + kKeyPrefix + key + "' " + why);
}

void require_in(const std::string& key, double value, double low, double high, bool low_open = false) {
  const bool ok = std::isfinite(value) && (low_open ? value > low : value >= low) && value <= high;
  if (!ok)
    bad_key(key, std::string("must be in ") + (low_open ? "(" : "[") + std::to_string(low) + ", " +
                     std::to_string(high) + "], got " + std::to_string(value));
}

void require_at_least(const std::string& key, std::uint64_t value, std::uint64_t minimum) {
  if (value < minimum) bad_key(key, "must be at least " + std::to_string(minimum) + ", got " + std::to_string(value));
}

void validate(const PolicyGradientConfig& c, const PolicySpec& policy, const Vector& initial_actor) {
  if (!policy.defined())
    throw std::invalid_argument("the pga variation needs a neural-network policy: task has no neural-network policy");
  for (int h : policy.hidden_layers)
    if (h < 1) throw std::invalid_argument("the task's policy has a hidden layer of size " + std::to_string(h));
  require_at_least("batch_size", c.batch_size, 1);
  require_at_least("replay_buffer_size", c.replay_buffer_size, c.batch_size);
  if (c.replay_buffer_size > (1ULL << 32)) bad_key("replay_buffer_size", "must be at most 2^32");
  for (std::size_t i = 0; i < c.critic_hidden_layers.size(); ++i)
    if (c.critic_hidden_layers[i] < 1)
      bad_key("critic_hidden_layers",
              "entry " + std::to_string(i) + " must be at least 1, got " + std::to_string(c.critic_hidden_layers[i]));
  require_in("critic_learning_rate", c.critic_learning_rate, 0.0, 10.0, true);
  require_in("greedy_learning_rate", c.greedy_learning_rate, 0.0, 10.0, true);
  require_in("policy_learning_rate", c.policy_learning_rate, 0.0, 10.0, true);
  require_in("discount", c.discount, 0.0, 1.0);
  require_in("soft_tau_update", c.soft_tau_update, 0.0, 1.0);
  require_in("policy_noise", c.policy_noise, 0.0, 1e3);
  require_in("noise_clip", c.noise_clip, 0.0, 1e3);
  require_at_least("policy_delay", c.policy_delay, 1);
  require_in("reward_scaling", c.reward_scaling, 0.0, 1e9);
  require_at_least("threads", c.threads, 1);
  if (c.threads > 1024) bad_key("threads", "must be at most 1024, got " + std::to_string(c.threads));
  const std::size_t expected = Mlp::parameter_count(policy.observation_size, policy.hidden_layers, policy.action_size);
  if (static_cast<std::size_t>(initial_actor.size()) != expected)
    throw std::invalid_argument("initial actor has " + std::to_string(initial_actor.size()) +
                                " parameters, the task's policy has " + std::to_string(expected));
  if (!initial_actor.allFinite()) throw std::invalid_argument("initial actor has a non-finite parameter");
}

PolicyGradientLearner* make_td3_learner(const PolicyGradientConfig& config, const PolicySpec& policy,
                                        const Vector& initial_actor, std::uint64_t seed) {
  validate(config, policy, initial_actor);
  at::set_num_threads(static_cast<int>(config.threads));
  return new Td3Learner(config, policy, initial_actor, seed);
}

}  // namespace

}  // namespace eqd

// What the core looks up after loading this library (core/policy_gradient_plugin.hpp).
extern "C" eqd::PolicyGradientLearner* eqd_make_policy_gradient_learner_v1(const eqd::PolicyGradientConfig& config,
                                                                           const eqd::PolicySpec& policy,
                                                                           const eqd::Vector& initial_actor,
                                                                           std::uint64_t seed) {
  return eqd::make_td3_learner(config, policy, initial_actor, seed);
}
static_assert(std::is_same_v<decltype(&eqd_make_policy_gradient_learner_v1), eqd::PolicyGradientFactory>,
              "the entry point must match the core's PolicyGradientFactory");
