// The sensor and actuator noise model shared by the simulated robot tasks: configuration keys,
// per-rollout noise streams, and the pose measurement (tracking or odometry). docs/noise.md.
#include "extract_qd/tasks/sensor_noise.hpp"

#include <algorithm>
#include <cmath>
#include <sstream>
#include <stdexcept>

#include "extract_qd/core/config_yaml.hpp"

namespace eqd {

bool SensorNoiseConfig::observation_on() const {
  return joint_position > 0 || joint_position_bias > 0 || joint_velocity > 0 || joint_velocity_bias > 0 ||
         orientation > 0 || orientation_bias > 0 || angular_velocity > 0 || angular_velocity_bias > 0 ||
         linear_velocity > 0 || linear_velocity_bias > 0 || body_position > 0 || body_position_bias > 0;
}
bool SensorNoiseConfig::actuator_on() const {
  return actuator_torque > 0 || actuator_position > 0 || actuator_gain > 0;
}
bool SensorNoiseConfig::measurement_on() const { return pose_measurement != PoseMeasurement::kExact; }
bool SensorNoiseConfig::physics_on() const {
  return friction_scale_min != 1.0 || friction_scale_max != 1.0 || mass_scale_min != 1.0 || mass_scale_max != 1.0;
}

bool operator==(const SensorNoiseConfig& a, const SensorNoiseConfig& b) {
  return a.joint_position == b.joint_position && a.joint_position_bias == b.joint_position_bias &&
         a.joint_velocity == b.joint_velocity && a.joint_velocity_bias == b.joint_velocity_bias &&
         a.orientation == b.orientation && a.orientation_bias == b.orientation_bias &&
         a.angular_velocity == b.angular_velocity && a.angular_velocity_bias == b.angular_velocity_bias &&
         a.linear_velocity == b.linear_velocity && a.linear_velocity_bias == b.linear_velocity_bias &&
         a.body_position == b.body_position && a.body_position_bias == b.body_position_bias &&
         a.contact_flip == b.contact_flip && a.actuator_torque == b.actuator_torque &&
         a.actuator_position == b.actuator_position && a.actuator_gain == b.actuator_gain &&
         a.pose_measurement == b.pose_measurement && a.tracking_position == b.tracking_position &&
         a.tracking_heading == b.tracking_heading && a.friction_scale_min == b.friction_scale_min &&
         a.friction_scale_max == b.friction_scale_max && a.mass_scale_min == b.mass_scale_min &&
         a.mass_scale_max == b.mass_scale_max;
}

namespace {

constexpr double kMaxSd = 1e6;

// [min, max] factors: a list of two numbers, 0 < min <= max <= 10.
void read_range(const YAML::Node& node, const ConfigReader& r, const std::string& key, double& lo, double& hi) {
  if (!r.has(key)) return;
  const YAML::Node v = node[key];
  const auto bad = [&](const std::string& why) {
    return std::invalid_argument("config key '" + r.path(key) + "' must be a list [min, max] of factors with " +
                                 "0 < min <= max <= 10" + (why.empty() ? "" : ": " + why));
  };
  if (!v.IsSequence() || v.size() != 2) throw bad("");
  double a = 0.0, b = 0.0;
  try {
    a = v[0].as<double>();
    b = v[1].as<double>();
  } catch (const YAML::Exception&) {
    throw bad("not numbers");
  }
  if (!std::isfinite(a) || !std::isfinite(b) || !(a > 0.0) || a > b || b > 10.0) {
    std::ostringstream got;
    got << "got [" << a << ", " << b << "]";
    throw bad(got.str());
  }
  lo = a;
  hi = b;
}

}  // namespace

SensorNoiseConfig sensor_noise_from_yaml(const YAML::Node& task_node, const std::string& prefix,
                                         const SensorNoiseScope& scope, const SensorNoiseConfig& defaults) {
  SensorNoiseConfig c = defaults;
  const ConfigReader task(task_node, prefix);
  if (!task.has("sensor_noise")) return c;
  const YAML::Node node = task_node["sensor_noise"];
  const ConfigReader r = task.child("sensor_noise");  // throws naming the key unless a map

  // Keys every robot task has, then the ones that depend on what the robot senses and drives.
  std::vector<std::string> known = {"angular_velocity",     "angular_velocity_bias", "linear_velocity",
                                    "linear_velocity_bias", "actuator_gain",         "pose_measurement",
                                    "tracking_position",    "friction_scale",        "mass_scale"};
  struct Absent {
    std::vector<std::string> keys;
    bool present;
    std::string why;
  };
  const Absent optional[] = {
      {{"joint_position", "joint_position_bias", "joint_velocity", "joint_velocity_bias"},
       scope.joints,
       "its controller reads no joint sensors (an open-loop gait; its servos' errors are " +
           r.path("actuator_position") + ")"},
      {{"orientation", "orientation_bias"}, scope.orientation, "its controller reads no body orientation"},
      {{"body_position", "body_position_bias"}, scope.body_position, "its controller reads no body position"},
      {{"contact_flip"}, scope.contacts, "neither its controller nor its descriptor reads foot contacts"},
      {{"actuator_torque"},
       scope.torque_actuators,
       "its joints are position servos: their command noise is " + r.path("actuator_position") + " (rad)"},
      {{"actuator_position"},
       !scope.torque_actuators,
       "its joints are torque-driven: their command noise is " + r.path("actuator_torque") + " (N m)"},
      {{"tracking_heading"}, scope.heading, "neither its fitness nor its descriptor reads the heading"},
  };
  for (const Absent& a : optional) {
    for (const std::string& k : a.keys) {
      if (a.present) {
        known.push_back(k);
      } else if (r.has(k)) {
        throw std::invalid_argument("config key '" + r.path(k) + "' does not apply to task " + scope.task + ": " +
                                    a.why);
      }
    }
  }
  r.reject_unknown(known);

  const auto sd = [&](const char* key, double fallback) { return r.real_in(key, fallback, 0.0, kMaxSd); };
  c.joint_position = sd("joint_position", c.joint_position);
  c.joint_position_bias = sd("joint_position_bias", c.joint_position_bias);
  c.joint_velocity = sd("joint_velocity", c.joint_velocity);
  c.joint_velocity_bias = sd("joint_velocity_bias", c.joint_velocity_bias);
  c.orientation = sd("orientation", c.orientation);
  c.orientation_bias = sd("orientation_bias", c.orientation_bias);
  c.angular_velocity = sd("angular_velocity", c.angular_velocity);
  c.angular_velocity_bias = sd("angular_velocity_bias", c.angular_velocity_bias);
  c.linear_velocity = sd("linear_velocity", c.linear_velocity);
  c.linear_velocity_bias = sd("linear_velocity_bias", c.linear_velocity_bias);
  c.body_position = sd("body_position", c.body_position);
  c.body_position_bias = sd("body_position_bias", c.body_position_bias);
  c.contact_flip = r.real_in("contact_flip", c.contact_flip, 0.0, 0.5);  // beyond 0.5: an inverted sensor
  c.actuator_torque = sd("actuator_torque", c.actuator_torque);
  c.actuator_position = sd("actuator_position", c.actuator_position);
  c.actuator_gain = r.real_in("actuator_gain", c.actuator_gain, 0.0, 0.3);  // 1 + g >= 0.1 after the 3-sd clip
  const char* modes[] = {"exact", "tracking", "odometry"};
  const std::string mode =
      r.choice("pose_measurement", modes[static_cast<int>(c.pose_measurement)], {"exact", "tracking", "odometry"});
  c.pose_measurement = mode == "tracking"   ? PoseMeasurement::kTracking
                       : mode == "odometry" ? PoseMeasurement::kOdometry
                                            : PoseMeasurement::kExact;
  c.tracking_position = sd("tracking_position", c.tracking_position);
  c.tracking_heading = sd("tracking_heading", c.tracking_heading);
  read_range(node, r, "friction_scale", c.friction_scale_min, c.friction_scale_max);
  read_range(node, r, "mass_scale", c.mass_scale_min, c.mass_scale_max);

  // A noise that nothing would read is a configuration error, not a silent no-op.
  if (c.pose_measurement != PoseMeasurement::kTracking) {
    for (const char* k : {"tracking_position", "tracking_heading"}) {
      const double v = std::string(k) == "tracking_position" ? c.tracking_position : c.tracking_heading;
      if (v > 0.0)
        throw std::invalid_argument("config key '" + r.path(k) + "' needs " + r.path("pose_measurement") +
                                    ": tracking (it is " + mode + ")");
    }
  }
  if (!scope.velocities_observed && c.pose_measurement != PoseMeasurement::kOdometry) {
    const std::pair<const char*, double> velocity_keys[] = {{"angular_velocity", c.angular_velocity},
                                                            {"angular_velocity_bias", c.angular_velocity_bias},
                                                            {"linear_velocity", c.linear_velocity},
                                                            {"linear_velocity_bias", c.linear_velocity_bias}};
    for (const auto& [k, v] : velocity_keys) {
      if (v > 0.0)
        throw std::invalid_argument("config key '" + r.path(k) + "' has no effect on task " + scope.task +
                                    ": its controller reads no velocities, so they only enter through " +
                                    r.path("pose_measurement") + ": odometry (it is " + mode + ")");
    }
  }
  return c;
}

std::uint64_t noise_stream_seed(std::uint64_t sample_seed, NoiseStream stream) {
  return derive_seed(sample_seed, static_cast<std::uint64_t>(stream));
}

NoiseChannel::NoiseChannel(double sd, double bias_sd, int dims)
    : on_((sd > 0.0 || bias_sd > 0.0) && dims > 0),
      sd_(sd),
      bias_sd_(bias_sd),
      dims_(dims),
      bias_(static_cast<std::size_t>(std::max(dims, 0)), 0.0),
      last_(static_cast<std::size_t>(std::max(dims, 0)), 0.0) {}

void NoiseChannel::start(std::uint64_t seed) {
  if (!on_) return;
  rng_ = NoiseRng(seed);
  normal_.reset();
  for (double& b : bias_) b = bias_sd_ > 0.0 ? bias_sd_ * normal_(rng_) : 0.0;
}

void NoiseChannel::apply(double* values) {
  if (!on_) return;
  for (int i = 0; i < dims_; ++i) {
    const auto k = static_cast<std::size_t>(i);
    const double n = (sd_ > 0.0 ? sd_ * normal_(rng_) : 0.0) + bias_[k];
    last_[k] = n;
    values[i] += n;
  }
}

RolloutNoise::RolloutNoise(const SensorNoiseConfig& c, const SensorLayout& layout)
    : joint_position(c.joint_position, c.joint_position_bias, layout.joints),
      joint_velocity(c.joint_velocity, c.joint_velocity_bias, layout.joints),
      orientation(c.orientation, c.orientation_bias, layout.orientation),
      angular_velocity(c.angular_velocity, c.angular_velocity_bias, layout.angular_velocity),
      linear_velocity(c.linear_velocity, c.linear_velocity_bias, layout.linear_velocity),
      body_position(c.body_position, c.body_position_bias, layout.body_position),
      actuator(std::max(c.actuator_torque, c.actuator_position), 0.0, layout.actuators),
      config_(c),
      layout_(layout) {}

void RolloutNoise::start(std::uint64_t seed) {
  joint_position.start(noise_stream_seed(seed, NoiseStream::kJointPosition));
  joint_velocity.start(noise_stream_seed(seed, NoiseStream::kJointVelocity));
  orientation.start(noise_stream_seed(seed, NoiseStream::kOrientation));
  angular_velocity.start(noise_stream_seed(seed, NoiseStream::kAngularVelocity));
  linear_velocity.start(noise_stream_seed(seed, NoiseStream::kLinearVelocity));
  body_position.start(noise_stream_seed(seed, NoiseStream::kBodyPosition));
  actuator.start(noise_stream_seed(seed, NoiseStream::kActuator));
  if (config_.contact_flip > 0.0) {
    contact_rng_ = NoiseRng(noise_stream_seed(seed, NoiseStream::kContact));
    unit_.reset();
  }
  gains_.clear();
  if (config_.actuator_gain > 0.0) {
    NoiseRng rng(noise_stream_seed(seed, NoiseStream::kActuatorGain));
    std::normal_distribution<double> normal(0.0, 1.0);
    const double s = config_.actuator_gain;
    for (int j = 0; j < layout_.actuators; ++j) gains_.push_back(1.0 + std::clamp(s * normal(rng), -3.0 * s, 3.0 * s));
  }
  friction_scale_ = config_.friction_scale_min;
  if (config_.friction_scale_max > config_.friction_scale_min) {
    NoiseRng rng(noise_stream_seed(seed, NoiseStream::kFriction));
    friction_scale_ =
        std::uniform_real_distribution<double>(config_.friction_scale_min, config_.friction_scale_max)(rng);
  }
  masses_.clear();
  if (config_.mass_scale_min != 1.0 || config_.mass_scale_max != 1.0) {
    NoiseRng rng(noise_stream_seed(seed, NoiseStream::kMass));
    std::uniform_real_distribution<double> u(config_.mass_scale_min, config_.mass_scale_max);
    for (int b = 0; b < layout_.bodies; ++b)
      masses_.push_back(config_.mass_scale_max > config_.mass_scale_min ? u(rng) : config_.mass_scale_min);
  }
}

void RolloutNoise::perturb_quaternion(double* q) {
  if (!orientation.on()) return;
  double v[3] = {0.0, 0.0, 0.0};
  orientation.apply(v);
  const double angle = std::sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2]);
  if (!(angle > 0.0)) return;
  const double s = std::sin(0.5 * angle) / angle;
  const double e[4] = {std::cos(0.5 * angle), s * v[0], s * v[1], s * v[2]};
  const double w = q[0] * e[0] - q[1] * e[1] - q[2] * e[2] - q[3] * e[3];
  const double x = q[0] * e[1] + q[1] * e[0] + q[2] * e[3] - q[3] * e[2];
  const double y = q[0] * e[2] - q[1] * e[3] + q[2] * e[0] + q[3] * e[1];
  const double z = q[0] * e[3] + q[1] * e[2] - q[2] * e[1] + q[3] * e[0];
  q[0] = w;
  q[1] = x;
  q[2] = y;
  q[3] = z;
}

bool RolloutNoise::flip_contact() {
  if (!(config_.contact_flip > 0.0)) return false;
  return unit_(contact_rng_) < config_.contact_flip;
}

PoseMeter::PoseMeter(const SensorNoiseConfig& c, bool planar)
    : mode_(c.pose_measurement),
      planar_(planar),
      position_noise_(c.pose_measurement == PoseMeasurement::kTracking ? c.tracking_position : 0.0, 0.0,
                      planar ? 1 : 2),
      heading_noise_(c.pose_measurement == PoseMeasurement::kTracking && !planar ? c.tracking_heading : 0.0, 0.0, 1) {}

void PoseMeter::track() {
  double p[2] = {true_x_, true_y_};
  position_noise_.apply(p);
  double h = true_yaw_;
  heading_noise_.apply(&h);
  x_ = p[0];
  y_ = planar_ ? true_y_ : p[1];
  yaw_ = h;
}

void PoseMeter::start(std::uint64_t sample_seed, double x, double y, double yaw) {
  position_noise_.start(noise_stream_seed(sample_seed, NoiseStream::kTrackingPosition));
  heading_noise_.start(noise_stream_seed(sample_seed, NoiseStream::kTrackingHeading));
  true_x_ = x;
  true_y_ = y;
  true_yaw_ = yaw;
  error_x_ = error_y_ = error_yaw_ = 0.0;
  x_ = x;
  y_ = y;
  yaw_ = yaw;
  if (mode_ == PoseMeasurement::kTracking) track();
}

void PoseMeter::step(double x, double y, double yaw, double dt, const double* velocity_noise, double yaw_rate_noise) {
  const double dx = x - true_x_;
  const double dy = y - true_y_;
  true_x_ = x;
  true_y_ = y;
  true_yaw_ = yaw;
  if (mode_ == PoseMeasurement::kExact) {
    x_ = x;
    y_ = y;
    yaw_ = yaw;
  } else if (mode_ == PoseMeasurement::kTracking) {
    track();
  } else if (planar_) {
    error_x_ += dt * velocity_noise[0];
    x_ = x + error_x_;
    y_ = y;
    yaw_ = yaw;
  } else {
    // The heading error accumulated so far rotates this step's displacement (dead reckoning
    // integrates the sensed velocity in the estimated heading); then the sensors' own noise.
    const double c = std::cos(error_yaw_);
    const double s = std::sin(error_yaw_);
    error_x_ += (c - 1.0) * dx - s * dy + dt * velocity_noise[0];
    error_y_ += s * dx + (c - 1.0) * dy + dt * velocity_noise[1];
    error_yaw_ += dt * yaw_rate_noise;
    x_ = x + error_x_;
    y_ = y + error_y_;
    yaw_ = yaw + error_yaw_;
  }
}

double quaternion_yaw(double w, double x, double y, double z) {
  return std::atan2(2.0 * (w * z - x * y), w * w + x * x - y * y - z * z);
}

}  // namespace eqd
