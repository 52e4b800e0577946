#pragma once
// Learned variation for PGA-ME and EPGA (Nilsson & Cully 2021; Flageat et al.): a TD3 learner
// (Fujimoto et al. 2018) with twin critics, target networks and a greedy actor, trained from a
// bounded replay buffer of the transitions every evaluation returns. This header is free of
// torch: the implementation lives in src/pg/, built as libextract_qd_pg.so, the only code that
// links libtorch, which the core loads only when a learner is made.
#include <cstdint>
#include <iosfwd>
#include <memory>
#include <string>
#include <vector>

#include "extract_qd/core/config.hpp"
#include "extract_qd/core/random.hpp"
#include "extract_qd/core/types.hpp"

namespace eqd {

// The transitions of one rollout, in float32 as they travel. Step t is (observation t, action t,
// reward t, observation t+1); `terminated` marks the last step as terminal (no bootstrap), else
// the episode was cut by its time limit. Steps before the last are never terminal.
struct Trajectory {
  std::uint32_t steps = 0;
  std::vector<float> observations;  // (steps + 1) x observation_size, row-major
  std::vector<float> actions;       // steps x action_size
  std::vector<float> rewards;       // steps
  bool terminated = false;
};

// Empty when `trajectory` fits `policy` (sizes, finite values, at least one step), else why not.
std::string check_trajectory(const Trajectory& trajectory, const PolicySpec& policy);

// What one call of train() did, for logs and tests.
struct TrainingStats {
  std::uint64_t critic_steps = 0;
  double first_critic_loss = 0.0;   // TD3 critic loss (sum of both critics' MSE) of the first step
  double last_critic_loss = 0.0;    // ... and of the last step
  double greedy_actor_value = 0.0;  // mean Q1(s, greedy(s)) of the last actor step's batch
};

class PolicyGradientLearner {
 public:
  virtual ~PolicyGradientLearner() = default;

  // Appends the trajectory's transitions (oldest dropped beyond replay_buffer_size). The
  // caller has checked it with check_trajectory.
  virtual void add(const Trajectory& trajectory) = 0;
  virtual std::size_t buffer_size() const = 0;  // transitions held

  // critic_training_steps TD3 steps on batches of batch_size drawn from the buffer: both
  // critics every step, the greedy actor and every target network every policy_delay steps.
  // Does nothing (critic_steps 0) while the buffer holds fewer than batch_size transitions.
  virtual TrainingStats train() = 0;

  // pg_training_steps Adam steps (policy_learning_rate) from `parent` that maximise the mean
  // Q1(s, pi(s)) over batches drawn from the buffer; the result is clipped to `bounds`.
  // Returns the parent unchanged while the buffer holds fewer than batch_size transitions.
  virtual Vector improve(const Vector& parent, const Bounds& bounds) = 0;

  // The greedy actor's parameters in the genotype layout (PGA-ME injects it every generation).
  virtual Vector greedy_actor() const = 0;

  // Mean Q1(s, pi_genotype(s)) over the first min(n, buffer_size) buffered states (no randomness).
  virtual double critic_value(const Vector& genotype, std::size_t n) const = 0;

  // The whole learner (networks, Adam moments, targets, buffer, random generator), bit for bit.
  virtual void write_state(std::ostream& out) const = 0;
  virtual void read_state(std::istream& in) = 0;
};

// Builds the TD3 learner. Every random draw comes from `seed` (no torch global generator): the
// critics get PyTorch's default Linear initialisation U(+-1/sqrt(fan_in)), the greedy actor
// `initial_actor`. Throws std::invalid_argument naming the algorithm.variation.policy_gradient
// key at fault. Loads libextract_qd_pg.so from $EXTRACT_QD_PG_LIBRARY when set (and then from
// there only), else from the folder of libextract_qd_core.so, else from the loader's search path;
// throws std::runtime_error naming algorithm.variation.type and every attempt when none loads.
std::unique_ptr<PolicyGradientLearner> make_policy_gradient_learner(const PolicyGradientConfig& config,
                                                                    const PolicySpec& policy,
                                                                    const Vector& initial_actor, std::uint64_t seed);

}  // namespace eqd
