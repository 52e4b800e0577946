// Hexapod task: controller mapping, direction error, configuration keys, rollouts on both
// simulators (standing still, determinism, bounds), the noise model, budget refusal and wiring.
#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <stdexcept>
#include <string>

#include "extract_qd/runner/experiment.hpp"
#include "extract_qd/tasks/hexapod/hexapod.hpp"

namespace eqd {
namespace {

#define EXPECT_THROW_NAMING(statement, text)                                                  \
  do {                                                                                        \
    try {                                                                                     \
      statement;                                                                              \
      ADD_FAILURE() << "no exception; expected one naming '" << (text) << "'";                \
    } catch (const std::invalid_argument& e) {                                                \
      EXPECT_NE(std::string(e.what()).find(text), std::string::npos) << "message: " << e.what(); \
    }                                                                                         \
  } while (0)

HexapodConfig config(const std::string& yaml) {
  return HexapodConfig::from_yaml(YAML::Load("{name: hexapod, " + yaml + "}"), "task");
}

Vector random_genes(std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  Vector g(24);
  for (Eigen::Index i = 0; i < g.size(); ++i) g[i] = u(rng);
  return g;
}

TEST(HexapodController, MapsGenesAsTheAuthorsCode) {
  double g[24];
  for (int i = 0; i < 24; ++i) g[i] = 0.05 * (i + 1) - 0.6;
  double t[18];
  for (std::uint64_t k : {0u, 3u, 24u, 25u, 31u}) {
    hexapod_targets(g, k, 25, t);
    for (int leg = 0; leg < 6; ++leg) {
      const double w = 2.0 * M_PI * static_cast<double>(k) / 25.0;
      EXPECT_NEAR(t[3 * leg], M_PI / 8 * g[leg] * std::sin(w + M_PI * g[6 + leg]), 1e-12);
      EXPECT_NEAR(t[3 * leg + 1], M_PI / 4 * g[12 + leg] * std::sin(w + M_PI * g[18 + leg]), 1e-12);
      EXPECT_DOUBLE_EQ(t[3 * leg + 2], -t[3 * leg + 1]);
    }
  }
  // Period 25 controller steps.
  double a[18], b[18];
  hexapod_targets(g, 7, 25, a);
  hexapod_targets(g, 32, 25, b);
  for (int j = 0; j < 18; ++j) EXPECT_NEAR(a[j], b[j], 1e-12);
}

TEST(HexapodFitness, DirectionErrorOnHandMadePoses) {
  EXPECT_DOUBLE_EQ(direction_error(1.0, 0.0, 0.0), 0.0);          // straight ahead, facing ahead
  EXPECT_NEAR(direction_error(-1.0, 0.0, 0.0), 0.0, 1e-12);       // straight back, facing ahead
  EXPECT_NEAR(direction_error(1.0, 0.0, 0.5), 0.5, 1e-12);        // straight ahead, turned
  EXPECT_NEAR(direction_error(1.0, 0.0, -M_PI), M_PI, 1e-12);     // facing backwards
  // Quarter circle of radius 1 to the left: ends at (1, 1) heading +y (pi/2).
  EXPECT_NEAR(direction_error(1.0, 1.0, M_PI / 2), 0.0, 1e-12);
  EXPECT_NEAR(direction_error(1.0, 1.0, 0.0), M_PI / 2, 1e-12);
  // Half circle: ends at (0, 2) heading -x; yaw pi and -pi are the same heading.
  EXPECT_NEAR(direction_error(0.0, 2.0, M_PI), 0.0, 1e-12);
  EXPECT_NEAR(direction_error(0.0, 2.0, -M_PI), 0.0, 1e-12);
  // Mirror to the right: (1, -1) heading -pi/2.
  EXPECT_NEAR(direction_error(1.0, -1.0, -M_PI / 2), 0.0, 1e-12);
  // Wrapping: desired 2 atan2(1, -1) = 3 pi/2 = -pi/2.
  EXPECT_NEAR(direction_error(-1.0, 1.0, -M_PI / 2), 0.0, 1e-12);
  // Did not move (closer than 1 cm): the desired heading is the initial one.
  EXPECT_DOUBLE_EQ(direction_error(0.0, 0.0, 0.0), 0.0);
  EXPECT_NEAR(direction_error(0.003, 0.004, 0.3), 0.3, 1e-12);
  for (double yaw = -3.1; yaw < 3.1; yaw += 0.37) {
    const double e = direction_error(0.4, -0.7, yaw);
    EXPECT_GE(e, 0.0);
    EXPECT_LE(e, M_PI);
  }
}

TEST(HexapodConfigKeys, DefaultsAndErrorsNameTheKey) {
  const HexapodConfig d = config("");
  EXPECT_EQ(d.simulator, "bullet");
  EXPECT_EQ(d.substeps(), 40u);
  EXPECT_EQ(d.controller_steps(), 75u);
  EXPECT_NEAR(d.fitness_offset, M_PI + 0.1, 1e-12);
  EXPECT_NEAR(HexapodConfig{}.fitness_offset, M_PI + 0.1, 1e-12);
  EXPECT_NEAR(config("fitness_noise: 0.2").fitness_offset, M_PI + 0.4, 1e-12);
  EXPECT_DOUBLE_EQ(config("fitness_noise: 0.2, fitness_offset: 4").fitness_offset, 4.0);
  EXPECT_THROW_NAMING(config("simulatr: mujoco"), "task.simulatr");
  EXPECT_THROW_NAMING(config("simulator: ode"), "task.simulator");
  EXPECT_THROW_NAMING(config("fitness_noise: -1"), "task.fitness_noise");
  EXPECT_THROW_NAMING(config("time_step: 0.003"), "task.control_step");
  EXPECT_THROW_NAMING(config("episode_duration: 1.01"), "task.episode_duration");
  EXPECT_THROW_NAMING(config("cells_per_dimension: 0"), "task.cells_per_dimension");
  EXPECT_THROW_NAMING(HexapodConfig::from_yaml(YAML::Load("{name: arm_fitness_noise}"), "task"), "task.name");
}

TEST(HexapodConfigKeys, TaskFileEqualsTheBuiltInDefaults) {
  const YAML::Node node = load_yaml_file(config_directory() + "/tasks/hexapod.yaml")["task"];
  const HexapodConfig f = HexapodConfig::from_yaml(node, "task");
  const HexapodConfig d = config("");
  EXPECT_EQ(f.simulator, d.simulator);
  EXPECT_EQ(f.urdf, d.urdf);
  EXPECT_DOUBLE_EQ(f.fitness_noise, d.fitness_noise);
  EXPECT_DOUBLE_EQ(f.descriptor_noise, d.descriptor_noise);
  EXPECT_DOUBLE_EQ(f.episode_duration, d.episode_duration);
  EXPECT_DOUBLE_EQ(f.time_step, d.time_step);
  EXPECT_DOUBLE_EQ(f.control_step, d.control_step);
  EXPECT_EQ(f.gait_period_steps, d.gait_period_steps);
  EXPECT_DOUBLE_EQ(f.position_gain, d.position_gain);
  EXPECT_DOUBLE_EQ(f.velocity_gain, d.velocity_gain);
  EXPECT_DOUBLE_EQ(f.friction, d.friction);
  EXPECT_DOUBLE_EQ(f.position_range, d.position_range);
  EXPECT_EQ(f.cells_per_dimension, d.cells_per_dimension);
  EXPECT_NEAR(f.fitness_offset, d.fitness_offset, 1e-15);
  EXPECT_EQ(node.size(), 15u);
}

class HexapodBackends : public ::testing::TestWithParam<const char*> {};

TEST_P(HexapodBackends, ZeroAmplitudeStandsStill) {
  const HexapodTask task(config(std::string("simulator: ") + GetParam()));
  double genes[24];
  for (int i = 0; i < 24; ++i) genes[i] = (i >= 6 && i < 12) || i >= 18 ? 0.7 : 0.0;  // phases do not matter
  const HexapodOutcome o = task.make_simulator()->rollout(genes);
  ASSERT_TRUE(o.ok) << o.error;
  EXPECT_NEAR(o.x, 0.0, 0.005);
  EXPECT_NEAR(o.y, 0.0, 0.005);
  EXPECT_NEAR(o.yaw, 0.0, 0.01);
  EXPECT_NEAR(o.z, 0.115, 0.01);  // standing on its feet
}

TEST_P(HexapodBackends, RolloutsAreDeterministicPerWorkerAndAcrossWorkers) {
  const HexapodTask task(config(std::string("simulator: ") + GetParam() + ", episode_duration: 0.8"));
  auto a = task.make_worker();
  auto b = task.make_worker();
  const Vector g1 = random_genes(1);
  const Vector g2 = random_genes(2);
  const EvaluationResult first = a->evaluate(1, g1, 3, 99);
  const EvaluationResult other = a->evaluate(2, g2, 3, 99);  // a different rollout in between
  const EvaluationResult again = a->evaluate(1, g1, 3, 99);
  const EvaluationResult elsewhere = b->evaluate(1, g1, 3, 99);
  ASSERT_TRUE(first.ok) << first.error;
  ASSERT_TRUE(other.ok) << other.error;
  EXPECT_EQ(first.fitness, again.fitness);  // bit for bit
  EXPECT_EQ(first.descriptors, again.descriptors);
  EXPECT_EQ(first.fitness, elsewhere.fitness);
  EXPECT_EQ(first.descriptors, elsewhere.descriptors);
  EXPECT_NE(first.descriptors, other.descriptors);
  // Another seed changes the noise only.
  const EvaluationResult reseeded = a->evaluate(1, g1, 3, 100);
  EXPECT_NE(first.fitness, reseeded.fitness);
}

TEST_P(HexapodBackends, NoiseFreeDescriptorIsInBoundsAndFitnessIsMinusTheError) {
  const HexapodTask task(config(std::string("simulator: ") + GetParam() +
                                ", fitness_noise: 0, descriptor_noise: 0, episode_duration: 1.0"));
  auto worker = task.make_worker();
  auto sim = task.make_simulator();
  for (std::uint64_t seed : {3u, 4u}) {
    const Vector g = random_genes(seed);
    const EvaluationResult r = worker->evaluate(seed, g, 2, 5);
    ASSERT_TRUE(r.ok) << r.error;
    ASSERT_EQ(r.fitness.size(), 2u);
    ASSERT_EQ(r.descriptors.size(), 4u);
    EXPECT_EQ(r.fitness[0], r.fitness[1]);
    for (double d : r.descriptors) {
      EXPECT_GE(d, 0.0);
      EXPECT_LE(d, 1.0);
    }
    const HexapodOutcome o = sim->rollout(g.data());
    EXPECT_DOUBLE_EQ(r.fitness[0], -direction_error(o.x, o.y, o.yaw));
    EXPECT_DOUBLE_EQ(r.descriptors[0], (o.x + 0.75) / 1.5);  // position_range 0.75 m
    EXPECT_DOUBLE_EQ(r.descriptors[1], (o.y + 0.75) / 1.5);
    EXPECT_LE(r.fitness[0], 0.0);
    EXPECT_GE(r.fitness[0], -M_PI);
  }
}

TEST_P(HexapodBackends, UnstablePhysicsFailsWithAReasonInsteadOfThrowing) {
  // A 20 ms step with stiff servos blows up on both simulators.
  const HexapodTask task(config(std::string("simulator: ") + GetParam() +
                                ", time_step: 0.02, position_gain: 5000, velocity_gain: 50, episode_duration: 1.0"));
  const EvaluationResult r = task.make_worker()->evaluate(4, random_genes(7), 2, 1);
  EXPECT_FALSE(r.ok);
  EXPECT_NE(r.error.find("unstable simulation"), std::string::npos) << r.error;
  EXPECT_TRUE(r.fitness.empty());
}

INSTANTIATE_TEST_SUITE_P(BulletAndMujoco, HexapodBackends, ::testing::Values("bullet", "mujoco"));

TEST(HexapodNoise, GaussianWithTheConfiguredSigmas) {
  const HexapodTask noisy(config("episode_duration: 0.04, fitness_noise: 0.05, descriptor_noise: 0.05"));
  const EvaluationResult r = noisy.make_worker()->evaluate(1, random_genes(6), 4000, 1234);
  ASSERT_TRUE(r.ok) << r.error;
  const HexapodTask quiet(config("episode_duration: 0.04, fitness_noise: 0, descriptor_noise: 0"));
  const EvaluationResult q = quiet.make_worker()->evaluate(1, random_genes(6), 1, 1234);
  const double truth[3] = {q.fitness[0], q.descriptors[0], q.descriptors[1]};
  for (int dim = 0; dim < 3; ++dim) {
    double sum = 0, sq = 0;
    for (std::size_t s = 0; s < 4000; ++s) {
      const double v = (dim == 0 ? r.fitness[s] : r.descriptors[2 * s + static_cast<std::size_t>(dim - 1)]) - truth[dim];
      sum += v;
      sq += v * v;
    }
    const double mean = sum / 4000, sd = std::sqrt(sq / 4000 - mean * mean);
    EXPECT_NEAR(mean, 0.0, 0.004) << "dimension " << dim;  // 5 standard errors
    EXPECT_NEAR(sd, 0.05, 0.003) << "dimension " << dim;
  }
  // Sample s depends only on (job seed, s): a longer job starts with the same samples.
  const EvaluationResult shorter = noisy.make_worker()->evaluate(1, random_genes(6), 10, 1234);
  for (std::size_t s = 0; s < 10; ++s) EXPECT_EQ(shorter.fitness[s], r.fitness[s]);
  // Sigma 0: every sample equals the noise-free value.
  const EvaluationResult z = quiet.make_worker()->evaluate(1, random_genes(6), 50, 1234);
  for (std::size_t s = 0; s < 50; ++s) {
    EXPECT_EQ(z.fitness[s], truth[0]);
    EXPECT_EQ(z.descriptors[2 * s], truth[1]);
    EXPECT_EQ(z.descriptors[2 * s + 1], truth[2]);
  }
}

TEST(HexapodWorker, BadGenotypesFailWithoutThrowing) {
  const HexapodTask task(config("episode_duration: 0.04"));
  auto w = task.make_worker();
  EvaluationResult r = w->evaluate(7, Vector::Zero(23), 1, 1);
  EXPECT_FALSE(r.ok);
  EXPECT_EQ(r.job_id, 7u);
  EXPECT_NE(r.error.find("24"), std::string::npos);
  Vector g = Vector::Zero(24);
  g[3] = std::nan("");
  r = w->evaluate(8, g, 1, 1);
  EXPECT_FALSE(r.ok);
  EXPECT_NE(r.error.find("non-finite"), std::string::npos);
  // Out-of-bounds genes are clipped to [-1, 1], as variation would.
  const EvaluationResult big = w->evaluate(9, Vector::Constant(24, 5.0), 1, 1);
  const EvaluationResult one = w->evaluate(9, Vector::Constant(24, 1.0), 1, 1);
  ASSERT_TRUE(big.ok);
  EXPECT_EQ(big.fitness, one.fitness);
}

TEST(HexapodExperiment, ArchiveSamplingIsRefusedAtS1024) {
  EXPECT_THROW_NAMING(compose_experiment({"hexapod", "as", "", {}}), "2048");
  try {
    compose_experiment({"hexapod", "as", "", {}});
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("sampling_size 1024"), std::string::npos) << e.what();
  }
  // EME and ME fit: 256 extracts + 384 offspring x 2, and 1024 offspring.
  const Experiment eme = compose_experiment({"hexapod", "eme", "", {}});
  EXPECT_EQ(eme.task->spec().cells_per_dimension, (std::vector<int>{32, 32}));
  EXPECT_FALSE(eme.task->has_ground_truth());
  EXPECT_NO_THROW(compose_experiment({"hexapod", "me", "", {"task.simulator=mujoco"}}));
}

TEST(HexapodExperiment, RunsInProcessOnBothSimulatorsWithReevaluatedArchives) {
  for (const char* simulator : {"bullet", "mujoco"}) {
    SCOPED_TRACE(simulator);
    const Experiment e = compose_experiment(
        {"hexapod", "eme", "",
         {std::string("task.simulator=") + simulator, "task.episode_duration=0.2", "algorithm.sampling_size=16",
          "run.generations=2", "run.reevaluations=4", "run.seed=3"}});
    ExtractQD algorithm(e.algorithm, e.task->spec(), e.run.seed);
    Evaluator evaluator(e.task, 2);
    const RunOutput out = run_in_process(e, algorithm, evaluator);
    EXPECT_EQ(out.rejected_results, 0u);
    EXPECT_GT(out.corrected.qd_score, 0.0);
    EXPECT_EQ(algorithm.generation(), 2u);
    EXPECT_GT(algorithm.evaluations(), 0u);
    EXPECT_LE(algorithm.evaluations(), 32u);  // at most S per generation
    EXPECT_FALSE(out.corrected.elites.empty());
  }
}

}  // namespace
}  // namespace eqd
