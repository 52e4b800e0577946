// TD3 learner benchmarks (the `pga` variation, src/pg/) at the paper's walker sizes: 17
// observations, 6 actions, actor 17-64-64-6, twin critics 23-256-256-1, batches of 256, a
// replay buffer of 1e6 transitions held full, one torch thread.
//
// What is timed (see bench/README.md):
//  * pg_critic_step: one train() critic step, i.e. a train() of 2 critic steps divided by 2.
//    With policy_delay 2 that includes half a greedy-actor step and half a soft update of the
//    three targets, as a generation's 300 steps do on average.
//  * pg_improve_step: one policy-gradient step of improve(), i.e. an improve() of 10 steps
//    divided by 10 (its actor construction and genotype conversions amortised over the 10).
//  * pg_add_1000_steps: add() of one 1000-step trajectory into the full buffer (overwrites).
// Manual time: only the call under test, with a steady clock.
//
// Every random stream has an explicit seed, so the inputs are identical from run to run.
// bench/run turns the JSON output into `figure <benchmark>_us <value> us` lines.
#include <benchmark/benchmark.h>

#include <chrono>
#include <cstdint>
#include <memory>
#include <random>
#include <vector>

#include "extract_qd/core/policy_gradient.hpp"
#include "extract_qd/tasks/mlp.hpp"

namespace {

using Clock = std::chrono::steady_clock;

constexpr int kObservations = 17;
constexpr int kActions = 6;
constexpr std::uint32_t kSteps = 1000;             // one walker episode
constexpr std::uint64_t kBuffer = 1000000;         // the paper's replay buffer
constexpr std::uint64_t kCriticStepsPerCall = 2;   // one policy_delay cycle per timed train()
constexpr std::uint64_t kPolicyStepsPerCall = 10;  // per timed improve()

constexpr std::uint64_t kSeedTrajectory = 0x5EED0101;
constexpr std::uint64_t kSeedActor = 0x5EED0102;
constexpr std::uint64_t kSeedLearner = 0x5EED0103;

eqd::PolicySpec walker_policy() { return eqd::PolicySpec{kObservations, kActions, {64, 64}}; }

eqd::PolicyGradientConfig walker_config() {
  eqd::PolicyGradientConfig c;  // defaults: batch 256, critics [256, 256], buffer 1e6, threads 1
  c.critic_training_steps = kCriticStepsPerCall;
  c.pg_training_steps = kPolicyStepsPerCall;
  return c;
}

// A walker-sized trajectory of normal observations and uniform actions in [-1, 1].
eqd::Trajectory synthetic_trajectory(std::uint64_t seed) {
  eqd::Rng rng(seed);
  std::normal_distribution<float> normal(0.0f, 1.0f);
  std::uniform_real_distribution<float> unit(-1.0f, 1.0f);
  eqd::Trajectory t;
  t.steps = kSteps;
  t.observations.resize((kSteps + 1) * kObservations);
  t.actions.resize(kSteps * kActions);
  t.rewards.resize(kSteps);
  for (float& x : t.observations) x = normal(rng);
  for (float& x : t.actions) x = unit(rng);
  for (float& x : t.rewards) x = normal(rng);
  return t;
}

eqd::Vector lecun_actor(std::uint64_t seed) {
  const eqd::PolicySpec p = walker_policy();
  const eqd::Bounds b = eqd::Mlp(p.observation_size, p.hidden_layers, p.action_size).lecun_uniform_bounds();
  eqd::Rng rng(seed);
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  eqd::Vector g(b.lower.size());
  for (Eigen::Index i = 0; i < g.size(); ++i) g[i] = b.lower[i] + (b.upper[i] - b.lower[i]) * unit(rng);
  return g;
}

// A learner whose buffer is full (the same trajectory at every position: rows are at realistic
// addresses, which is what batch gathering feels).
std::unique_ptr<eqd::PolicyGradientLearner> full_learner(const eqd::Trajectory& trajectory) {
  auto learner =
      eqd::make_policy_gradient_learner(walker_config(), walker_policy(), lecun_actor(kSeedActor), kSeedLearner);
  while (learner->buffer_size() < kBuffer) learner->add(trajectory);
  return learner;
}

double seconds_between(Clock::time_point a, Clock::time_point b) {
  return std::chrono::duration<double>(b - a).count();
}

void BM_PgCriticStep(benchmark::State& state) {
  auto learner = full_learner(synthetic_trajectory(kSeedTrajectory));
  for (auto _ : state) {
    const auto t0 = Clock::now();
    const eqd::TrainingStats stats = learner->train();
    const auto t1 = Clock::now();
    benchmark::DoNotOptimize(stats.last_critic_loss);
    state.SetIterationTime(seconds_between(t0, t1) / static_cast<double>(kCriticStepsPerCall));
  }
}
BENCHMARK(BM_PgCriticStep)->Name("pg_critic_step")->UseManualTime()->Unit(benchmark::kMicrosecond);

void BM_PgImproveStep(benchmark::State& state) {
  auto learner = full_learner(synthetic_trajectory(kSeedTrajectory));
  const eqd::Vector parent = lecun_actor(kSeedActor + 1);
  const eqd::Bounds bounds{eqd::Vector::Constant(parent.size(), -5.0), eqd::Vector::Constant(parent.size(), 5.0)};
  for (auto _ : state) {
    const auto t0 = Clock::now();
    const eqd::Vector child = learner->improve(parent, bounds);
    const auto t1 = Clock::now();
    benchmark::DoNotOptimize(child.data());
    state.SetIterationTime(seconds_between(t0, t1) / static_cast<double>(kPolicyStepsPerCall));
  }
}
BENCHMARK(BM_PgImproveStep)->Name("pg_improve_step")->UseManualTime()->Unit(benchmark::kMicrosecond);

void BM_PgAddTrajectory(benchmark::State& state) {
  const eqd::Trajectory trajectory = synthetic_trajectory(kSeedTrajectory);
  auto learner = full_learner(trajectory);
  for (auto _ : state) {
    const auto t0 = Clock::now();
    learner->add(trajectory);
    const auto t1 = Clock::now();
    state.SetIterationTime(seconds_between(t0, t1));
  }
  benchmark::DoNotOptimize(learner->buffer_size());
}
BENCHMARK(BM_PgAddTrajectory)->Name("pg_add_1000_steps")->UseManualTime()->Unit(benchmark::kMicrosecond);

}  // namespace

BENCHMARK_MAIN();
