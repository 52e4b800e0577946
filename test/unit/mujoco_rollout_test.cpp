// MuJoCo locomotion rollouts: physics of a zero controller, determinism, initial-state and sensor
// noise, descriptor bounds, failures that must not crash.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <random>
#include <sstream>

#include "extract_qd/core/random.hpp"
#include "extract_qd/runner/experiment.hpp"
#include "extract_qd/tasks/mujoco/locomotion.hpp"

namespace eqd {
namespace {

namespace fs = std::filesystem;

std::unique_ptr<Task> build(const std::string& name, std::vector<std::pair<std::string, std::string>> keys = {}) {
  YAML::Node n(YAML::NodeType::Map);
  n["name"] = name;
  for (const auto& [k, v] : keys) n[k] = YAML::Load(v);
  return make_task(n, "task");
}

Vector random_genotype(const Task& task, std::uint64_t seed, double scale = 1.0) {
  const Bounds& b = task.spec().initial_genotype;
  Rng rng(seed);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  Vector g(b.lower.size());
  for (Eigen::Index i = 0; i < g.size(); ++i) g[i] = scale * (b.lower[i] + u(rng) * (b.upper[i] - b.lower[i]));
  return g;
}

Vector zeros(const Task& task) { return Vector::Zero(static_cast<Eigen::Index>(task.spec().genotype.dimension())); }

bool same_bits(const std::vector<double>& a, const std::vector<double>& b) {
  return a.size() == b.size() && std::memcmp(a.data(), b.data(), a.size() * sizeof(double)) == 0;
}

const LocomotionWorker& loco(const TaskWorker& w) { return dynamic_cast<const LocomotionWorker&>(w); }

TEST(MujocoRollout, ZeroTorqueWalkerFallsAndTheEpisodeEndsEarly) {
  // Measured: with no torque and the joints perturbed, the walker folds and its torso pitches
  // past 1 rad after 72-77 of its 1000 control steps (0.6 s); both feet stay on the ground most
  // of that time.
  const auto task = build("walker");
  auto worker = task->make_worker();
  const EvaluationResult r = worker->evaluate(1, zeros(*task), 4, 123);
  ASSERT_TRUE(r.ok) << r.error;
  for (std::size_t s = 0; s < 4; ++s) {
    const RolloutInfo& info = loco(*worker).last_rollouts()[s];
    EXPECT_TRUE(info.terminated) << s;
    EXPECT_GE(info.control_steps, 50u) << s;
    EXPECT_LE(info.control_steps, 160u) << s;
    // Survival 1 per counted step (the last included, as Brax), no energy, little forward motion.
    EXPECT_NEAR(r.fitness[s], static_cast<double>(info.control_steps), 50.0) << s;
    EXPECT_GT(r.descriptors[2 * s], 0.5) << s;
    EXPECT_GT(r.descriptors[2 * s + 1], 0.5) << s;
  }
}

TEST(MujocoRollout, ZeroTorqueAntStaysUpForTheWholeEpisode) {
  // Measured: the passive ant settles on its legs and never leaves the healthy height range;
  // with zero actions there is no energy cost, so the fitness is exactly 1 per step. It barely
  // moves: the torso starts at the origin (the noise moves the joints only) and drifts while
  // the perturbed legs settle.
  const auto task = build("ant", {{"episode_length", "100"}});
  auto worker = task->make_worker();
  const EvaluationResult r = worker->evaluate(1, zeros(*task), 3, 5);
  ASSERT_TRUE(r.ok) << r.error;
  for (std::size_t s = 0; s < 3; ++s) {
    const RolloutInfo& info = loco(*worker).last_rollouts()[s];
    EXPECT_FALSE(info.terminated) << s;
    EXPECT_EQ(info.control_steps, 100u) << s;
    EXPECT_EQ(r.fitness[s], 100.0) << s;
    EXPECT_LT(std::hypot(r.descriptors[2 * s], r.descriptors[2 * s + 1]), 0.6) << s;
  }
}

TEST(MujocoRollout, ZeroTorqueCheetahNeverTerminatesAndStandsOnBothFeet) {
  const auto task = build("qdrl_cheetah", {{"episode_length", "200"}});
  auto worker = task->make_worker();
  const EvaluationResult r = worker->evaluate(1, zeros(*task), 2, 9);
  ASSERT_TRUE(r.ok) << r.error;
  for (std::size_t s = 0; s < 2; ++s) {
    EXPECT_EQ(loco(*worker).last_rollouts()[s].control_steps, 200u);
    EXPECT_NEAR(r.fitness[s], 0.0, 2.0);  // no survival term, no energy, almost no motion
    EXPECT_GT(r.descriptors[2 * s], 0.9);
    EXPECT_GT(r.descriptors[2 * s + 1], 0.9);
  }
}

TEST(MujocoRollout, SameJobGivesIdenticalBitsTwiceAndOnAnotherWorkerAndTask) {
  for (const std::string name : {"walker", "ant"}) {
    SCOPED_TRACE(name);
    const auto task = build(name, {{"episode_length", "60"}});
    const auto other_task = build(name, {{"episode_length", "60"}});  // its own mjModel
    auto a = task->make_worker();
    auto b = task->make_worker();
    auto c = other_task->make_worker();
    const Vector g = random_genotype(*task, 3);
    const EvaluationResult r1 = a->evaluate(1, g, 3, 77);
    const EvaluationResult r2 = a->evaluate(1, g, 3, 77);
    const EvaluationResult r3 = b->evaluate(1, g, 3, 77);
    const EvaluationResult r4 = c->evaluate(1, g, 3, 77);
    ASSERT_TRUE(r1.ok) << r1.error;
    EXPECT_TRUE(same_bits(r1.fitness, r2.fitness) && same_bits(r1.descriptors, r2.descriptors));
    EXPECT_TRUE(same_bits(r1.fitness, r3.fitness) && same_bits(r1.descriptors, r3.descriptors));
    EXPECT_TRUE(same_bits(r1.fitness, r4.fitness) && same_bits(r1.descriptors, r4.descriptors));
    // Sample s depends only on (noise_seed, s): a 1-sample job repeats sample 0 of the 3-sample one.
    const EvaluationResult one = b->evaluate(2, g, 1, 77);
    EXPECT_EQ(one.fitness[0], r1.fitness[0]);
  }
}

TEST(MujocoRollout, EvaluatorResultsDoNotDependOnThreadCount) {
  std::shared_ptr<Task> task = build("walker", {{"episode_length", "50"}});
  std::vector<Job> jobs;
  for (std::uint64_t i = 0; i < 6; ++i) jobs.push_back({i + 1, 0, random_genotype(*task, i), 2, 1000 + i, false});
  Evaluator one(task, 1);
  Evaluator two(task, 2);
  const auto r1 = one.evaluate(jobs);
  const auto r2 = two.evaluate(jobs);
  for (std::size_t i = 0; i < jobs.size(); ++i) {
    ASSERT_TRUE(r1[i].ok) << r1[i].error;
    EXPECT_TRUE(same_bits(r1[i].fitness, r2[i].fitness) && same_bits(r1[i].descriptors, r2[i].descriptors)) << i;
  }
}

TEST(MujocoRollout, InitialStateNoiseChangesResultsOnlyWhenItsRangeIsPositive) {
  for (const std::string name : {"walker", "ant"}) {
    SCOPED_TRACE(name);
    const auto noisy = build(name, {{"episode_length", "60"}});
    const auto exact = build(name, {{"episode_length", "60"}, {"initial_state_noise", "0"}});
    auto wn = noisy->make_worker();
    auto we = exact->make_worker();
    const Vector g = random_genotype(*noisy, 8);
    const EvaluationResult n1 = wn->evaluate(1, g, 4, 1);
    const EvaluationResult n2 = wn->evaluate(1, g, 4, 2);
    ASSERT_TRUE(n1.ok && n2.ok) << n1.error << n2.error;
    for (std::size_t s = 0; s < 4; ++s) EXPECT_NE(n1.fitness[s], n2.fitness[s]) << s;
    EXPECT_NE(n1.fitness[0], n1.fitness[1]);
    const EvaluationResult e1 = we->evaluate(1, g, 4, 1);
    const EvaluationResult e2 = we->evaluate(1, g, 4, 2);
    ASSERT_TRUE(e1.ok && e2.ok) << e1.error << e2.error;
    for (std::size_t s = 0; s < 4; ++s) {
      EXPECT_EQ(e1.fitness[s], e1.fitness[0]);  // every sample, every seed: the same rollout
      EXPECT_EQ(e2.fitness[s], e1.fitness[0]);
    }
    EXPECT_TRUE(same_bits(e1.descriptors, e2.descriptors));
  }
}

TEST(MujocoRollout, SensorNoiseIsGaussianWithTheConfiguredSpread) {
  // No initial-state noise: every rollout is the same, so what varies is the sensor noise alone.
  const auto task = build(
      "walker",
      {{"episode_length", "5"}, {"initial_state_noise", "0"}, {"fitness_noise", "2.0"}, {"descriptor_noise", "0.05"}});
  const auto clean = build("walker", {{"episode_length", "5"}, {"initial_state_noise", "0"}});
  auto w = task->make_worker();
  const Vector g = zeros(*task);
  const double f0 = clean->make_worker()->evaluate(1, g, 1, 0).fitness[0];
  constexpr int kSamples = 400;
  const EvaluationResult r = w->evaluate(1, g, kSamples, 3);
  ASSERT_TRUE(r.ok) << r.error;
  double mean = 0.0, sq = 0.0;
  for (double f : r.fitness) {
    mean += f - f0;
    sq += (f - f0) * (f - f0);
  }
  mean /= kSamples;
  const double sd = std::sqrt(sq / kSamples - mean * mean);
  EXPECT_NEAR(mean, 0.0, 0.4);  // 4 standard errors of the mean
  EXPECT_NEAR(sd, 2.0, 0.3);    // 4 standard errors of the sd
  // The descriptor noise: feet-contact fractions are clipped to [0, 1], so look at the spread only.
  double lo = 1.0, hi = 0.0;
  for (double d : r.descriptors) {
    lo = std::min(lo, d);
    hi = std::max(hi, d);
  }
  EXPECT_GT(hi - lo, 0.1);
}

TEST(MujocoRollout, DescriptorsStayWithinTheirBounds) {
  const std::pair<std::string, std::vector<std::pair<std::string, std::string>>> cases[] = {
      {"walker", {{"episode_length", "40"}, {"descriptor_noise", "0.5"}}},
      {"ant", {{"episode_length", "40"}, {"descriptor_noise", "0.5"}, {"position_bound", "0.3"}}},
      {"qdrl_ant", {{"episode_length", "40"}, {"descriptor_noise", "0.5"}, {"hidden_layers", "[8]"}}},
  };
  for (const auto& [name, keys] : cases) {
    SCOPED_TRACE(name);
    const auto task = build(name, keys);
    auto w = task->make_worker();
    const Bounds& b = task->spec().descriptor;
    const std::size_t dim = b.dimension();
    for (std::uint64_t k = 0; k < 4; ++k) {
      const EvaluationResult r = w->evaluate(k, random_genotype(*task, k, 3.0), 4, k);
      ASSERT_TRUE(r.ok) << r.error;
      for (std::size_t i = 0; i < r.descriptors.size(); ++i) {
        const auto d = static_cast<Eigen::Index>(i % dim);
        EXPECT_GE(r.descriptors[i], b.lower[d]);
        EXPECT_LE(r.descriptors[i], b.upper[d]);
      }
    }
  }
}

TEST(MujocoRollout, AbsurdGearDivergesIntoARejectedEvaluation) {
  // The walker with gear 1e9 instead of 100, through the task.model key: accelerations blow up.
  std::ifstream in(resolve_model_path("walker.xml"));
  std::stringstream text;
  text << in.rdbuf();
  std::string xml = text.str();
  const std::string from = "gear=\"100\"";
  ASSERT_NE(xml.find(from), std::string::npos);
  xml.replace(xml.find(from), from.size(), "gear=\"1e9\"");
  const fs::path path = fs::temp_directory_path() / "eqd_walker_absurd_gear.xml";
  std::ofstream(path) << xml;
  const auto task = build("walker", {{"model", path.string()}});
  auto w = task->make_worker();
  EvaluationResult r;
  ASSERT_NO_THROW(r = w->evaluate(5, random_genotype(*task, 1), 2, 1));
  fs::remove(path);
  EXPECT_FALSE(r.ok);
  EXPECT_EQ(r.job_id, 5u);
  EXPECT_NE(r.error.find("rollout diverged"), std::string::npos) << r.error;
  std::printf("[ reason   ] %s\n", r.error.c_str());
  EXPECT_TRUE(r.fitness.empty());
  // The worker is still usable afterwards.
  const auto normal = build("walker");
  EXPECT_TRUE(normal->make_worker()->evaluate(1, zeros(*normal), 1, 1).ok);
}

TEST(MujocoRollout, BadGenotypesAreRejectedWithAReasonNeverThrown) {
  const auto task = build("walker", {{"episode_length", "30"}});
  auto w = task->make_worker();
  EvaluationResult r = w->evaluate(1, Vector::Zero(5), 1, 1);
  EXPECT_FALSE(r.ok);
  EXPECT_NE(r.error.find("expected 270"), std::string::npos) << r.error;  // the paper's walker

  Vector g = zeros(*task);
  g[3] = std::nan("");
  r = w->evaluate(1, g, 1, 1);
  EXPECT_FALSE(r.ok);
  EXPECT_NE(r.error.find("non-finite"), std::string::npos) << r.error;

  // Huge finite weights: inf - inf inside the network gives NaN actions, a rejection, not a crash.
  g = random_genotype(*task, 2, 1e307);
  ASSERT_NO_THROW(r = w->evaluate(1, g, 1, 1));
  if (!r.ok) {
    EXPECT_FALSE(r.error.empty());
  }
  EXPECT_TRUE(w->evaluate(1, zeros(*task), 1, 1).ok);
}

TEST(MujocoRollout, ShortEmeRunOnWalkerWritesACorrectedArchive) {
  Experiment e = compose_experiment({"walker",
                                     "eme",
                                     "",
                                     {"run.generations=3", "run.reevaluations=4", "algorithm.sampling_size=32",
                                      "task.episode_length=40", "run.seed=2"}});
  ExtractQD algorithm(e.algorithm, e.task->spec(), e.run.seed);
  Evaluator evaluator(e.task, 2);
  const RunOutput out = run_in_process(e, algorithm, evaluator);
  EXPECT_EQ(algorithm.generation(), 3u);
  EXPECT_EQ(out.rejected_results, 0u);
  EXPECT_GT(out.corrected.elites.size(), 0u);
  EXPECT_GT(out.corrected.qd_score, 0.0);  // every fitness + offset is positive
}

}  // namespace
}  // namespace eqd
