// Hexapod task: controller mapping, direction error, configuration keys, rollouts on both
// simulators (standing still, determinism, bounds), the noise model, budget refusal and wiring.
#include <gtest/gtest.h>

#include <Eigen/Geometry>

#include <algorithm>
#include <cmath>
#include <random>
#include <stdexcept>
#include <string>

#include "extract_qd/core/config_yaml.hpp"
#include "extract_qd/runner/experiment.hpp"
#include "extract_qd/tasks/hexapod/hexapod.hpp"

namespace eqd {
namespace {

#define EXPECT_THROW_NAMING(statement, text)                                                     \
  do {                                                                                           \
    try {                                                                                        \
      statement;                                                                                 \
      ADD_FAILURE() << "no exception; expected one naming '" << (text) << "'";                   \
    } catch (const std::invalid_argument& e) {                                                   \
      EXPECT_NE(std::string(e.what()).find(text), std::string::npos) << "message: " << e.what(); \
    }                                                                                            \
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
    hexapod_targets(g, k, 25, false, t);
    for (int leg = 0; leg < 6; ++leg) {
      const double w = 2.0 * M_PI * static_cast<double>(k) / 25.0;
      EXPECT_NEAR(t[3 * leg], M_PI / 8 * g[leg] * std::sin(w + M_PI * g[6 + leg]), 1e-12);
      EXPECT_NEAR(t[3 * leg + 1], M_PI / 4 * g[12 + leg] * std::sin(w + M_PI * g[18 + leg]), 1e-12);
      EXPECT_DOUBLE_EQ(t[3 * leg + 2], -t[3 * leg + 1]);
    }
  }
  // Period 25 controller steps.
  double a[18], b[18];
  hexapod_targets(g, 7, 25, false, a);
  hexapod_targets(g, 32, 25, false, b);
  for (int j = 0; j < 18; ++j) EXPECT_NEAR(a[j], b[j], 1e-12);
  // Genes within [-1, 1] never reach the clip: clipping changes nothing.
  hexapod_targets(g, 7, 25, true, b);
  for (int j = 0; j < 18; ++j) EXPECT_EQ(a[j], b[j]);
}

TEST(HexapodController, AmplitudesAboveOneFlattenTheSineAtTheBraxJointLimits) {
  // Brax's angle actuator clips its target to the joint limits, +-22.5 deg (joint 1) and +-45 deg
  // (joints 2, 3) on the authors' robot: amplitude 3 gives a clipped sine, not three times the swing.
  double g[24] = {};
  for (int leg = 0; leg < 6; ++leg) g[leg] = g[12 + leg] = 3.0;
  double clipped[18], raw[18];
  bool saturated = false, inside = false;
  for (std::uint64_t k = 0; k < 25; ++k) {
    hexapod_targets(g, k, 25, true, clipped);
    hexapod_targets(g, k, 25, false, raw);
    for (int leg = 0; leg < 6; ++leg) {
      EXPECT_DOUBLE_EQ(clipped[3 * leg], std::clamp(raw[3 * leg], -M_PI / 8, M_PI / 8));
      EXPECT_DOUBLE_EQ(clipped[3 * leg + 1], std::clamp(raw[3 * leg + 1], -M_PI / 4, M_PI / 4));
      EXPECT_DOUBLE_EQ(clipped[3 * leg + 2], -clipped[3 * leg + 1]);
    }
    saturated |= std::abs(clipped[0]) == M_PI / 8;
    inside |= std::abs(clipped[0]) > 0.0 && std::abs(clipped[0]) < M_PI / 8;
  }
  EXPECT_TRUE(saturated);
  EXPECT_TRUE(inside);  // near the zero crossings the steep sine is still inside the limits
}

// The authors' direction error (tasks/hexapod.py, HexapodAngleDiff._get_reward), transcribed
// step by step: it is what our closed form 2 atan2(y, x) must equal.
double authors_angle_error(double x, double y, double z_rot) {
  const auto wrap = [](double t) {
    for (int i = 0; i < 3; ++i) {
      if (t < -M_PI) t += 2 * M_PI;
      if (t > M_PI) t -= 2 * M_PI;
    }
    return t;
  };
  const double b = std::sqrt((x / 2) * (x / 2) + (y / 2) * (y / 2));
  const double alpha = std::atan2(y, x);
  const double a = b / std::cos(alpha);
  double beta = std::atan2(y, x - a);
  if (x < 0) beta -= M_PI;
  beta = wrap(beta);
  return std::abs(wrap(z_rot - beta));
}

TEST(HexapodFitness, DirectionErrorOnHandMadePoses) {
  EXPECT_DOUBLE_EQ(direction_error(1.0, 0.0, 0.0), 0.0);       // straight ahead, facing ahead
  EXPECT_NEAR(direction_error(-1.0, 0.0, 0.0), 0.0, 1e-12);    // straight back, facing ahead
  EXPECT_NEAR(direction_error(1.0, 0.0, 0.5), 0.5, 1e-12);     // straight ahead, turned
  EXPECT_NEAR(direction_error(1.0, 0.0, -M_PI), M_PI, 1e-12);  // facing backwards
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
  // At the origin the desired heading is 0; a millimetre away it is the arc's, as in the authors'
  // formula (no dead zone): a robot that drifts sideways while standing pays for it.
  EXPECT_DOUBLE_EQ(direction_error(0.0, 0.0, 0.3), 0.3);
  EXPECT_NEAR(direction_error(0.003, 0.004, 0.3), std::abs(0.3 - 2 * std::atan2(0.004, 0.003)), 1e-12);
  for (double yaw = -3.1; yaw < 3.1; yaw += 0.37) {
    const double e = direction_error(0.4, -0.7, yaw);
    EXPECT_GE(e, 0.0);
    EXPECT_LE(e, M_PI);
  }
}

TEST(HexapodFitness, DirectionErrorEqualsTheAuthorsFormula) {
  std::mt19937_64 rng(21);
  std::uniform_real_distribution<double> position(-2.0, 2.0), angle(-M_PI, M_PI);
  for (int i = 0; i < 2000; ++i) {
    const double x = position(rng), y = position(rng), yaw = angle(rng);
    const double ours = direction_error(x, y, yaw);
    const double theirs = authors_angle_error(x, y, yaw);
    // Equal as angles: an error of pi may come out as pi or as a rounding away from it.
    EXPECT_NEAR(std::cos(ours), std::cos(theirs), 1e-9) << x << " " << y << " " << yaw;
    EXPECT_NEAR(ours, theirs, 1e-7) << x << " " << y << " " << yaw;
  }
  EXPECT_NEAR(direction_error(-1.0, 0.0, 0.2), authors_angle_error(-1.0, 0.0, 0.2), 1e-12);
  EXPECT_NEAR(direction_error(0.0, 0.5, 1.0), authors_angle_error(0.0, 0.5, 1.0), 1e-12);
}

TEST(HexapodFitness, YawIsBraxsEulerZ) {
  // A pure yaw is read back exactly; with roll and pitch, Brax's x-y'-z'' convention.
  for (double yaw : {-2.5, -0.4, 0.0, 1.2, 3.0}) {
    const Eigen::Quaterniond q(Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()));
    EXPECT_NEAR(hexapod_yaw(q.w(), q.x(), q.y(), q.z()), yaw, 1e-12);
  }
  const Eigen::Quaterniond q = Eigen::AngleAxisd(0.3, Eigen::Vector3d::UnitX()) *
                               Eigen::AngleAxisd(-0.2, Eigen::Vector3d::UnitY()) *
                               Eigen::AngleAxisd(0.9, Eigen::Vector3d::UnitZ());
  EXPECT_NEAR(hexapod_yaw(q.w(), q.x(), q.y(), q.z()), 0.9, 1e-12);
}

TEST(HexapodConfigKeys, DefaultsAndErrorsNameTheKey) {
  const HexapodConfig d = config("");
  EXPECT_EQ(d.simulator, "bullet");
  EXPECT_EQ(d.substeps(), 20u);  // 0.02 s controller step of 1 ms physics steps
  EXPECT_EQ(d.controller_steps(), 1000u);
  EXPECT_DOUBLE_EQ(d.friction, 0.6);
  EXPECT_TRUE(d.clip_targets);
  EXPECT_TRUE(d.terminate_when_unhealthy);
  EXPECT_DOUBLE_EQ(d.fitness_offset_per_step, 3.6);
  EXPECT_THROW_NAMING(config("simulatr: mujoco"), "task.simulatr");
  EXPECT_THROW_NAMING(config("position_range: 0.75"), "task.position_range");  // the former key
  EXPECT_THROW_NAMING(config("simulator: ode"), "task.simulator");
  EXPECT_THROW_NAMING(config("fitness_noise: -1"), "task.fitness_noise");
  EXPECT_THROW_NAMING(config("time_step: 0.003"), "task.control_step");
  EXPECT_THROW_NAMING(config("episode_duration: 1.01"), "task.episode_duration");
  EXPECT_THROW_NAMING(config("cells_per_dimension: 0"), "task.cells_per_dimension");
  EXPECT_THROW_NAMING(config("clip_targets: maybe"), "task.clip_targets");
  EXPECT_THROW_NAMING(config("healthy_z_min: 0.3"), "task.healthy_z_min");
  EXPECT_THROW_NAMING(config("position_bound: 0"), "task.position_bound");
  EXPECT_THROW_NAMING(config("genotype_bound: -1"), "task.genotype_bound");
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
  EXPECT_EQ(f.clip_targets, d.clip_targets);
  EXPECT_EQ(f.terminate_when_unhealthy, d.terminate_when_unhealthy);
  EXPECT_DOUBLE_EQ(f.healthy_z_min, d.healthy_z_min);
  EXPECT_DOUBLE_EQ(f.healthy_z_max, d.healthy_z_max);
  EXPECT_DOUBLE_EQ(f.position_bound, d.position_bound);
  EXPECT_EQ(f.cells_per_dimension, d.cells_per_dimension);
  EXPECT_DOUBLE_EQ(f.genotype_bound, d.genotype_bound);
  EXPECT_DOUBLE_EQ(f.fitness_offset_per_step, d.fitness_offset_per_step);
  EXPECT_EQ(node.size(), 20u);
}

TEST(HexapodConfigKeys, SpecFollowsTheKeys) {
  const HexapodTask task(config(""));
  const TaskSpec& s = task.spec();
  EXPECT_DOUBLE_EQ(s.fitness_offset, 3.6 * 1000);            // authors: reward_offset x episode_length
  EXPECT_EQ(s.descriptor.lower, Vector::Constant(2, -2.0));  // metres
  EXPECT_EQ(s.descriptor.upper, Vector::Constant(2, 2.0));
  EXPECT_EQ(s.genotype.upper, Vector::Constant(24, 3.0));
  EXPECT_EQ(s.initial_genotype.lower, Vector::Constant(24, -1.0));
  EXPECT_EQ(s.initial_genotype.upper, Vector::Constant(24, 1.0));
  const HexapodTask narrow(
      config("genotype_bound: 0.5, position_bound: 1.5, episode_duration: 2, fitness_offset_per_step: 4"));
  EXPECT_EQ(narrow.spec().initial_genotype.upper, Vector::Constant(24, 0.5));
  EXPECT_EQ(narrow.spec().descriptor.upper, Vector::Constant(2, 1.5));
  EXPECT_DOUBLE_EQ(narrow.spec().fitness_offset, 400.0);
}

class HexapodBackends : public ::testing::TestWithParam<const char*> {};

// The fitness summed independently from the recorded per-step poses with the authors' formula.
double authors_fitness(const HexapodOutcome& o) {
  double sum = 0.0;
  for (const HexapodStep& s : o.states) sum -= authors_angle_error(s.x, s.y, s.yaw);
  return sum;
}

TEST_P(HexapodBackends, ZeroAmplitudeStandsStill) {
  const HexapodTask task(config(std::string("simulator: ") + GetParam() + ", episode_duration: 3"));
  double genes[24];
  for (int i = 0; i < 24; ++i) genes[i] = (i >= 6 && i < 12) || i >= 18 ? 0.7 : 0.0;  // phases do not matter
  const HexapodOutcome o = task.make_simulator()->rollout(genes, true);
  ASSERT_TRUE(o.ok) << o.error;
  EXPECT_NEAR(o.x, 0.0, 0.005);
  EXPECT_NEAR(o.y, 0.0, 0.005);
  EXPECT_NEAR(o.yaw, 0.0, 0.01);
  EXPECT_NEAR(o.z, 0.115, 0.01);  // standing on its feet, inside the healthy band
  EXPECT_FALSE(o.terminated);
  EXPECT_EQ(o.steps, 150u);
  ASSERT_EQ(o.states.size(), 150u);
  EXPECT_NEAR(o.fitness, authors_fitness(o), 1e-9);
}

TEST_P(HexapodBackends, FitnessIsTheSumOfThePerStepErrorsOfAFixedGait) {
  // A tripod gait: legs 0, 2, 4 half a cycle from 1, 3, 5, the femur a quarter cycle ahead.
  Vector g = Vector::Zero(24);
  for (int leg = 0; leg < 6; ++leg) {
    const double group = (leg == 0 || leg == 2 || leg == 4) ? 0.0 : 1.0;
    g[leg] = 1.0;
    g[6 + leg] = group;
    g[12 + leg] = 0.5;
    g[18 + leg] = group + 0.5 > 1.0 ? group - 1.5 : group + 0.5;
  }
  const HexapodTask task(
      config(std::string("simulator: ") + GetParam() + ", episode_duration: 2, fitness_noise: 0, descriptor_noise: 0"));
  const HexapodOutcome o = task.make_simulator()->rollout(g.data(), true);
  ASSERT_TRUE(o.ok) << o.error;
  ASSERT_FALSE(o.terminated);
  ASSERT_EQ(o.states.size(), 100u);
  EXPECT_NEAR(o.fitness, authors_fitness(o), 1e-9);
  // The per-step rewards are the errors of the recorded poses, each in [-pi, 0]; the walk moves.
  for (const HexapodStep& s : o.states) {
    EXPECT_NEAR(s.reward, -authors_angle_error(s.x, s.y, s.yaw), 1e-9);
    EXPECT_LE(s.reward, 0.0);
    EXPECT_GE(s.reward, -M_PI);
  }
  EXPECT_GT(std::hypot(o.x, o.y), 0.05);
  // Final-state scoring would be a single term: the sum is a different, larger-magnitude number.
  EXPECT_LT(o.fitness, o.states.back().reward - 1e-6);
  // Descriptor: the position before the last counted step (QDax's final state descriptor).
  EXPECT_DOUBLE_EQ(o.descriptor_x, o.states[o.states.size() - 2].x);
  EXPECT_DOUBLE_EQ(o.descriptor_y, o.states[o.states.size() - 2].y);
  // The worker reports exactly this fitness and descriptor when noise-free.
  const EvaluationResult r = task.make_worker()->evaluate(1, g, 1, 3);
  ASSERT_TRUE(r.ok) << r.error;
  EXPECT_EQ(r.fitness[0], o.fitness);
  EXPECT_EQ(r.descriptors[0], o.descriptor_x);
  EXPECT_EQ(r.descriptors[1], o.descriptor_y);
}

TEST_P(HexapodBackends, LeavingTheHeightBandEndsTheEpisodeOnThatStep) {
  // At rest the torso stands at ~0.115 m. A ceiling just above it: the femurs pushing the body up
  // cross it within the first half cycle; that step counts, none after it.
  Vector g = Vector::Zero(24);
  for (int leg = 0; leg < 6; ++leg) {
    g[12 + leg] = 1.0;   // femur amplitude 1, all legs in phase
    g[18 + leg] = -1.0;  // sin(. - pi): the femur goes down first, lifting the body
  }
  const std::string sim = std::string("simulator: ") + GetParam();
  const HexapodTask task(config(sim + ", episode_duration: 2, healthy_z_max: 0.125"));
  const HexapodOutcome o = task.make_simulator()->rollout(g.data(), true);
  ASSERT_TRUE(o.ok) << o.error;
  EXPECT_TRUE(o.terminated);
  ASSERT_GE(o.steps, 2u);
  EXPECT_LT(o.steps, 25u);
  ASSERT_EQ(o.states.size(), o.steps);
  EXPECT_GT(o.states.back().z, 0.125);
  for (std::size_t k = 0; k + 1 < o.states.size(); ++k) EXPECT_LE(o.states[k].z, 0.125) << k;
  EXPECT_NEAR(o.fitness, authors_fitness(o), 1e-9);
  // Without termination the same gait runs the whole episode.
  const HexapodTask endless(
      config(sim + ", episode_duration: 2, healthy_z_max: 0.125, terminate_when_unhealthy: false"));
  const HexapodOutcome all = endless.make_simulator()->rollout(g.data(), true);
  ASSERT_TRUE(all.ok) << all.error;
  EXPECT_FALSE(all.terminated);
  EXPECT_EQ(all.steps, 100u);
  for (std::size_t k = 0; k < o.steps; ++k) EXPECT_EQ(all.states[k].reward, o.states[k].reward) << k;
  // A floor above the standing height ends the episode on its first step: the descriptor is the start.
  const HexapodTask low(config(sim + ", episode_duration: 2, healthy_z_min: 0.15"));
  const HexapodOutcome first = low.make_simulator()->rollout(g.data(), true);
  ASSERT_TRUE(first.ok) << first.error;
  EXPECT_TRUE(first.terminated);
  EXPECT_EQ(first.steps, 1u);
  EXPECT_EQ(first.fitness, first.states[0].reward);
  EXPECT_EQ(first.descriptor_x, 0.0);
  EXPECT_EQ(first.descriptor_y, 0.0);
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

TEST_P(HexapodBackends, NoiseFreeDescriptorIsTheClippedPositionInMetres) {
  const std::string sim = std::string("simulator: ") + GetParam();
  const HexapodTask task(config(sim + ", fitness_noise: 0, descriptor_noise: 0, episode_duration: 1.0"));
  auto worker = task.make_worker();
  auto simulator = task.make_simulator();
  for (std::uint64_t seed : {3u, 4u}) {
    const Vector g = random_genes(seed);
    const EvaluationResult r = worker->evaluate(seed, g, 2, 5);
    ASSERT_TRUE(r.ok) << r.error;
    ASSERT_EQ(r.fitness.size(), 2u);
    ASSERT_EQ(r.descriptors.size(), 4u);
    EXPECT_EQ(r.fitness[0], r.fitness[1]);
    const HexapodOutcome o = simulator->rollout(g.data());
    EXPECT_EQ(r.fitness[0], o.fitness);
    EXPECT_EQ(r.descriptors[0], o.descriptor_x);  // metres, well inside +-2 m after 1 s
    EXPECT_EQ(r.descriptors[1], o.descriptor_y);
    EXPECT_LE(r.fitness[0], 0.0);
    EXPECT_GE(r.fitness[0], -M_PI * static_cast<double>(o.steps));
  }
  // A bound smaller than the walk: the noise-free descriptor sits on it.
  const HexapodTask tight(
      config(sim + ", fitness_noise: 0, descriptor_noise: 0, episode_duration: 1.0, position_bound: 0.001"));
  const EvaluationResult r = tight.make_worker()->evaluate(1, random_genes(3), 1, 5);
  const HexapodOutcome o = tight.make_simulator()->rollout(random_genes(3).data());
  ASSERT_TRUE(r.ok) << r.error;
  ASSERT_GT(std::abs(o.descriptor_x), 0.001);
  EXPECT_EQ(std::abs(r.descriptors[0]), 0.001);
  EXPECT_EQ(r.descriptors[0], std::clamp(o.descriptor_x, -0.001, 0.001));
  EXPECT_EQ(r.descriptors[1], std::clamp(o.descriptor_y, -0.001, 0.001));
}

TEST_P(HexapodBackends, UnstablePhysicsFailsWithAReasonInsteadOfThrowing) {
  // A 20 ms step with stiff servos blows up on both simulators.
  const HexapodTask task(config(std::string("simulator: ") + GetParam() +
                                ", time_step: 0.02, position_gain: 5000, velocity_gain: 50, episode_duration: 1.0,"
                                " terminate_when_unhealthy: false"));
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
      const double v =
          (dim == 0 ? r.fitness[s] : r.descriptors[2 * s + static_cast<std::size_t>(dim - 1)]) - truth[dim];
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
  // Out-of-bounds genes are clipped to [-3, 3] (genotype_bound), as variation would; amplitudes
  // between 1 and 3 are genes of their own (they flatten the sine), not clipped to 1.
  const HexapodTask longer(config("episode_duration: 0.4"));
  auto v = longer.make_worker();
  const EvaluationResult big = v->evaluate(9, Vector::Constant(24, 5.0), 1, 1);
  const EvaluationResult three = v->evaluate(9, Vector::Constant(24, 3.0), 1, 1);
  const EvaluationResult two = v->evaluate(9, Vector::Constant(24, 2.0), 1, 1);
  ASSERT_TRUE(big.ok) << big.error;
  ASSERT_TRUE(two.ok) << two.error;
  EXPECT_EQ(big.fitness, three.fitness);
  EXPECT_EQ(big.descriptors, three.descriptors);
  EXPECT_NE(two.descriptors, three.descriptors);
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
    const Experiment e =
        compose_experiment({"hexapod",
                            "eme",
                            "",
                            {std::string("task.simulator=") + simulator, "task.episode_duration=0.2",
                             "algorithm.sampling_size=16", "run.generations=2", "run.reevaluations=4", "run.seed=3"}});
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
