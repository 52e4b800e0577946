// The sensor-noise model on its own (src/tasks/sensor_noise.cpp): keys and their errors, the
// noise channels, the per-rollout draws and the pose measurement. Rollouts: sensor_noise_rollout_test.cpp.
#include <gtest/gtest.h>

#include <cmath>
#include <stdexcept>
#include <string>
#include <vector>

#include "extract_qd/core/config_yaml.hpp"
#include "extract_qd/tasks/sensor_noise.hpp"

namespace eqd {
namespace {

SensorNoiseScope walker_scope() {
  SensorNoiseScope s;
  s.task = "walker";
  s.joints = s.orientation = s.body_position = s.velocities_observed = s.contacts = s.torque_actuators = true;
  return s;
}
SensorNoiseScope hexapod_scope() {
  SensorNoiseScope s;
  s.task = "hexapod";
  s.heading = true;
  return s;
}

SensorNoiseConfig parse(const std::string& map, const SensorNoiseScope& scope) {
  return sensor_noise_from_yaml(YAML::Load("{sensor_noise: " + map + "}"), "task", scope, SensorNoiseConfig());
}

// The message of the std::invalid_argument that parsing `map` throws ("" if none).
std::string error_of(const std::string& map, const SensorNoiseScope& scope) {
  try {
    parse(map, scope);
  } catch (const std::invalid_argument& e) {
    return e.what();
  }
  return "";
}

struct Stats {
  double mean = 0.0, sd = 0.0;
};
Stats stats(const std::vector<double>& v) {
  Stats s;
  for (double x : v) s.mean += x;
  s.mean /= static_cast<double>(v.size());
  for (double x : v) s.sd += (x - s.mean) * (x - s.mean);
  s.sd = std::sqrt(s.sd / static_cast<double>(v.size() - 1));
  return s;
}

TEST(SensorNoiseKeys, AbsentOrAllZeroIsTheNoiseFreeTask) {
  const SensorNoiseConfig none;
  EXPECT_FALSE(none.any());
  EXPECT_EQ(sensor_noise_from_yaml(YAML::Load("{name: walker}"), "task", walker_scope(), none), none);
  const SensorNoiseConfig zero = parse(
      "{joint_position: 0, joint_position_bias: 0, joint_velocity: 0, joint_velocity_bias: 0, orientation: 0,"
      " orientation_bias: 0, angular_velocity: 0, angular_velocity_bias: 0, linear_velocity: 0,"
      " linear_velocity_bias: 0, body_position: 0, body_position_bias: 0, contact_flip: 0, actuator_torque: 0,"
      " actuator_gain: 0, pose_measurement: exact, tracking_position: 0, friction_scale: [1, 1], mass_scale: [1, 1]}",
      walker_scope());
  EXPECT_EQ(zero, none);
  EXPECT_FALSE(zero.any());
  // Each source alone switches its part on, and nothing else.
  const SensorNoiseConfig obs = parse("{joint_velocity_bias: 0.01}", walker_scope());
  EXPECT_TRUE(obs.observation_on());
  EXPECT_FALSE(obs.trajectory_on());
  const SensorNoiseConfig act = parse("{actuator_gain: 0.05}", walker_scope());
  EXPECT_TRUE(act.actuator_on());
  EXPECT_TRUE(act.trajectory_on());
  EXPECT_FALSE(act.observation_on());
  const SensorNoiseConfig meas = parse("{pose_measurement: tracking}", walker_scope());
  EXPECT_TRUE(meas.measurement_on());
  EXPECT_FALSE(meas.trajectory_on());
  const SensorNoiseConfig phys = parse("{mass_scale: [0.9, 1.1]}", walker_scope());
  EXPECT_TRUE(phys.physics_on());
  EXPECT_FALSE(phys.actuator_on());
  EXPECT_DOUBLE_EQ(phys.mass_scale_min, 0.9);
  EXPECT_DOUBLE_EQ(phys.mass_scale_max, 1.1);
}

TEST(SensorNoiseKeys, ErrorsNameTheFullKey) {
  const std::pair<const char*, const char*> bad[] = {
      {"{joint_position: -0.1}", "task.sensor_noise.joint_position"},
      {"{joint_velocity: fast}", "task.sensor_noise.joint_velocity"},
      {"{joint_positon: 0.1}", "task.sensor_noise.joint_positon"},
      {"{contact_flip: 0.7}", "task.sensor_noise.contact_flip"},
      {"{actuator_gain: 0.5}", "task.sensor_noise.actuator_gain"},
      {"{pose_measurement: gps}", "task.sensor_noise.pose_measurement"},
      {"{friction_scale: [1.2, 0.8]}", "task.sensor_noise.friction_scale"},
      {"{friction_scale: 0.9}", "task.sensor_noise.friction_scale"},
      {"{mass_scale: [0, 1]}", "task.sensor_noise.mass_scale"},
      {"{mass_scale: [1, 11]}", "task.sensor_noise.mass_scale"},
      {"{tracking_position: 0.001}", "task.sensor_noise.tracking_position"},  // needs pose_measurement: tracking
      {"{actuator_position: 0.01}", "task.sensor_noise.actuator_position"},   // the walker's motors take torques
      {"{tracking_heading: 0.01, pose_measurement: tracking}", "task.sensor_noise.tracking_heading"},
      {"3", "task.sensor_noise"},
  };
  for (const auto& [map, key] : bad) {
    const std::string message = error_of(map, walker_scope());
    EXPECT_NE(message.find(key), std::string::npos) << map << " -> '" << message << "'";
  }
  // The hexapod's open-loop gait reads no sensor: joint and IMU keys are refused, saying why.
  EXPECT_NE(error_of("{joint_position: 0.001}", hexapod_scope()).find("task.sensor_noise.joint_position"),
            std::string::npos);
  EXPECT_NE(error_of("{joint_position: 0.001}", hexapod_scope()).find("open-loop"), std::string::npos);
  EXPECT_NE(error_of("{orientation: 0.001}", hexapod_scope()).find("task.sensor_noise.orientation"), std::string::npos);
  EXPECT_NE(error_of("{contact_flip: 0.1}", hexapod_scope()).find("task.sensor_noise.contact_flip"), std::string::npos);
  EXPECT_NE(error_of("{actuator_torque: 1}", hexapod_scope()).find("task.sensor_noise.actuator_torque"),
            std::string::npos);
  // Its velocity sensors only matter through odometry.
  const std::string lonely = error_of("{angular_velocity: 0.001}", hexapod_scope());
  EXPECT_NE(lonely.find("task.sensor_noise.angular_velocity"), std::string::npos) << lonely;
  EXPECT_NE(lonely.find("odometry"), std::string::npos) << lonely;
  EXPECT_EQ(error_of("{angular_velocity: 0.001, pose_measurement: odometry}", hexapod_scope()), "");
  EXPECT_EQ(error_of("{tracking_heading: 0.01, pose_measurement: tracking, actuator_position: 0.01}", hexapod_scope()),
            "");
}

TEST(NoiseChannel, OffChangesAndDrawsNothing) {
  NoiseChannel off(0.0, 0.0, 3);
  EXPECT_FALSE(off.on());
  off.start(5);
  double v[3] = {1.0, -2.0, 0.5};
  off.apply(v);
  EXPECT_EQ(v[0], 1.0);
  EXPECT_EQ(v[1], -2.0);
  EXPECT_EQ(v[2], 0.5);
  EXPECT_EQ(off.last()[0], 0.0);
  EXPECT_FALSE(NoiseChannel(0.1, 0.0, 0).on());  // no sensor of that kind on the robot
}

TEST(NoiseChannel, PerStepNoiseAndPerRolloutBiasHaveTheirStandardDeviations) {
  // Per step: sd 0.02 around the rollout's bias; across rollouts: the bias has sd 0.5.
  NoiseChannel ch(0.02, 0.5, 2);
  std::vector<double> within, biases;
  for (std::uint64_t rollout = 0; rollout < 2000; ++rollout) {
    ch.start(derive_seed(77, rollout));
    std::vector<double> steps;
    for (int k = 0; k < 20; ++k) {
      double v[2] = {0.0, 0.0};
      ch.apply(v);
      EXPECT_EQ(ch.last()[0], v[0]);
      steps.push_back(v[0]);
    }
    const Stats s = stats(steps);
    biases.push_back(s.mean);
    within.push_back(s.sd);
  }
  double mean_sd = 0.0;
  for (double x : within) mean_sd += x / static_cast<double>(within.size());
  EXPECT_NEAR(mean_sd, 0.02, 0.001);  // the sample sd of 20 values, biased low by ~1 %
  const Stats b = stats(biases);
  EXPECT_NEAR(b.mean, 0.0, 0.05);  // 4.5 standard errors of 0.5 / sqrt(2000)
  EXPECT_NEAR(b.sd, 0.5, 0.025);
  // The same seed gives the same values.
  ch.start(123);
  double a[2] = {0.0, 0.0};
  ch.apply(a);
  ch.start(123);
  double again[2] = {0.0, 0.0};
  ch.apply(again);
  EXPECT_EQ(a[0], again[0]);
  EXPECT_EQ(a[1], again[1]);
}

SensorLayout layout() {
  SensorLayout l;
  l.joints = 6;
  l.orientation = 3;
  l.angular_velocity = 3;
  l.linear_velocity = 3;
  l.body_position = 3;
  l.feet = 4;
  l.actuators = 6;
  l.bodies = 5;
  return l;
}

TEST(RolloutNoise, EachSourceDrawsFromItsOwnStream) {
  SensorNoiseConfig only;
  only.joint_position = 0.01;
  SensorNoiseConfig many = only;
  many.joint_velocity = 0.3;
  many.actuator_torque = 2.0;
  many.actuator_gain = 0.1;
  many.contact_flip = 0.2;
  many.friction_scale_min = 0.5;
  many.friction_scale_max = 1.5;
  RolloutNoise a(only, layout()), b(many, layout());
  a.start(9);
  b.start(9);
  for (int k = 0; k < 50; ++k) {
    double x[6] = {}, y[6] = {}, u[6] = {}, w[6] = {};
    a.joint_position.apply(x);
    b.joint_velocity.apply(w);  // other sources drawing in between change nothing
    b.actuator.apply(u);
    b.flip_contact();
    b.joint_position.apply(y);
    for (int j = 0; j < 6; ++j) EXPECT_EQ(x[j], y[j]) << k;
  }
  // Another sample index: other draws.
  a.start(10);
  double z[6] = {};
  a.joint_position.apply(z);
  b.start(9);
  double y0[6] = {};
  b.joint_position.apply(y0);
  EXPECT_NE(z[0], y0[0]);
}

TEST(RolloutNoise, GainsAndPhysicalFactorsStayInTheirRanges) {
  SensorNoiseConfig c;
  c.actuator_gain = 0.1;
  c.friction_scale_min = 0.8;
  c.friction_scale_max = 1.2;
  c.mass_scale_min = 0.95;
  c.mass_scale_max = 1.05;
  c.contact_flip = 0.25;
  RolloutNoise n(c, layout());
  std::vector<double> gains, frictions;
  int flips = 0, readings = 0;
  for (std::uint64_t s = 0; s < 3000; ++s) {
    n.start(derive_seed(4, s));
    ASSERT_EQ(n.gains().size(), 6u);
    ASSERT_EQ(n.mass_scales().size(), 5u);
    for (double g : n.gains()) {
      EXPECT_GE(g, 1.0 - 0.3 - 1e-12);  // clipped at 3 sd
      EXPECT_LE(g, 1.0 + 0.3 + 1e-12);
      gains.push_back(g);
    }
    EXPECT_GE(n.friction_scale(), 0.8);
    EXPECT_LE(n.friction_scale(), 1.2);
    frictions.push_back(n.friction_scale());
    for (double m : n.mass_scales()) {
      EXPECT_GE(m, 0.95);
      EXPECT_LE(m, 1.05);
    }
    for (int k = 0; k < 4; ++k, ++readings) flips += n.flip_contact() ? 1 : 0;
  }
  const Stats g = stats(gains);
  EXPECT_NEAR(g.mean, 1.0, 0.005);
  EXPECT_NEAR(g.sd, 0.1, 0.004);  // the 3-sd clip removes 0.3 % of the mass
  const Stats f = stats(frictions);
  EXPECT_NEAR(f.mean, 1.0, 0.01);
  EXPECT_NEAR(f.sd, 0.4 / std::sqrt(12.0), 0.005);  // uniform on [0.8, 1.2]
  EXPECT_NEAR(static_cast<double>(flips) / readings, 0.25, 0.015);
  // A range of one value is a fixed factor, drawn from nothing.
  SensorNoiseConfig fixed;
  fixed.mass_scale_min = fixed.mass_scale_max = 2.0;
  RolloutNoise heavy(fixed, layout());
  heavy.start(1);
  ASSERT_EQ(heavy.mass_scales().size(), 5u);
  for (double m : heavy.mass_scales()) EXPECT_EQ(m, 2.0);
}

TEST(RolloutNoise, OrientationNoiseIsASmallRotationOfTheQuaternion) {
  SensorNoiseConfig c;
  c.orientation = 0.01;
  RolloutNoise n(c, layout());
  n.start(3);
  const double half = 0.3;
  std::vector<double> angles;
  for (int k = 0; k < 4000; ++k) {
    double q[4] = {std::cos(half), 0.0, 0.0, std::sin(half)};  // yaw 0.6
    n.perturb_quaternion(q);
    EXPECT_NEAR(q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3], 1.0, 1e-12);
    // Angle between the true and the perturbed attitude: 2 acos(|<q, q_true>|).
    const double dot = q[0] * std::cos(half) + q[3] * std::sin(half);
    const double angle = 2.0 * std::acos(std::min(1.0, std::abs(dot)));
    angles.push_back(angle * angle);
  }
  // The rotation vector has sd 0.01 per axis: E[angle^2] = 3 x 0.01^2.
  EXPECT_NEAR(stats(angles).mean, 3e-4, 0.2e-4);
}

TEST(PoseMeter, ExactIsTheTruePoseBitForBit) {
  PoseMeter m(SensorNoiseConfig(), false);
  m.start(1, 0.1, 0.2, 0.3);
  const double v[2] = {0.0, 0.0};
  m.step(0.123456789, -0.987654321, 2.5, 0.02, v, 0.0);
  EXPECT_EQ(m.x(), 0.123456789);
  EXPECT_EQ(m.y(), -0.987654321);
  EXPECT_EQ(m.yaw(), 2.5);
}

TEST(PoseMeter, TrackingNoiseHasTheConfiguredSpreadAtEveryReading) {
  SensorNoiseConfig c;
  c.pose_measurement = PoseMeasurement::kTracking;
  c.tracking_position = 0.003;
  c.tracking_heading = 0.01;
  PoseMeter m(c, false);
  std::vector<double> ex, ey, eh;
  const double v[2] = {0.0, 0.0};
  for (std::uint64_t s = 0; s < 400; ++s) {
    m.start(s, 0.0, 0.0, 0.0);
    for (int k = 1; k <= 10; ++k) {
      m.step(0.1 * k, -0.05 * k, 0.01 * k, 0.02, v, 0.0);
      ex.push_back(m.x() - 0.1 * k);
      ey.push_back(m.y() + 0.05 * k);
      eh.push_back(m.yaw() - 0.01 * k);
    }
  }
  EXPECT_NEAR(stats(ex).sd, 0.003, 0.00015);
  EXPECT_NEAR(stats(ey).sd, 0.003, 0.00015);
  EXPECT_NEAR(stats(eh).sd, 0.01, 0.0005);
  EXPECT_NEAR(stats(ex).mean, 0.0, 0.0002);
  // Planar robots: only x is measured; y stays exact.
  PoseMeter planar(c, true);
  planar.start(2, 0.0, 0.0, 0.0);
  planar.step(1.0, 0.0, 0.0, 0.02, v, 0.0);
  EXPECT_NE(planar.x(), 1.0);
  EXPECT_EQ(planar.y(), 0.0);
  EXPECT_EQ(planar.yaw(), 0.0);
}

TEST(PoseMeter, OdometryIntegratesTheSensorsErrors) {
  SensorNoiseConfig c;
  c.pose_measurement = PoseMeasurement::kOdometry;
  PoseMeter m(c, false);
  // Zero sensor noise: the true pose exactly.
  m.start(1, 0.0, 0.0, 0.0);
  const double none[2] = {0.0, 0.0};
  for (int k = 1; k <= 50; ++k) m.step(0.01 * k, 0.002 * k * k, 0.03 * k, 0.02, none, 0.0);
  EXPECT_EQ(m.x(), 0.01 * 50);
  EXPECT_EQ(m.y(), 0.002 * 50 * 50);
  EXPECT_EQ(m.yaw(), 0.03 * 50);
  // A constant velocity error b (m/s) over n steps of dt: a position error n dt b.
  m.start(1, 0.0, 0.0, 0.0);
  const double bias[2] = {0.01, -0.02};
  for (int k = 1; k <= 100; ++k) m.step(0.0, 0.0, 0.0, 0.02, bias, 0.0);
  EXPECT_NEAR(m.x(), 100 * 0.02 * 0.01, 1e-15);
  EXPECT_NEAR(m.y(), -100 * 0.02 * 0.02, 1e-15);
  // A yaw-rate error w: the heading error grows as k dt w and rotates the walk. Walking straight
  // along +x at 1 m per step, the estimate bends left: after n steps, y ~ sum_k sin((k - 1) dt w).
  m.start(1, 0.0, 0.0, 0.0);
  const double w = 0.5, dt = 0.02;
  double expected_y = 0.0, expected_x = 0.0;
  for (int k = 1; k <= 40; ++k) {
    m.step(static_cast<double>(k), 0.0, 0.0, dt, none, w);
    expected_x += std::cos((k - 1) * dt * w);
    expected_y += std::sin((k - 1) * dt * w);
  }
  EXPECT_NEAR(m.yaw(), 40 * dt * w, 1e-12);
  EXPECT_NEAR(m.x(), expected_x, 1e-9);
  EXPECT_NEAR(m.y(), expected_y, 1e-9);
  EXPECT_GT(m.y(), 5.0);
}

TEST(QuaternionYaw, IsTheHexapodsYaw) {
  for (double yaw : {-2.5, 0.0, 1.0, 3.0})
    EXPECT_NEAR(quaternion_yaw(std::cos(yaw / 2), 0.0, 0.0, std::sin(yaw / 2)), yaw, 1e-12);
}

}  // namespace
}  // namespace eqd
