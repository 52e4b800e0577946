// Task presets and YAML parsing of the MuJoCo locomotion tasks. The values and their sources are
// documented in docs/tasks.md, docs/mujoco_tasks.md and config/tasks/<name>.yaml.
#include <cstdlib>
#include <limits>
#include <stdexcept>
#include <string>
#include <vector>

#include "extract_qd/core/config_yaml.hpp"
#include "extract_qd/tasks/mujoco/locomotion.hpp"

#ifndef EXTRACT_QD_SOURCE_URDF_DIR
#define EXTRACT_QD_SOURCE_URDF_DIR "urdf"
#endif

namespace eqd {

std::vector<std::string> locomotion_task_names() {
  return {"walker", "ant", "qdrl_walker", "qdrl_cheetah", "qdrl_ant", "walker_sensor_noise", "ant_sensor_noise"};
}

SensorNoiseScope locomotion_noise_scope(const LocomotionConfig& c) {
  SensorNoiseScope s;
  s.task = c.name;
  s.joints = s.orientation = s.body_position = s.velocities_observed = true;  // Brax's observations
  s.contacts = c.descriptor == LocomotionDescriptor::kFeetContact;
  s.torque_actuators = true;  // motors with gears
  s.heading = false;          // no fitness term or descriptor reads the yaw
  return s;
}

namespace {

// The sensor noise of the named tasks. Every magnitude, its unit and its reasoning are in
// docs/noise.md ("Named tasks"); each is "typical of" a sensor class, not a datasheet value.
SensorNoiseConfig walker_sensor_noise() {
  SensorNoiseConfig n;
  n.joint_position = 0.0005;      // rad: 12-bit magnetic encoder, LSB 2 pi / 4096, quantisation sd LSB / sqrt(12)
  n.joint_position_bias = 0.003;  // rad: zero-offset calibration within ~2 LSB (our choice)
  n.joint_velocity = 0.08;      // rad/s: finite difference of two such readings 0.008 s apart, sqrt(2) 0.44e-3 / 0.008
  n.orientation = 0.002;        // rad: attitude filter of an MPU-6050-class IMU at 125 Hz
  n.orientation_bias = 0.01;    // rad: mounting and filter error, ~0.6 degrees (our choice)
  n.angular_velocity = 0.0007;  // rad/s: gyro noise density 0.005 deg/s/sqrt(Hz) over the 62.5 Hz Nyquist band
  n.angular_velocity_bias = 0.001;  // rad/s: residual bias after a start-up calibration (our choice)
  n.linear_velocity = 0.05;         // m/s: a legged robot's IMU + kinematics velocity estimate (our choice)
  n.linear_velocity_bias = 0.01;    // m/s
  n.body_position = 0.002;          // m: torso height from leg kinematics (our choice)
  n.body_position_bias = 0.005;     // m
  n.contact_flip = 0.02;            // a thresholded foot-force reading chattering at touchdown (our choice)
  n.actuator_torque = 1.0;          // N m: 1 % of the 100 N m motors (gear 100), torque ripple of a current loop
  n.actuator_gain = 0.05;           // motor-to-motor torque-constant spread, +-10 % at 2 sd
  n.pose_measurement = PoseMeasurement::kTracking;
  n.tracking_position = 0.0005;  // m: motion capture, sub-millimetre
  n.friction_scale_min = 0.8;    // floor friction +-20 % between trials (our choice)
  n.friction_scale_max = 1.2;
  n.mass_scale_min = 0.95;  // link masses +-5 %: cables, fasteners, battery (our choice)
  n.mass_scale_max = 1.05;
  return n;
}

SensorNoiseConfig ant_sensor_noise() {
  SensorNoiseConfig n = walker_sensor_noise();
  n.joint_velocity = 0.0125;    // rad/s: the same encoder differenced over the ant's 0.05 s step
  n.angular_velocity = 0.0003;  // rad/s: the same gyro over the 10 Hz Nyquist band of 20 Hz control
  n.contact_flip = 0.0;         // the ant's descriptor is its final position: nothing reads contacts
  n.actuator_torque = 1.5;      // N m: 1 % of the 150 N m motors (gear 150)
  n.pose_measurement = PoseMeasurement::kOdometry;  // a 60 m x 60 m arena: no motion capture
  n.tracking_position = 0.0;
  return n;
}

const char kSensorNoiseSuffix[] = "_sensor_noise";

}  // namespace

std::string model_directory() {
  if (const char* env = std::getenv("EXTRACT_QD_URDF_DIR"); env && *env) return env;
  return EXTRACT_QD_SOURCE_URDF_DIR;
}

std::string resolve_model_path(const std::string& model) {
  if (!model.empty() && model.front() == '/') return model;
  return model_directory() + "/" + model;
}

LocomotionConfig LocomotionConfig::defaults_for(const std::string& name) {
  // The named noise tasks: their base task's definition plus sensor noise (docs/noise.md).
  const std::string suffix = kSensorNoiseSuffix;
  if (name == "walker" + suffix || name == "ant" + suffix) {
    LocomotionConfig c = defaults_for(name.substr(0, name.size() - suffix.size()));
    c.name = name;
    c.sensor_noise = name == "walker" + suffix ? walker_sensor_noise() : ant_sensor_noise();
    return c;
  }
  const std::string& task_name = name;
  // Sources, per value, in docs/tasks.md: the paper's task tables first, then the authors' code
  // (Uncertain_Quality_Diversity at 47e71626), then Brax v1's environments, which they run.
  LocomotionConfig c;
  c.name = task_name;
  const bool qdrl = task_name.rfind("qdrl_", 0) == 0;
  if (task_name == "walker" || task_name == "qdrl_walker") {
    // Brax v1 Walker2d: dt 0.008, ctrl cost 1e-3, healthy z [0.7, 2], |pitch| <= 1.
    c.robot = Robot::kWalker;
    c.model = "walker.xml";
    c.frame_skip = 4;
    c.initial_state_noise = 0.05;  // paper tables: U(-0.05, 0.05); Brax's own default is 0.005
    c.ctrl_cost_weight = 0.001;
    c.survival_reward = 1.0;
    c.healthy_z_min = 0.7;
    c.healthy_z_max = 2.0;
    c.healthy_angle_max = 1.0;
    c.fitness_offset_per_step = 1.413;  // authors' reward_offset walker2d_uni
  } else if (task_name == "ant" || task_name == "qdrl_ant") {
    // Brax v1 Ant: dt 0.05, ctrl cost 0.5, healthy z [0.2, 1].
    c.robot = Robot::kAnt;
    c.model = "ant.xml";
    c.frame_skip = 5;
    c.initial_state_noise = 0.1;  // paper tables; also Brax's default
    c.ctrl_cost_weight = 0.5;
    c.survival_reward = 1.0;
    c.healthy_z_min = 0.2;
    c.healthy_z_max = 1.0;
    c.healthy_angle_max = std::numeric_limits<double>::infinity();
    c.observe_xy = true;              // paper tables: 29 observations (312 / 6600 genes); Brax's default has 27
    c.fitness_offset_per_step = 3.0;  // authors' reward_offset ant_omni
  } else if (task_name == "qdrl_cheetah") {
    // Brax v1 HalfCheetah: dt 0.05, ctrl cost 0.1, no health condition.
    c.robot = Robot::kHalfCheetah;
    c.model = "halfcheetah.xml";
    c.frame_skip = 5;
    c.initial_state_noise = 0.1;  // paper table; also Brax's default
    c.ctrl_cost_weight = 0.1;
    c.survival_reward = 0.0;
    c.terminate_when_unhealthy = false;
    c.healthy_z_min = -std::numeric_limits<double>::infinity();
    c.healthy_z_max = std::numeric_limits<double>::infinity();
    c.healthy_angle_max = std::numeric_limits<double>::infinity();
    c.fitness_offset_per_step = 9.231;  // authors' reward_offset halfcheetah_uni
  } else {
    throw std::invalid_argument("config key 'task.name': '" + task_name + "' is not a MuJoCo locomotion task");
  }
  if (task_name == "ant") {
    c.descriptor = LocomotionDescriptor::kFinalPosition;
    c.forward_reward_weight = 0.0;  // ant_omni: NoForwardRewardWrapper
    c.position_bound = 30.0;        // ant_omni: final (x, y) clipped to [-30, 30]^2
    c.cells_per_dimension = {32, 32};
  } else {
    c.descriptor = LocomotionDescriptor::kFeetContact;
    c.forward_reward_weight = 1.0;
  }
  if (task_name == "walker") c.cells_per_dimension = {16, 16};
  if (task_name == "qdrl_ant") c.fitness_offset_per_step = 3.24;  // authors' reward_offset ant_uni
  c.episode_length = 1000;  // QD-RL table: 1000; main study: the authors' main.py default
  if (qdrl) {
    c.hidden_layers = {64, 64};
    c.cells_per_dimension = task_name == "qdrl_ant" ? std::vector<int>{6, 6, 6, 6} : std::vector<int>{32, 32};
  } else {
    // Paper: "hidden layer of size 8"; the walker's 270 genes need two of them, the ant's 312 one.
    c.hidden_layers = task_name == "walker" ? std::vector<int>{8, 8} : std::vector<int>{8};
  }
  return c;
}

namespace {

std::vector<int> int_list(const YAML::Node& node, const ConfigReader& r, const std::string& key, bool allow_empty,
                          int minimum) {
  const YAML::Node v = node[key];
  std::vector<int> out;
  const auto bad = [&] {
    return std::invalid_argument("config key '" + r.path(key) + "' must be " +
                                 (allow_empty ? "a list" : "a non-empty list") +
                                 " of integers >= " + std::to_string(minimum));
  };
  if (v.IsScalar()) {
    out.push_back(0);
  } else if (!v.IsSequence()) {
    throw bad();
  }
  try {
    if (v.IsScalar()) {
      out[0] = v.as<int>();
    } else {
      for (const auto& item : v) out.push_back(item.as<int>());
    }
  } catch (const YAML::Exception&) {
    throw bad();
  }
  if (out.empty() && !allow_empty) throw bad();
  for (int x : out)
    if (x < minimum) throw bad();
  return out;
}

bool boolean(const YAML::Node& node, const ConfigReader& r, const std::string& key, bool fallback) {
  if (!r.has(key)) return fallback;
  try {
    return node[key].as<bool>();
  } catch (const YAML::Exception&) {
    throw std::invalid_argument("config key '" + r.path(key) + "' must be true or false");
  }
}

}  // namespace

LocomotionConfig LocomotionConfig::from_yaml(const YAML::Node& node, const std::string& prefix) {
  const ConfigReader r(node, prefix);
  const std::string name = r.string("name", "walker");
  LocomotionConfig c = defaults_for(name);
  const bool planar = c.robot != Robot::kAnt;
  const bool position = c.descriptor == LocomotionDescriptor::kFinalPosition;
  if (planar && position) throw std::logic_error("planar final-position task");
  // Keys meaningful for this task only, so a key of another task is reported as unknown.
  std::vector<std::string> known{"name",
                                 "model",
                                 "episode_length",
                                 "frame_skip",
                                 "hidden_layers",
                                 "hidden_activation",
                                 "initial_state_noise",
                                 "fitness_noise",
                                 "descriptor_noise",
                                 "forward_reward_weight",
                                 "ctrl_cost_weight",
                                 "survival_reward",
                                 "terminate_when_unhealthy",
                                 "healthy_z_min",
                                 "healthy_z_max",
                                 "cells_per_dimension",
                                 "fitness_offset_per_step",
                                 "genotype_bound",
                                 "sensor_noise"};
  if (planar) {
    known.push_back("healthy_angle_max");
  } else {
    known.insert(known.end(), {"observe_xy", "contact_cost_weight"});
    if (position) known.push_back("position_bound");
  }
  r.reject_unknown(known);
  constexpr double kBig = 1e9;
  const double inf = std::numeric_limits<double>::infinity();
  c.model = r.string("model", c.model);
  if (c.model.empty()) throw std::invalid_argument("config key '" + r.path("model") + "' must not be empty");
  c.episode_length = r.count("episode_length", c.episode_length, 1);
  c.frame_skip = r.count("frame_skip", c.frame_skip, 1);
  if (r.has("hidden_layers")) c.hidden_layers = int_list(node, r, "hidden_layers", true, 1);
  c.hidden_activation = r.choice("hidden_activation", c.hidden_activation == HiddenActivation::kRelu ? "relu" : "tanh",
                                 {"relu", "tanh"}) == "relu"
                            ? HiddenActivation::kRelu
                            : HiddenActivation::kTanh;
  if (!planar) c.observe_xy = boolean(node, r, "observe_xy", c.observe_xy);
  c.initial_state_noise = r.real_in("initial_state_noise", c.initial_state_noise, 0.0, kBig);
  c.fitness_noise = r.real_in("fitness_noise", c.fitness_noise, 0.0, kBig);
  c.descriptor_noise = r.real_in("descriptor_noise", c.descriptor_noise, 0.0, kBig);
  c.forward_reward_weight = r.real_in("forward_reward_weight", c.forward_reward_weight, -kBig, kBig);
  c.ctrl_cost_weight = r.real_in("ctrl_cost_weight", c.ctrl_cost_weight, 0.0, kBig);
  if (!planar) c.contact_cost_weight = r.real_in("contact_cost_weight", c.contact_cost_weight, 0.0, kBig);
  c.survival_reward = r.real_in("survival_reward", c.survival_reward, -kBig, kBig);
  c.terminate_when_unhealthy = boolean(node, r, "terminate_when_unhealthy", c.terminate_when_unhealthy);
  c.healthy_z_min = r.real_in("healthy_z_min", c.healthy_z_min, -inf, inf);
  c.healthy_z_max = r.real_in("healthy_z_max", c.healthy_z_max, -inf, inf);
  if (!(c.healthy_z_min < c.healthy_z_max))
    throw std::invalid_argument("config keys '" + r.path("healthy_z_min") + "' and '" + r.path("healthy_z_max") +
                                "': the minimum must be below the maximum");
  if (planar) c.healthy_angle_max = r.real_in("healthy_angle_max", c.healthy_angle_max, 0.0, inf);
  if (position) {
    c.position_bound = r.real_in("position_bound", c.position_bound, 0.0, kBig);
    if (!(c.position_bound > 0.0))
      throw std::invalid_argument("config key '" + r.path("position_bound") + "' must be > 0");
  }
  if (r.has("cells_per_dimension")) {
    std::vector<int> cells = int_list(node, r, "cells_per_dimension", false, 1);
    const std::size_t dim = c.cells_per_dimension.size();
    if (cells.size() == 1) cells.assign(dim, cells[0]);
    if (cells.size() != dim)
      throw std::invalid_argument("config key '" + r.path("cells_per_dimension") + "' needs 1 or " +
                                  std::to_string(dim) + " values (descriptor dimensions)");
    c.cells_per_dimension = cells;
  }
  c.fitness_offset_per_step = r.real_in("fitness_offset_per_step", c.fitness_offset_per_step, -kBig, kBig);
  c.genotype_bound = r.real_in("genotype_bound", c.genotype_bound, 1e-9, kBig);
  c.sensor_noise = sensor_noise_from_yaml(node, prefix, locomotion_noise_scope(c), c.sensor_noise);
  return c;
}

}  // namespace eqd
