// The torch-free part of the policy-gradient variation: checking a trajectory before it enters
// the replay buffer (a malformed batch must be refused with a reason, never crash the learner),
// and loading the learner itself from libextract_qd_pg.so.
#include "extract_qd/core/policy_gradient.hpp"

#include <dlfcn.h>

#include <cmath>
#include <cstdlib>
#include <stdexcept>
#include <vector>

#include "extract_qd/core/config_yaml.hpp"
#include "extract_qd/core/policy_gradient_plugin.hpp"

namespace eqd {

namespace {
bool all_finite(const std::vector<float>& values) {
  for (float v : values)
    if (!std::isfinite(v)) return false;
  return true;
}
}  // namespace

std::string check_trajectory(const Trajectory& t, const PolicySpec& policy) {
  if (!policy.defined()) return "the task has no neural-network policy to learn transitions for";
  if (t.steps == 0) return "trajectory has no steps";
  const auto steps = static_cast<std::size_t>(t.steps);
  const auto obs = static_cast<std::size_t>(policy.observation_size);
  const auto act = static_cast<std::size_t>(policy.action_size);
  auto sized = [](const char* what, std::size_t got, std::size_t want, const std::string& shape) {
    return std::string("trajectory has ") + std::to_string(got) + " " + what + " values, expected " +
           std::to_string(want) + " (" + shape + ")";
  };
  if (t.observations.size() != (steps + 1) * obs)
    return sized("observation", t.observations.size(), (steps + 1) * obs,
                 "(steps + 1) x " + std::to_string(obs) + " with " + std::to_string(steps) + " steps");
  if (t.actions.size() != steps * act)
    return sized("action", t.actions.size(), steps * act, std::to_string(steps) + " steps x " + std::to_string(act));
  if (t.rewards.size() != steps) return sized("reward", t.rewards.size(), steps, "one per step");
  if (!all_finite(t.observations)) return "trajectory has a non-finite observation";
  if (!all_finite(t.actions)) return "trajectory has a non-finite action";
  if (!all_finite(t.rewards)) return "trajectory has a non-finite reward";
  return {};
}

// The learner lives in libextract_qd_pg.so, the only code linked with libtorch: mapping torch
// cost every run about 0.8 s of CPU and 150 MB at start-up, so the core loads it only for `pga`.
namespace {
const char* const kPolicyGradientLibrary = "libextract_qd_pg.so";

// The folder of the library holding this code: catkin's devel/lib or an install's lib, where
// libextract_qd_pg.so is built or installed beside it.
std::string own_directory() {
  Dl_info info{};
  if (dladdr(reinterpret_cast<const void*>(&check_trajectory), &info) == 0 || info.dli_fname == nullptr) return {};
  const std::string path = info.dli_fname;
  const auto slash = path.rfind('/');
  return slash == std::string::npos ? std::string() : path.substr(0, slash + 1);
}

PolicyGradientFactory load_policy_gradient_factory() {
  std::vector<std::string> candidates;
  const char* chosen = std::getenv("EXTRACT_QD_PG_LIBRARY");
  if (chosen != nullptr && *chosen != '\0') {
    candidates.push_back(chosen);  // an explicit choice: no fallback behind the user's back
  } else {
    const std::string directory = own_directory();
    if (!directory.empty()) candidates.push_back(directory + kPolicyGradientLibrary);
    candidates.push_back(kPolicyGradientLibrary);  // the dynamic loader's search path
  }
  std::string tried;
  for (const std::string& candidate : candidates) {
    dlerror();
    // Lazy binding, as when linked: RTLD_NOW would also bind every symbol of libtorch's 280
    // libraries up front (about 0.1 s). Never unloaded: torch's static state does not survive a
    // dlclose.
    void* handle = dlopen(candidate.c_str(), RTLD_LAZY | RTLD_LOCAL | RTLD_NODELETE);
    std::string failure;
    if (handle == nullptr) {
      const char* why = dlerror();
      failure = why != nullptr ? why : "cannot be loaded";
    } else if (void* entry = dlsym(handle, kPolicyGradientEntryPoint)) {
      return reinterpret_cast<PolicyGradientFactory>(entry);
    } else {
      failure = candidate + " has no " + kPolicyGradientEntryPoint + " (built from another version of extract_qd?)";
    }
    tried += (tried.empty() ? "" : "; ") + failure;
  }
  throw std::runtime_error(std::string("config key 'algorithm.variation.type': pga needs ") + kPolicyGradientLibrary +
                           " (the policy-gradient learner, built with libtorch), which could not be loaded: " + tried +
                           ". Build extract_qd with libtorch-dev installed, or set EXTRACT_QD_PG_LIBRARY to the "
                           "library's path");
}
}  // namespace

std::unique_ptr<PolicyGradientLearner> make_policy_gradient_learner(const PolicyGradientConfig& config,
                                                                    const PolicySpec& policy,
                                                                    const Vector& initial_actor, std::uint64_t seed) {
  // dlopen of a loaded library only counts a reference, so this is cheap after the first call
  // and honours a changed EXTRACT_QD_PG_LIBRARY.
  const PolicyGradientFactory factory = load_policy_gradient_factory();
  return std::unique_ptr<PolicyGradientLearner>(factory(config, policy, initial_actor, seed));
}

// The pga variation's `policy_gradient` map (registered with the variations in variation.cpp).
PolicyGradientConfig read_policy_gradient_config(const ConfigReader& p) {
  p.reject_unknown({"proportion_ga", "inject_greedy_actor", "replay_buffer_size", "batch_size", "critic_hidden_layers",
                    "critic_learning_rate", "greedy_learning_rate", "policy_learning_rate", "discount",
                    "soft_tau_update", "policy_noise", "noise_clip", "policy_delay", "critic_training_steps",
                    "pg_training_steps", "reward_scaling", "threads"});
  PolicyGradientConfig c;
  c.proportion_ga = p.real_in("proportion_ga", c.proportion_ga, 0.0, 1.0);
  c.inject_greedy_actor = p.boolean("inject_greedy_actor", c.inject_greedy_actor);
  c.batch_size = p.count("batch_size", c.batch_size, 1);
  c.replay_buffer_size = p.count("replay_buffer_size", c.replay_buffer_size, 1);
  if (c.replay_buffer_size < c.batch_size)
    throw std::invalid_argument("config key '" + p.path("replay_buffer_size") + "' (" +
                                std::to_string(c.replay_buffer_size) + ") must be at least batch_size (" +
                                std::to_string(c.batch_size) + ")");
  c.critic_hidden_layers = p.integers("critic_hidden_layers", c.critic_hidden_layers, 1);
  c.critic_learning_rate = p.real_in("critic_learning_rate", c.critic_learning_rate, 1e-12, 10.0);
  c.greedy_learning_rate = p.real_in("greedy_learning_rate", c.greedy_learning_rate, 1e-12, 10.0);
  c.policy_learning_rate = p.real_in("policy_learning_rate", c.policy_learning_rate, 1e-12, 10.0);
  c.discount = p.real_in("discount", c.discount, 0.0, 1.0);
  c.soft_tau_update = p.real_in("soft_tau_update", c.soft_tau_update, 0.0, 1.0);
  c.policy_noise = p.real_in("policy_noise", c.policy_noise, 0.0, 1e3);
  c.noise_clip = p.real_in("noise_clip", c.noise_clip, 0.0, 1e3);
  c.policy_delay = p.count("policy_delay", c.policy_delay, 1);
  c.critic_training_steps = p.count("critic_training_steps", c.critic_training_steps, 0);
  c.pg_training_steps = p.count("pg_training_steps", c.pg_training_steps, 0);
  c.reward_scaling = p.real_in("reward_scaling", c.reward_scaling, 0.0, 1e9);
  c.threads = p.count("threads", c.threads, 1);
  return c;
}

}  // namespace eqd
