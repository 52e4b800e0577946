// The planar arm: kinematics against hand-computed poses, noise model, worker errors.
#include <gtest/gtest.h>

#include "test_support.hpp"

#include <cmath>
#include <random>
#include <stdexcept>
#include <vector>

#include "extract_qd/tasks/arm.hpp"

namespace eqd {
namespace {

using test::vec;

struct Pose {
  double fitness;
  Vector descriptor;
};
Pose kin(const Vector& genes) {
  Pose p{0.0, Vector()};
  arm_kinematics(genes, p.fitness, p.descriptor);
  return p;
}

constexpr double kTol = 1e-12;

TEST(ArmKinematics, StraightArmPointsAlongX) {
  // Genes 0.5: every relative angle 2 pi 0.5 - pi = 0, end effector (1, 0) -> descriptor (1, 0.5).
  const Pose p = kin(Vector::Constant(8, 0.5));
  ASSERT_EQ(p.descriptor.size(), 2);
  EXPECT_NEAR(p.descriptor[0], 1.0, kTol);
  EXPECT_NEAR(p.descriptor[1], 0.5, kTol);
  EXPECT_DOUBLE_EQ(p.fitness, 0.0);
}

TEST(ArmKinematics, FirstJointAtPlusNinetyDegreesPointsUp) {
  Vector g = Vector::Constant(8, 0.5);
  g[0] = 0.75;  // +pi/2, the others add nothing: end effector (0, 1) -> (0.5, 1.0)
  const Pose p = kin(g);
  EXPECT_NEAR(p.descriptor[0], 0.5, kTol);
  EXPECT_NEAR(p.descriptor[1], 1.0, kTol);
  // mean 4.25 / 8 = 0.53125; squared deviations 0.21875^2 + 7 x 0.03125^2 = 0.0546875.
  EXPECT_NEAR(p.fitness, -std::sqrt(0.0546875 / 8.0), kTol);
}

TEST(ArmKinematics, TwoDofPoses) {
  // (0.75, 0.25): angles pi/2 then pi/2 - pi/2 = 0; links 0.5: (0.5, 0.5) -> (0.75, 0.75); std 0.25.
  Pose p = kin(vec({0.75, 0.25}));
  EXPECT_NEAR(p.descriptor[0], 0.75, kTol);
  EXPECT_NEAR(p.descriptor[1], 0.75, kTol);
  EXPECT_NEAR(p.fitness, -0.25, kTol);
  // (0.75, 0.75): angles pi/2 and pi: (0 - 0.5, 0.5 + 0) = (-0.5, 0.5) -> (0.25, 0.75); std 0.
  p = kin(vec({0.75, 0.75}));
  EXPECT_NEAR(p.descriptor[0], 0.25, kTol);
  EXPECT_NEAR(p.descriptor[1], 0.75, kTol);
  EXPECT_NEAR(p.fitness, 0.0, kTol);
  // (0.25, 0.5): angle -pi/2 for both links: (0, -1) -> (0.5, 0.0); std 0.125.
  p = kin(vec({0.25, 0.5}));
  EXPECT_NEAR(p.descriptor[0], 0.5, kTol);
  EXPECT_NEAR(p.descriptor[1], 0.0, kTol);
  EXPECT_NEAR(p.fitness, -0.125, kTol);
  // (0.5, 1.0): second link folds back on the first: (0.5 - 0.5, 0) -> (0.5, 0.5).
  p = kin(vec({0.5, 1.0}));
  EXPECT_NEAR(p.descriptor[0], 0.5, kTol);
  EXPECT_NEAR(p.descriptor[1], 0.5, kTol);
  EXPECT_NEAR(p.fitness, -0.25, kTol);
}

TEST(ArmKinematics, FourDofQuarterTurns) {
  // Genes 0.625: each joint adds pi/4; absolute angles pi/4, pi/2, 3pi/4, pi; links 0.25.
  const double r = std::sqrt(0.5);
  const double x = 0.25 * (r + 0.0 - r - 1.0);  // -0.25
  const double y = 0.25 * (r + 1.0 + r + 0.0);
  const Pose p = kin(Vector::Constant(4, 0.625));
  EXPECT_NEAR(p.descriptor[0], 0.5 * (x + 1.0), kTol);
  EXPECT_NEAR(p.descriptor[0], 0.375, kTol);
  EXPECT_NEAR(p.descriptor[1], 0.5 * (y + 1.0), kTol);
  EXPECT_NEAR(p.fitness, 0.0, kTol);
  // One dof at 0.625: (cos pi/4, sin pi/4).
  const Pose q = kin(vec({0.625}));
  EXPECT_NEAR(q.descriptor[0], 0.5 * (1.0 + r), kTol);
  EXPECT_NEAR(q.descriptor[1], 0.5 * (1.0 + r), kTol);
}

TEST(ArmKinematics, FitnessIsMinusPopulationStd) {
  EXPECT_NEAR(kin(vec({0.0, 1.0, 0.0, 1.0})).fitness, -0.5, kTol);
  // (0.2, 0.4, 0.6): mean 0.4, variance (0.04 + 0 + 0.04) / 3 (population, not sample).
  EXPECT_NEAR(kin(vec({0.2, 0.4, 0.6})).fitness, -std::sqrt(0.08 / 3.0), kTol);
  // Random genotypes: descriptors inside [0, 1]^2 (the reach is 1), fitness in [-0.5, 0].
  Rng rng(1);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  for (int i = 0; i < 1000; ++i) {
    Vector g(8);
    for (int k = 0; k < 8; ++k) g[k] = u(rng);
    const Pose p = kin(g);
    EXPECT_TRUE(p.descriptor[0] >= 0.0 && p.descriptor[0] <= 1.0 && p.descriptor[1] >= 0.0 && p.descriptor[1] <= 1.0);
    EXPECT_LE(p.fitness, 0.0);
    EXPECT_GE(p.fitness, -0.5);
  }
}

TEST(ArmTask, SpecMatchesTheIssue) {
  const ArmTask t(ArmConfig::defaults_for("arm_fitness_noise"));
  const TaskSpec& s = t.spec();
  EXPECT_EQ(s.name, "arm_fitness_noise");
  EXPECT_EQ(s.genotype.lower, Vector::Zero(8));
  EXPECT_EQ(s.genotype.upper, Vector::Ones(8));
  EXPECT_EQ(s.descriptor.lower, Vector::Zero(2));
  EXPECT_EQ(s.descriptor.upper, Vector::Ones(2));
  EXPECT_EQ(s.cells_per_dimension, (std::vector<int>{16, 16}));
  EXPECT_DOUBLE_EQ(s.fitness_offset, 1.2);
  EXPECT_TRUE(t.has_ground_truth());
  double f = 1.0;
  Vector d;
  t.ground_truth(Vector::Constant(8, 0.5), f, d);
  EXPECT_DOUBLE_EQ(f, 0.0);
  EXPECT_NEAR(d[0], 1.0, kTol);
  EXPECT_THROW(t.ground_truth(Vector::Constant(7, 0.5), f, d), std::invalid_argument);
  // Out-of-bounds genes are clipped to [0, 1] before the kinematics.
  t.ground_truth(Vector::Constant(8, 1.7), f, d);
  const Pose clipped = kin(Vector::Ones(8));
  EXPECT_DOUBLE_EQ(f, clipped.fitness);
  EXPECT_EQ(d, clipped.descriptor);
}

struct Stats {
  double mean = 0.0;
  double sd = 0.0;
};
Stats stats(const std::vector<double>& v, std::size_t stride = 1, std::size_t offset = 0) {
  Stats s;
  std::size_t n = 0;
  for (std::size_t i = offset; i < v.size(); i += stride, ++n) s.mean += v[i];
  s.mean /= static_cast<double>(n);
  for (std::size_t i = offset; i < v.size(); i += stride) s.sd += (v[i] - s.mean) * (v[i] - s.mean);
  s.sd = std::sqrt(s.sd / static_cast<double>(n - 1));
  return s;
}

TEST(ArmWorker, FitnessNoiseHasSigmaPointOneAndLeavesDescriptorsAlone) {
  const ArmTask t(ArmConfig::defaults_for("arm_fitness_noise"));
  auto w = t.make_worker();
  Vector g = Vector::Constant(8, 0.5);
  g[0] = 0.75;
  const Pose truth = kin(g);
  const EvaluationResult r = w->evaluate(42, g, 20000, 1234);
  ASSERT_TRUE(r.ok) << r.error;
  EXPECT_EQ(r.job_id, 42u);
  ASSERT_EQ(r.fitness.size(), 20000u);
  ASSERT_EQ(r.descriptors.size(), 40000u);
  const Stats s = stats(r.fitness);
  EXPECT_NEAR(s.mean, truth.fitness, 0.004);  // 4 standard errors
  EXPECT_NEAR(s.sd, 0.1, 0.003);
  for (std::size_t i = 0; i < 20000; ++i) {
    ASSERT_EQ(r.descriptors[2 * i], truth.descriptor[0]);
    ASSERT_EQ(r.descriptors[2 * i + 1], truth.descriptor[1]);
  }
}

TEST(ArmWorker, DescriptorNoiseHasSigmaPointZeroOneAndLeavesFitnessAlone) {
  const ArmTask t(ArmConfig::defaults_for("arm_descriptor_noise"));
  EXPECT_DOUBLE_EQ(t.spec().fitness_offset, 1.0);
  auto w = t.make_worker();
  const Vector g = vec({0.75, 0.25, 0.5, 0.5, 0.6, 0.4, 0.5, 0.5});
  const Pose truth = kin(g);
  const EvaluationResult r = w->evaluate(1, g, 20000, 99);
  ASSERT_TRUE(r.ok);
  for (double f : r.fitness) ASSERT_EQ(f, truth.fitness);
  for (std::size_t dim = 0; dim < 2; ++dim) {
    const Stats s = stats(r.descriptors, 2, dim);
    EXPECT_NEAR(s.mean, truth.descriptor[static_cast<Eigen::Index>(dim)], 0.0004) << dim;
    EXPECT_NEAR(s.sd, 0.01, 0.0003) << dim;
  }
}

TEST(ArmWorker, NoNoiseGivesGroundTruthSamples) {
  ArmConfig c = ArmConfig::defaults_for("arm_fitness_noise");
  c.fitness_noise = 0.0;
  const ArmTask t(c);
  const Vector g = vec({0.1, 0.9, 0.3, 0.7, 0.5, 0.2, 0.8, 0.4});
  const Pose truth = kin(g);
  const EvaluationResult r = t.make_worker()->evaluate(3, g, 4, 5);
  ASSERT_EQ(r.fitness.size(), 4u);
  for (std::size_t s = 0; s < 4; ++s) {
    EXPECT_EQ(r.fitness[s], truth.fitness);
    EXPECT_EQ(r.descriptors[2 * s], truth.descriptor[0]);
    EXPECT_EQ(r.descriptors[2 * s + 1], truth.descriptor[1]);
  }
}

TEST(ArmWorker, NoiseIsAFunctionOfTheSeedOnly) {
  const ArmTask t(ArmConfig::defaults_for("arm_fitness_noise"));
  auto w1 = t.make_worker();
  auto w2 = t.make_worker();
  const Vector g = Vector::Constant(8, 0.3);
  const EvaluationResult a = w1->evaluate(1, g, 16, 777);
  w1->evaluate(2, g, 5, 1);  // worker state in between does not matter
  const EvaluationResult b = w2->evaluate(9, g, 16, 777);
  EXPECT_EQ(a.fitness, b.fitness);
  EXPECT_EQ(a.descriptors, b.descriptors);
  const EvaluationResult c = w1->evaluate(1, g, 16, 778);
  EXPECT_NE(a.fitness, c.fitness);
  int equal = 0;
  for (std::size_t i = 0; i < 16; ++i) equal += a.fitness[i] == c.fitness[i];
  EXPECT_EQ(equal, 0);
  // Fewer samples from the same seed are a prefix of more samples.
  const EvaluationResult prefix = w2->evaluate(1, g, 5, 777);
  EXPECT_EQ(std::vector<double>(a.fitness.begin(), a.fitness.begin() + 5), prefix.fitness);
  // The Job overload forwards every field.
  Job job;
  job.id = 11;
  job.genotype = g;
  job.samples = 16;
  job.noise_seed = 777;
  const EvaluationResult via_job = w1->evaluate(job);
  EXPECT_EQ(via_job.job_id, 11u);
  EXPECT_EQ(via_job.fitness, a.fitness);
}

TEST(ArmWorker, BadGenotypesFailWithAReason) {
  const ArmTask t(ArmConfig::defaults_for("arm_fitness_noise"));
  auto w = t.make_worker();
  EvaluationResult r = w->evaluate(5, Vector::Constant(7, 0.5), 2, 1);
  EXPECT_FALSE(r.ok);
  EXPECT_EQ(r.job_id, 5u);
  EXPECT_NE(r.error.find("7 genes"), std::string::npos) << r.error;
  EXPECT_NE(r.error.find("expected 8"), std::string::npos) << r.error;
  EXPECT_TRUE(r.fitness.empty());
  Vector bad = Vector::Constant(8, 0.5);
  bad[3] = std::nan("");
  r = w->evaluate(6, bad, 2, 1);
  EXPECT_FALSE(r.ok);
  EXPECT_FALSE(r.error.empty());
}

TEST(ArmTask, ConstructorValidates) {
  ArmConfig c = ArmConfig::defaults_for("arm_fitness_noise");
  c.dofs = 0;
  EXPECT_THROW(ArmTask{c}, std::invalid_argument);
  c = ArmConfig::defaults_for("arm_fitness_noise");
  c.cells_per_dimension = 0;
  EXPECT_THROW(ArmTask{c}, std::invalid_argument);
}

}  // namespace
}  // namespace eqd
