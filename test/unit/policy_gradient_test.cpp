// The TD3 learner of the `pga` variation (src/pg/): learning on a small synthetic task whose
// best action is known, determinism, checkpoints, the actor's genotype layout and validation.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <memory>
#include <cstdlib>
#include <random>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

#include "../../src/pg/td3_probe.hpp"
#include "extract_qd/core/policy_gradient.hpp"
#include "extract_qd/tasks/mlp.hpp"

namespace eqd {
namespace {

constexpr int kObservations = 5;
constexpr int kActions = 2;

PolicySpec small_policy() { return PolicySpec{kObservations, kActions, {8}}; }

// Small enough that the whole file runs in seconds; the learning rates are the defaults.
PolicyGradientConfig small_config() {
  PolicyGradientConfig c;
  c.batch_size = 64;
  c.replay_buffer_size = 5000;
  c.critic_hidden_layers = {32, 32};
  c.critic_training_steps = 300;
  c.pg_training_steps = 30;
  return c;
}

double uniform(Rng& rng, double low, double high) { return std::uniform_real_distribution<double>(low, high)(rng); }

// A deterministic toy environment: s' = tanh(M s + N a); reward -||a - tanh(K s)||^2, so the
// best action of a state is known and lies inside (-1, 1).
class ToyTask {
 public:
  ToyTask() {
    Rng rng(7);
    for (double& m : transition_) m = uniform(rng, -0.6, 0.6);
    for (double& n : control_) n = uniform(rng, -0.8, 0.8);
    for (double& k : target_) k = uniform(rng, -0.9, 0.9);
  }

  std::vector<double> best_action(const float* s) const {
    std::vector<double> a(kActions);
    for (int i = 0; i < kActions; ++i) {
      double x = 0.0;
      for (int j = 0; j < kObservations; ++j) x += target_[i * kObservations + j] * s[j];
      a[i] = std::tanh(x);
    }
    return a;
  }

  double reward(const float* s, const float* a) const {
    const std::vector<double> best = best_action(s);
    double r = 0.0;
    for (int i = 0; i < kActions; ++i) r -= (a[i] - best[i]) * (a[i] - best[i]);
    return r;
  }

  // `steps` steps of uniformly random actions from a random start.
  Trajectory rollout(Rng& rng, std::uint32_t steps, bool terminated) const {
    Trajectory t;
    t.steps = steps;
    t.terminated = terminated;
    std::vector<float> s(kObservations);
    for (float& x : s) x = static_cast<float>(uniform(rng, -1.0, 1.0));
    t.observations.insert(t.observations.end(), s.begin(), s.end());
    for (std::uint32_t k = 0; k < steps; ++k) {
      float a[kActions];
      for (float& x : a) x = static_cast<float>(uniform(rng, -1.0, 1.0));
      t.actions.insert(t.actions.end(), a, a + kActions);
      t.rewards.push_back(static_cast<float>(reward(s.data(), a)));
      std::vector<float> next(kObservations);
      for (int i = 0; i < kObservations; ++i) {
        double x = 0.0;
        for (int j = 0; j < kObservations; ++j) x += transition_[i * kObservations + j] * s[j];
        for (int j = 0; j < kActions; ++j) x += control_[i * kActions + j] * a[j];
        next[i] = static_cast<float>(std::tanh(x + 0.3 * uniform(rng, -1.0, 1.0)));
      }
      s = next;
      t.observations.insert(t.observations.end(), s.begin(), s.end());
    }
    return t;
  }

 private:
  double transition_[kObservations * kObservations];
  double control_[kObservations * kActions];
  double target_[kActions * kObservations];
};

// Mean true reward of the greedy policy pi_genotype over random states.
double true_value(const ToyTask& task, const Vector& genotype) {
  Rng rng(99);
  std::vector<float> states(1000 * kObservations);
  for (float& x : states) x = static_cast<float>(uniform(rng, -1.0, 1.0));
  const std::vector<float> actions = pg::actor_actions(small_policy(), genotype, states);
  double total = 0.0;
  for (std::size_t k = 0; k < 1000; ++k) total += task.reward(&states[k * kObservations], &actions[k * kActions]);
  return total / 1000.0;
}

// An actor drawn like the task's initial genotypes (LeCun uniform weights, zero biases).
Vector random_actor(std::uint64_t seed) {
  const PolicySpec p = small_policy();
  const Bounds b = Mlp(p.observation_size, p.hidden_layers, p.action_size).lecun_uniform_bounds();
  Rng rng(seed);
  Vector g(b.lower.size());
  for (Eigen::Index i = 0; i < g.size(); ++i) g[i] = uniform(rng, b.lower[i], b.upper[i] + 1e-300);
  return g;
}

Bounds wide_bounds() {
  const auto n = static_cast<Eigen::Index>(Mlp::parameter_count(kObservations, {8}, kActions));
  return {Vector::Constant(n, -5.0), Vector::Constant(n, 5.0)};
}

// `count` rollouts of 100 steps, every third one terminated.
void fill(PolicyGradientLearner& learner, const ToyTask& task, int count, std::uint64_t seed) {
  Rng rng(seed);
  for (int i = 0; i < count; ++i) learner.add(task.rollout(rng, 100, i % 3 == 0));
}

std::unique_ptr<PolicyGradientLearner> make(const PolicyGradientConfig& config, std::uint64_t seed,
                                            const Vector& actor = random_actor(1)) {
  return make_policy_gradient_learner(config, small_policy(), actor, seed);
}

bool same_bits(const Vector& a, const Vector& b) {
  return a.size() == b.size() && std::equal(a.data(), a.data() + a.size(), b.data());
}

// Runs `learner` through one generation's calls and returns everything it produced.
struct Outcome {
  TrainingStats stats;
  Vector improved;
  Vector greedy;
};
Outcome one_generation(PolicyGradientLearner& learner, const Vector& parent) {
  Outcome o;
  o.stats = learner.train();
  o.improved = learner.improve(parent, wide_bounds());
  o.greedy = learner.greedy_actor();
  return o;
}

void expect_same(const Outcome& a, const Outcome& b) {
  EXPECT_EQ(a.stats.critic_steps, b.stats.critic_steps);
  EXPECT_EQ(a.stats.first_critic_loss, b.stats.first_critic_loss);
  EXPECT_EQ(a.stats.last_critic_loss, b.stats.last_critic_loss);
  EXPECT_EQ(a.stats.greedy_actor_value, b.stats.greedy_actor_value);
  EXPECT_TRUE(same_bits(a.improved, b.improved));
  EXPECT_TRUE(same_bits(a.greedy, b.greedy));
}

TEST(PolicyGradient, CriticLossFallsOnAFixedBuffer) {
  const ToyTask task;
  auto learner = make(small_config(), 11);
  fill(*learner, task, 30, 1);
  ASSERT_EQ(learner->buffer_size(), 3000u);
  const TrainingStats stats = learner->train();
  EXPECT_EQ(stats.critic_steps, 300u);
  ASSERT_GT(stats.first_critic_loss, 0.0);
  EXPECT_LT(stats.last_critic_loss, 0.5 * stats.first_critic_loss)
      << "critic loss " << stats.first_critic_loss << " -> " << stats.last_critic_loss;
}

TEST(PolicyGradient, PolicyGradientStepRaisesTheCriticsValue) {
  const ToyTask task;
  PolicyGradientConfig config = small_config();
  config.pg_training_steps = 100;
  auto learner = make(config, 12);
  fill(*learner, task, 30, 2);
  for (int generation = 0; generation < 4; ++generation) learner->train();
  const Vector parent = random_actor(5);
  const Vector child = learner->improve(parent, wide_bounds());
  const double before = learner->critic_value(parent, 3000);
  const double after = learner->critic_value(child, 3000);
  EXPECT_GT(after, before + 0.1 * std::abs(before)) << "critic value " << before << " -> " << after;
  // The critic is right about it: the child's actions are closer to the best ones.
  EXPECT_GT(true_value(task, child), true_value(task, parent) + 0.05);
  // The greedy actor climbed the same critic during training.
  EXPECT_GT(learner->critic_value(learner->greedy_actor(), 3000), learner->critic_value(random_actor(1), 3000));
}

TEST(PolicyGradient, SameSeedAndCallsGiveTheSameBits) {
  const ToyTask task;
  auto a = make(small_config(), 21);
  auto b = make(small_config(), 21);
  auto other = make(small_config(), 22);
  for (auto* learner : {a.get(), b.get(), other.get()}) fill(*learner, task, 20, 3);
  const Vector parent = random_actor(6);
  const Outcome first = one_generation(*a, parent);
  const Outcome second = one_generation(*b, parent);
  expect_same(first, second);
  EXPECT_EQ(a->critic_value(parent, 500), b->critic_value(parent, 500));
  const Outcome different = one_generation(*other, parent);
  EXPECT_FALSE(same_bits(first.improved, different.improved));
  EXPECT_FALSE(same_bits(first.greedy, different.greedy));
  EXPECT_NE(first.stats.last_critic_loss, different.stats.last_critic_loss);
}

double largest_difference(const Vector& a, const Vector& b) { return (a - b).cwiseAbs().maxCoeff(); }

// Sizes large enough for OpenBLAS and torch to use their threads. A thread count gives the
// same bits every time; two counts agree only to float rounding (Debian's OpenBLAS follows
// torch's OpenMP thread count and its threaded sgemm sums in another order).
TEST(PolicyGradient, ThreadCountsAgreeToRounding) {
  const ToyTask task;
  PolicyGradientConfig config = small_config();
  config.batch_size = 256;
  config.critic_hidden_layers = {128, 128};
  config.critic_training_steps = 6;
  config.pg_training_steps = 3;
  const Vector parent = random_actor(7);
  auto run = [&](int threads) {
    config.threads = static_cast<std::uint64_t>(threads);
    auto learner = make(config, 31);
    fill(*learner, task, 10, 4);
    return one_generation(*learner, parent);
  };
  const Outcome two = run(2);
  expect_same(two, run(2));
  const Outcome one = run(1);  // last: leaves torch single-threaded for the tests that follow
  EXPECT_NEAR(one.stats.last_critic_loss, two.stats.last_critic_loss, 1e-5 * std::abs(one.stats.last_critic_loss));
  EXPECT_LT(largest_difference(one.improved, two.improved), 1e-5);
  EXPECT_LT(largest_difference(one.greedy, two.greedy), 1e-5);
}

TEST(PolicyGradient, CheckpointRoundTripContinuesBitForBit) {
  const ToyTask task;
  PolicyGradientConfig config = small_config();
  config.replay_buffer_size = 2500;   // the 3000 transitions wrap around the ring
  config.critic_training_steps = 51;  // odd: the restored learner resumes mid policy_delay
  auto original = make(config, 41);
  fill(*original, task, 30, 5);
  const Vector parent = random_actor(8);
  one_generation(*original, parent);
  std::stringstream state;
  original->write_state(state);
  const std::string bytes = state.str();

  auto restored = make(config, 999, random_actor(2));  // other seed and actor: the state overrides both
  std::istringstream in(bytes);
  restored->read_state(in);
  EXPECT_EQ(restored->buffer_size(), 2500u);
  EXPECT_TRUE(same_bits(restored->greedy_actor(), original->greedy_actor()));
  for (int generation = 0; generation < 2; ++generation) {
    Rng rng(50 + generation);
    const Trajectory t = task.rollout(rng, 100, false);
    original->add(t);
    restored->add(t);
    expect_same(one_generation(*original, parent), one_generation(*restored, parent));
  }
  EXPECT_EQ(original->critic_value(parent, 2500), restored->critic_value(parent, 2500));

  // A learner that never trained (no Adam moments yet, empty buffer) round-trips too.
  auto fresh = make(config, 44);
  std::stringstream fresh_state;
  fresh->write_state(fresh_state);
  auto copy = make(config, 45, random_actor(3));
  copy->read_state(fresh_state);
  EXPECT_EQ(copy->buffer_size(), 0u);
  fill(*fresh, task, 3, 10);
  fill(*copy, task, 3, 10);
  expect_same(one_generation(*fresh, parent), one_generation(*copy, parent));
}

TEST(PolicyGradient, TruncatedOrDamagedStateThrowsAndChangesNothing) {
  const ToyTask task;
  PolicyGradientConfig config = small_config();
  config.critic_training_steps = 10;
  auto original = make(config, 42);
  fill(*original, task, 10, 6);
  original->train();
  std::stringstream state;
  original->write_state(state);
  const std::string bytes = state.str();

  auto learner = make(config, 43);
  auto twin = make(config, 43);
  for (std::size_t cut : {std::size_t{0}, std::size_t{10}, bytes.size() / 2, bytes.size() - 1}) {
    std::istringstream in(bytes.substr(0, cut));
    EXPECT_THROW(learner->read_state(in), std::runtime_error) << "cut at " << cut;
  }
  std::string damaged = bytes;
  damaged[10] = static_cast<char>(damaged[10] ^ 0x55);  // inside the leading tag
  std::istringstream damaged_in(damaged);
  try {
    learner->read_state(damaged_in);
    ADD_FAILURE() << "a damaged state was accepted";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("checkpoint is damaged"), std::string::npos) << e.what();
  }
  // A learner of another shape refuses the state.
  PolicyGradientConfig wider = config;
  wider.critic_hidden_layers = {32, 16};
  auto other_shape = make(wider, 43);
  std::istringstream whole(bytes);
  EXPECT_THROW(other_shape->read_state(whole), std::runtime_error);

  // The failed reads left `learner` as made: it behaves like its untouched twin.
  EXPECT_EQ(learner->buffer_size(), 0u);
  fill(*learner, task, 10, 7);
  fill(*twin, task, 10, 7);
  const Vector parent = random_actor(9);
  expect_same(one_generation(*learner, parent), one_generation(*twin, parent));
}

TEST(PolicyGradient, ActorNetworkMatchesTheTaskMlp) {
  const Vector genotype = random_actor(10) + Vector::Constant(random_actor(10).size(), 0.05);  // non-zero biases
  // ReLU hidden layers and a tanh output (the tasks' default, QDax's MLP), and tanh everywhere;
  // two hidden layers too, so a ReLU feeds a ReLU.
  for (const PolicySpec& policy : {small_policy(), PolicySpec{kObservations, kActions, {8}, HiddenActivation::kTanh},
                                   PolicySpec{kObservations, kActions, {6, 4}, HiddenActivation::kRelu}}) {
    SCOPED_TRACE(policy.hidden_layers.size() == 2                      ? "relu, two layers"
                 : policy.hidden_activation == HiddenActivation::kRelu ? "relu"
                                                                       : "tanh");
    Mlp mlp(policy.observation_size, policy.hidden_layers, policy.action_size, policy.hidden_activation);
    const Vector g = policy.hidden_layers.size() == 2
                         ? Vector(Vector::LinSpaced(static_cast<Eigen::Index>(mlp.parameter_count()), -0.9, 0.8))
                         : genotype;
    mlp.set_parameters(g);
    Rng rng(11);
    std::vector<float> observations(200 * kObservations);
    for (float& x : observations) x = static_cast<float>(uniform(rng, -2.0, 2.0));
    const std::vector<float> actions = pg::actor_actions(policy, g, observations);
    ASSERT_EQ(actions.size(), 200u * kActions);
    double worst = 0.0;
    for (std::size_t k = 0; k < 200; ++k) {
      double input[kObservations];
      for (int j = 0; j < kObservations; ++j) input[j] = observations[k * kObservations + j];
      double expected[kActions];
      mlp.forward(input, expected);
      for (int i = 0; i < kActions; ++i) worst = std::max(worst, std::abs(expected[i] - actions[k * kActions + i]));
    }
    EXPECT_LT(worst, 1e-5);
    EXPECT_GT(worst, 0.0);  // float32 networks: the check compares two computations
  }
  const PolicySpec policy = small_policy();

  // Genotype -> greedy actor -> genotype rounds to float, nothing more.
  auto learner = make(small_config(), 12, genotype);
  const Vector back = learner->greedy_actor();
  ASSERT_EQ(back.size(), genotype.size());
  for (Eigen::Index i = 0; i < genotype.size(); ++i)
    EXPECT_EQ(back[i], static_cast<double>(static_cast<float>(genotype[i])));

  // No policy-gradient step: the parent comes back exactly, clipped.
  PolicyGradientConfig no_steps = small_config();
  no_steps.pg_training_steps = 0;
  auto idle = make(no_steps, 13);
  fill(*idle, ToyTask(), 1, 8);
  Bounds narrow = wide_bounds();
  narrow.lower.setConstant(-0.1);
  narrow.upper.setConstant(0.1);
  EXPECT_TRUE(same_bits(idle->improve(genotype, wide_bounds()), genotype));
  EXPECT_TRUE(same_bits(idle->improve(genotype, narrow), narrow.clip(genotype)));
}

void expect_invalid(const PolicyGradientConfig& config, const PolicySpec& policy, const Vector& actor,
                    const std::vector<std::string>& fragments) {
  try {
    make_policy_gradient_learner(config, policy, actor, 1);
    ADD_FAILURE() << "accepted; expected an error mentioning " << fragments.front();
  } catch (const std::invalid_argument& e) {
    for (const std::string& f : fragments)
      EXPECT_NE(std::string(e.what()).find(f), std::string::npos) << e.what() << " lacks " << f;
  }
}

TEST(PolicyGradient, RejectsNonsense) {
  const Vector actor = random_actor(1);
  const std::string prefix = "config key 'algorithm.variation.policy_gradient.";
  expect_invalid(small_config(), PolicySpec{}, actor, {"task has no neural-network policy"});
  expect_invalid(small_config(), small_policy(), Vector::Zero(7), {"7", std::to_string(actor.size())});
  auto bad = [&](auto change, const std::string& key) {
    PolicyGradientConfig c = small_config();
    change(c);
    expect_invalid(c, small_policy(), actor, {prefix + key + "'"});
  };
  bad([](PolicyGradientConfig& c) { c.batch_size = 0; }, "batch_size");
  bad([](PolicyGradientConfig& c) { c.replay_buffer_size = 10; }, "replay_buffer_size");
  bad([](PolicyGradientConfig& c) { c.critic_hidden_layers = {32, 0}; }, "critic_hidden_layers");
  bad([](PolicyGradientConfig& c) { c.critic_learning_rate = 0.0; }, "critic_learning_rate");
  bad([](PolicyGradientConfig& c) { c.policy_learning_rate = std::nan(""); }, "policy_learning_rate");
  bad([](PolicyGradientConfig& c) { c.discount = 1.5; }, "discount");
  bad([](PolicyGradientConfig& c) { c.soft_tau_update = -0.1; }, "soft_tau_update");
  bad([](PolicyGradientConfig& c) { c.noise_clip = -1.0; }, "noise_clip");
  bad([](PolicyGradientConfig& c) { c.policy_delay = 0; }, "policy_delay");
  bad([](PolicyGradientConfig& c) { c.threads = 0; }, "threads");
  // A parent of the wrong size is refused too.
  auto learner = make(small_config(), 1);
  EXPECT_THROW(learner->improve(Vector::Zero(3), wide_bounds()), std::invalid_argument);
  EXPECT_THROW(learner->critic_value(Vector::Zero(3), 10), std::invalid_argument);
}

// The learner is a plugin (core/policy_gradient_plugin.hpp): a library that cannot be loaded is
// an error naming the configuration key, the library and the attempt, and a later call with the
// library findable again works (nothing failed is cached).
TEST(PolicyGradient, AMissingLibraryNamesTheKeyAndThePath) {
  const Vector actor = random_actor(1);
  const std::string missing = "/nonexistent/libextract_qd_pg.so";
  ASSERT_EQ(setenv("EXTRACT_QD_PG_LIBRARY", missing.c_str(), 1), 0);
  try {
    make_policy_gradient_learner(small_config(), small_policy(), actor, 1);
    ADD_FAILURE() << "made a learner from " << missing;
  } catch (const std::runtime_error& e) {
    const std::string what = e.what();
    for (const std::string& f : {std::string("config key 'algorithm.variation.type': pga needs libextract_qd_pg.so"),
                                 missing, std::string("EXTRACT_QD_PG_LIBRARY")})
      EXPECT_NE(what.find(f), std::string::npos) << what << " lacks " << f;
  }
  ASSERT_EQ(unsetenv("EXTRACT_QD_PG_LIBRARY"), 0);
  EXPECT_NE(make_policy_gradient_learner(small_config(), small_policy(), actor, 1), nullptr);
}

TEST(PolicyGradient, RingBufferKeepsTheNewestTransitions) {
  const ToyTask task;
  PolicyGradientConfig config = small_config();
  config.batch_size = 10;
  config.replay_buffer_size = 100;
  config.critic_training_steps = 5;
  Rng rng(12);
  const Trajectory first = task.rollout(rng, 50, false);
  const Trajectory second = task.rollout(rng, 50, true);
  const Trajectory third = task.rollout(rng, 50, false);
  auto wrapped = make(config, 51);    // first, second, third: the third overwrites the first
  auto direct = make(config, 51);     // third, second: the same rows in the same places
  auto unwrapped = make(config, 51);  // first, second
  for (const Trajectory* t : {&first, &second, &third}) wrapped->add(*t);
  for (const Trajectory* t : {&third, &second}) direct->add(*t);
  for (const Trajectory* t : {&first, &second}) unwrapped->add(*t);
  EXPECT_EQ(wrapped->buffer_size(), 100u);
  EXPECT_EQ(direct->buffer_size(), 100u);
  const Vector probe = random_actor(13);
  EXPECT_EQ(wrapped->critic_value(probe, 50), direct->critic_value(probe, 50));
  EXPECT_NE(wrapped->critic_value(probe, 50), unwrapped->critic_value(probe, 50));
  const Vector parent = random_actor(14);
  expect_same(one_generation(*wrapped, parent), one_generation(*direct, parent));
  for (int i = 0; i < 5; ++i) wrapped->add(third);
  EXPECT_EQ(wrapped->buffer_size(), 100u);
}

TEST(PolicyGradient, NothingHappensBeforeABatchIsBuffered) {
  const ToyTask task;
  PolicyGradientConfig config = small_config();
  config.critic_training_steps = 4;
  const Vector initial = random_actor(15);
  auto learner = make(config, 61, initial);
  EXPECT_TRUE(std::isnan(learner->critic_value(initial, 10)));  // nothing to average over
  Rng rng(13);
  learner->add(task.rollout(rng, 63, true));
  ASSERT_EQ(learner->buffer_size(), 63u);
  const Vector greedy = learner->greedy_actor();
  const TrainingStats idle = learner->train();
  EXPECT_EQ(idle.critic_steps, 0u);
  EXPECT_EQ(idle.first_critic_loss, 0.0);
  EXPECT_TRUE(same_bits(learner->greedy_actor(), greedy));
  const Vector parent = random_actor(16);
  EXPECT_TRUE(same_bits(learner->improve(parent, wide_bounds()), parent));

  learner->add(task.rollout(rng, 1, false));  // the 64th transition: a full batch
  const TrainingStats busy = learner->train();
  EXPECT_EQ(busy.critic_steps, 4u);
  EXPECT_GT(busy.first_critic_loss, 0.0);
  EXPECT_FALSE(same_bits(learner->greedy_actor(), greedy));
  EXPECT_FALSE(same_bits(learner->improve(parent, wide_bounds()), parent));
}

}  // namespace
}  // namespace eqd
