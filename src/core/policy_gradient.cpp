// The torch-free part of the policy-gradient variation: checking a trajectory before it enters
// the replay buffer (a malformed batch must be refused with a reason, never crash the learner).
#include "extract_qd/core/policy_gradient.hpp"

#include <cmath>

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

}  // namespace eqd
