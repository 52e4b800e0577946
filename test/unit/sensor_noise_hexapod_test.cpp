// Sensor noise on the hexapod, Bullet and MuJoCo: all zero is the paper's task bit for bit; the
// open-loop gait ignores observation noise; measurement noise changes what is scored, not the
// walk, with the configured spread; motors and physics change the walk per sample, with the same
// meaning on both simulators; samples are reproducible from (job seed, sample index).
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <string>
#include <thread>
#include <vector>

#include "extract_qd/core/config_yaml.hpp"
#include "extract_qd/core/config.hpp"
#include "extract_qd/runner/experiment.hpp"
#include "extract_qd/tasks/hexapod/hexapod.hpp"

namespace eqd {
namespace {

HexapodConfig config(const std::string& yaml, const std::string& name = "hexapod") {
  return HexapodConfig::from_yaml(YAML::Load("{name: " + name + ", " + yaml + "}"), "task");
}

// The tripod gait of the hexapod tests (legs 0, 2, 4 half a cycle from 1, 3, 5).
Vector tripod() {
  Vector g = Vector::Zero(24);
  for (int leg = 0; leg < 6; ++leg) {
    const double group = (leg == 0 || leg == 2 || leg == 4) ? 0.0 : 1.0;
    g[leg] = 1.0;
    g[6 + leg] = group;
    g[12 + leg] = 0.5;
    g[18 + leg] = group + 0.5 > 1.0 ? group - 1.5 : group + 0.5;
  }
  return g;
}

double sd_of(const std::vector<double>& v, double centre) {
  double sq = 0.0;
  for (double x : v) sq += (x - centre) * (x - centre);
  return std::sqrt(sq / static_cast<double>(v.size()));
}

class HexapodSensorNoise : public ::testing::TestWithParam<const char*> {
 protected:
  std::string sim() const { return std::string("simulator: ") + GetParam(); }
};

TEST_P(HexapodSensorNoise, AllZeroIsThePapersTaskBitForBit) {
  // The tripod, 1 s, the paper's fitness and descriptor noise, job (7, seed 11, 2 samples), as
  // the build before sensor noise existed computed them (printed with %a).
  const bool bullet = std::string(GetParam()) == "bullet";
  const std::vector<double> stored_fitness = bullet ? std::vector<double>{-0x1.56354c8a5f9a1p+4, -0x1.55bdd5f7c40d6p+4}
                                                    : std::vector<double>{-0x1.2543002fa345bp+4, -0x1.24cb899d07b9p+4};
  const std::vector<double> stored_descriptors = bullet
                                                     ? std::vector<double>{0x1.d234dc0c7b4c7p-4, -0x1.af20e0e063a78p-5,
                                                                           0x1.04cb333353619p-2, -0x1.a2994d35ee7b8p-4}
                                                     : std::vector<double>{0x1.2af16d8afca62p-3, -0x1.3be1ac6ba8a3p-4,
                                                                           0x1.25b6b2f5b2e18p-2, -0x1.03754498b2a56p-3};
  const std::string base = sim() + ", episode_duration: 1.0";
  const std::string zero =
      ", sensor_noise: {actuator_position: 0, actuator_gain: 0, pose_measurement: exact, tracking_position: 0,"
      " tracking_heading: 0, angular_velocity: 0, angular_velocity_bias: 0, linear_velocity: 0,"
      " linear_velocity_bias: 0, friction_scale: [1, 1], mass_scale: [1, 1]}";
  const HexapodTask plain(config(base));
  const HexapodTask zeroed(config(base + zero));
  EXPECT_FALSE(zeroed.setup().config.sensor_noise.any());
  const EvaluationResult a = plain.make_worker()->evaluate(7, tripod(), 2, 11);
  const EvaluationResult b = zeroed.make_worker()->evaluate(7, tripod(), 2, 11);
  ASSERT_TRUE(a.ok) << a.error;
  ASSERT_TRUE(b.ok) << b.error;
  EXPECT_EQ(a.fitness, b.fitness);
  EXPECT_EQ(a.descriptors, b.descriptors);
  EXPECT_EQ(a.fitness, stored_fitness);
  EXPECT_EQ(a.descriptors, stored_descriptors);
}

TEST_P(HexapodSensorNoise, TheOpenLoopGaitIgnoresItsSensorsWhichOnlyReachTheMeasuredPose) {
  // Odometry with noisy velocity and yaw-rate sensors: the walk is the noise-free one, only the
  // pose that fitness and descriptor read changes.
  const HexapodTask task(config(sim() +
                                ", episode_duration: 1.0, fitness_noise: 0, descriptor_noise: 0,"
                                " sensor_noise: {pose_measurement: odometry, linear_velocity: 0.05,"
                                " linear_velocity_bias: 0.02, angular_velocity: 0.02, angular_velocity_bias: 0.05}"));
  const HexapodConfig& c = task.setup().config;
  EXPECT_FALSE(c.sensor_noise.trajectory_on());
  const Vector g = tripod();
  auto simulator = task.make_simulator();
  const HexapodOutcome truth = simulator->rollout(g.data(), true);
  ASSERT_TRUE(truth.ok) << truth.error;
  RolloutNoise noise(c.sensor_noise, hexapod_sensor_layout(task.setup().robot));
  noise.start(1234);
  const HexapodOutcome with_sensors = simulator->rollout(g.data(), true, &noise);
  ASSERT_EQ(with_sensors.states.size(), truth.states.size());
  for (std::size_t k = 0; k < truth.states.size(); ++k) {
    EXPECT_EQ(with_sensors.states[k].x, truth.states[k].x) << k;
    EXPECT_EQ(with_sensors.states[k].yaw, truth.states[k].yaw) << k;
  }
  EXPECT_EQ(with_sensors.fitness, truth.fitness);
  // The worker's samples: each is the measurement of that one walk, and they differ.
  const EvaluationResult r = task.make_worker()->evaluate(3, g, 4, 99);
  ASSERT_TRUE(r.ok) << r.error;
  PoseMeter meter(c.sensor_noise, false);
  for (std::uint32_t s = 0; s < 4; ++s) {
    const std::uint64_t seed = derive_seed(99, s);
    noise.start(seed);
    double f = 0.0, x = 0.0, y = 0.0;
    hexapod_measure(c, truth, noise, meter, seed, f, x, y);
    EXPECT_EQ(r.fitness[s], f) << s;
    EXPECT_EQ(r.descriptors[2 * s], x) << s;  // within the 2 m bounds: not clipped
    EXPECT_EQ(r.descriptors[2 * s + 1], y) << s;
    EXPECT_NE(r.descriptors[2 * s], truth.descriptor_x) << s;
    EXPECT_NE(r.fitness[s], truth.fitness) << s;
  }
  EXPECT_NE(r.descriptors[0], r.descriptors[2]);
}

TEST_P(HexapodSensorNoise, MeasurementSpreadIsTheConfiguredDeviation) {
  const Vector g = tripod();
  // Tracking: N(0, 0.02 m) on each coordinate of the final position, over 3000 samples of one walk.
  const HexapodTask tracked(config(sim() + ", episode_duration: 1.0, fitness_noise: 0, descriptor_noise: 0,"
                                           " position_bound: 10, sensor_noise: {pose_measurement: tracking,"
                                           " tracking_position: 0.02, tracking_heading: 0.01}"));
  const HexapodOutcome truth = tracked.make_simulator()->rollout(g.data());
  ASSERT_TRUE(truth.ok) << truth.error;
  const EvaluationResult r = tracked.make_worker()->evaluate(1, g, 3000, 5);
  ASSERT_TRUE(r.ok) << r.error;
  std::vector<double> xs, ys;
  for (std::size_t s = 0; s < 3000; ++s) {
    xs.push_back(r.descriptors[2 * s]);
    ys.push_back(r.descriptors[2 * s + 1]);
  }
  double mx = 0.0;
  for (double x : xs) mx += x / 3000.0;
  EXPECT_NEAR(mx, truth.descriptor_x, 0.0015);              // 4 standard errors
  EXPECT_NEAR(sd_of(xs, truth.descriptor_x), 0.02, 0.001);  // 3.5 standard errors
  EXPECT_NEAR(sd_of(ys, truth.descriptor_y), 0.02, 0.001);
  // Odometry with a velocity bias b alone, on a robot standing still: the position error before
  // the last of L steps is (L - 1) dt b, so its spread is (L - 1) dt sd(b) = 49 x 0.02 x 0.01 m.
  const HexapodTask drifting(config(sim() + ", episode_duration: 1.0, fitness_noise: 0, descriptor_noise: 0,"
                                            " sensor_noise: {pose_measurement: odometry, linear_velocity_bias: 0.01}"));
  const Vector still = Vector::Zero(24);
  const HexapodOutcome rest = drifting.make_simulator()->rollout(still.data());
  const EvaluationResult d = drifting.make_worker()->evaluate(1, still, 2000, 8);
  ASSERT_TRUE(d.ok) << d.error;
  std::vector<double> dx;
  for (std::size_t s = 0; s < 2000; ++s) dx.push_back(d.descriptors[2 * s]);
  EXPECT_NEAR(sd_of(dx, rest.descriptor_x), 49 * 0.02 * 0.01, 0.0005);
}

TEST_P(HexapodSensorNoise, MotorsAndPhysicsChangeTheWalkOfEachSample) {
  const Vector g = tripod();
  const char* sources[] = {"actuator_position: 0.01", "actuator_gain: 0.05", "friction_scale: [0.8, 1.2]",
                           "mass_scale: [0.9, 1.1]"};
  const std::string base = sim() + ", episode_duration: 0.6, fitness_noise: 0, descriptor_noise: 0";
  const EvaluationResult exact = HexapodTask(config(base)).make_worker()->evaluate(2, g, 1, 21);
  ASSERT_TRUE(exact.ok) << exact.error;
  for (const char* source : sources) {
    SCOPED_TRACE(source);
    const HexapodTask task(config(base + ", sensor_noise: {" + source + "}"));
    EXPECT_TRUE(task.setup().config.sensor_noise.trajectory_on());
    auto worker = task.make_worker();
    const EvaluationResult r = worker->evaluate(2, g, 3, 21);
    ASSERT_TRUE(r.ok) << r.error;
    EXPECT_NE(r.fitness[0], r.fitness[1]);  // every sample walks its own walk
    EXPECT_NE(r.descriptors[0], r.descriptors[2]);
    EXPECT_NE(r.descriptors[0], exact.descriptors[0]);
    const EvaluationResult again = worker->evaluate(2, g, 3, 21);  // the varied model restores itself
    EXPECT_EQ(again.fitness, r.fitness);
    EXPECT_EQ(again.descriptors, r.descriptors);
  }
  // A worker of the plain task still gives the plain bits: no sample changed the shared model.
  const EvaluationResult after = HexapodTask(config(base)).make_worker()->evaluate(2, g, 1, 21);
  EXPECT_EQ(after.fitness, exact.fitness);
  EXPECT_EQ(after.descriptors, exact.descriptors);
}

TEST_P(HexapodSensorNoise, PhysicalFactorsMeanTheSameOnBothSimulators) {
  // Three times heavier links: the robot sags on its servos. Near-frictionless floor: the tripod
  // slips instead of walking. Both on either simulator (the factors reach it through one code path).
  const Vector still = Vector::Zero(24);
  const std::string base = sim() + ", episode_duration: 1.0";
  const HexapodOutcome light = HexapodTask(config(base)).make_simulator()->rollout(still.data());
  const HexapodTask heavy_task(config(base + ", sensor_noise: {mass_scale: [3, 3]}"));
  RolloutNoise heavy_noise(heavy_task.setup().config.sensor_noise, hexapod_sensor_layout(heavy_task.setup().robot));
  heavy_noise.start(1);
  const HexapodOutcome heavy = heavy_task.make_simulator()->rollout(still.data(), false, &heavy_noise);
  ASSERT_TRUE(light.ok && heavy.ok) << light.error << heavy.error;
  EXPECT_LT(heavy.z, light.z - 0.001) << "light " << light.z << ", heavy " << heavy.z;  // ~2 mm on both

  const Vector g = tripod();
  const HexapodOutcome grip = HexapodTask(config(base)).make_simulator()->rollout(g.data());
  const HexapodTask ice_task(config(base + ", sensor_noise: {friction_scale: [0.05, 0.05]}"));
  RolloutNoise ice_noise(ice_task.setup().config.sensor_noise, hexapod_sensor_layout(ice_task.setup().robot));
  ice_noise.start(1);
  EXPECT_DOUBLE_EQ(ice_noise.friction_scale(), 0.05);
  const HexapodOutcome ice = ice_task.make_simulator()->rollout(g.data(), false, &ice_noise);
  ASSERT_TRUE(grip.ok && ice.ok) << grip.error << ice.error;
  EXPECT_LT(std::abs(ice.x), 0.5 * std::abs(grip.x)) << "grip " << grip.x << ", ice " << ice.x;
}

TEST_P(HexapodSensorNoise, SamplesDependOnTheJobSeedAndIndexOnly) {
  const HexapodTask task(config(sim() + ", episode_duration: 0.4", "hexapod_sensor_noise"));
  const Vector g = tripod();
  EvaluationResult in_thread;
  std::thread other([&] { in_thread = task.make_worker()->evaluate(5, g, 3, 77); });
  auto worker = task.make_worker();
  worker->evaluate(6, -g, 2, 78);  // another job first on this worker
  const EvaluationResult here = worker->evaluate(5, g, 3, 77);
  other.join();
  ASSERT_TRUE(here.ok) << here.error;
  EXPECT_EQ(here.fitness, in_thread.fitness);
  EXPECT_EQ(here.descriptors, in_thread.descriptors);
  // A shorter job is a prefix; the evaluator's threads change nothing.
  const EvaluationResult one = task.make_worker()->evaluate(5, g, 1, 77);
  EXPECT_EQ(one.fitness[0], here.fitness[0]);
  EXPECT_EQ(one.descriptors[1], here.descriptors[1]);
  std::vector<Job> jobs(3);
  for (std::size_t j = 0; j < 3; ++j) {
    jobs[j].id = j + 1;
    jobs[j].genotype = j == 1 ? g : Vector(0.5 * g);
    jobs[j].samples = 3;
    jobs[j].noise_seed = j == 1 ? 77 : 90 + j;
  }
  auto task_ptr = std::make_shared<HexapodTask>(task.setup().config);
  const std::vector<EvaluationResult> serial = Evaluator(task_ptr, 1).evaluate(jobs);
  const std::vector<EvaluationResult> parallel = Evaluator(task_ptr, 2).evaluate(jobs);
  for (std::size_t j = 0; j < 3; ++j) {
    EXPECT_EQ(serial[j].fitness, parallel[j].fitness) << j;
    EXPECT_EQ(serial[j].descriptors, parallel[j].descriptors) << j;
  }
  EXPECT_EQ(serial[1].fitness, here.fitness);
}

INSTANTIATE_TEST_SUITE_P(BulletAndMujoco, HexapodSensorNoise, ::testing::Values("bullet", "mujoco"));

TEST(HexapodSensorNoiseTask, IsRegisteredAndItsFileHoldsTheBuiltInDefaults) {
  const std::vector<std::string> names = task_names();
  EXPECT_NE(std::find(names.begin(), names.end(), "hexapod_sensor_noise"), names.end());
  const YAML::Node node = load_yaml_file(config_directory() + "/tasks/hexapod_sensor_noise.yaml")["task"];
  const HexapodConfig file = HexapodConfig::from_yaml(node, "task");
  const HexapodConfig built_in = HexapodConfig::defaults_for("hexapod_sensor_noise");
  EXPECT_EQ(file.sensor_noise, built_in.sensor_noise);
  EXPECT_EQ(file.fitness_noise, 0.0);  // the robot's noise replaces the paper's added Gaussian
  EXPECT_EQ(file.descriptor_noise, 0.0);
  EXPECT_EQ(file.episode_duration, built_in.episode_duration);
  EXPECT_EQ(file.friction, built_in.friction);
  EXPECT_EQ(file.position_bound, built_in.position_bound);
  EXPECT_EQ(file.simulator, built_in.simulator);
  const SensorNoiseConfig& n = built_in.sensor_noise;
  EXPECT_EQ(n.pose_measurement, PoseMeasurement::kOdometry);
  EXPECT_GT(n.actuator_position, 0.0);
  EXPECT_GT(n.actuator_gain, 0.0);
  EXPECT_GT(n.linear_velocity_bias, 0.0);
  EXPECT_GT(n.angular_velocity_bias, 0.0);
  EXPECT_LT(n.friction_scale_min, n.friction_scale_max);
  EXPECT_LT(n.mass_scale_min, n.mass_scale_max);
  const Experiment e = compose_experiment({"hexapod_sensor_noise", "eme", "", {"task.simulator=mujoco"}});
  EXPECT_EQ(e.task->spec().name, "hexapod_sensor_noise");
  // The paper's hexapod has none of it.
  EXPECT_FALSE(HexapodConfig::defaults_for("hexapod").sensor_noise.any());
  EXPECT_FALSE(HexapodConfig::from_yaml(load_yaml_file(config_directory() + "/tasks/hexapod.yaml")["task"], "task")
                   .sensor_noise.any());
}

}  // namespace
}  // namespace eqd
