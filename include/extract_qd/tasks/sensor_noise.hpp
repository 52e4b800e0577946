#pragma once
// Sensor and actuator noise injected where a robot meets it (docs/noise.md): on what the
// controller reads at every control step, on the commands its motors follow, on the pose that
// fitness and descriptor are computed from, and on the physical parameters of each rollout. One
// model for every simulated robot task (`task.sensor_noise`), all zero by default.
//
// Every draw of a rollout comes from streams derived from the sample's seed (the job's noise seed
// and the sample index) and the stream's own tag, one stream per noise source: a source's draws
// never depend on whether another source is on, and nothing depends on workers, threads or ROS.
#include <yaml-cpp/yaml.h>

#include <cstdint>
#include <random>
#include <string>
#include <vector>

#include "extract_qd/core/random.hpp"

namespace eqd {

// Where fitness and descriptor read the robot's pose from.
enum class PoseMeasurement {
  kExact,     // the simulator's pose (the paper's tasks)
  kTracking,  // an external tracking system: the pose plus white Gaussian noise at every step
  kOdometry,  // dead reckoning from the noisy velocity and yaw-rate sensors: errors accumulate
};

struct SensorNoiseConfig {
  // Observation noise, per control step, on every value the controller reads: Gaussian standard
  // deviation, and the standard deviation of a bias drawn once per rollout per value.
  double joint_position = 0.0, joint_position_bias = 0.0;      // rad
  double joint_velocity = 0.0, joint_velocity_bias = 0.0;      // rad/s
  double orientation = 0.0, orientation_bias = 0.0;            // rad, per rotation axis (IMU attitude)
  double angular_velocity = 0.0, angular_velocity_bias = 0.0;  // rad/s (gyroscope), world frame
  double linear_velocity = 0.0, linear_velocity_bias = 0.0;    // m/s (velocity estimate), world frame
  double body_position = 0.0, body_position_bias = 0.0;        // m (torso height, the ant's x, y)
  double contact_flip = 0.0;  // probability that a foot-contact reading is flipped, per foot and step
  // Actuator noise: Gaussian per control step on each command, and a per-rollout strength error
  // (the motor applies (1 + g) times the torque its driver means, limits included).
  double actuator_torque = 0.0;    // N m, torque-driven joints (the MuJoCo locomotion robots)
  double actuator_position = 0.0;  // rad, position-servo targets (the hexapod)
  double actuator_gain = 0.0;      // standard deviation of g, per joint; g clipped to +-3 sd
  // Measurement of the pose that fitness and descriptor are computed from.
  PoseMeasurement pose_measurement = PoseMeasurement::kExact;
  double tracking_position = 0.0;  // m, per coordinate and step (pose_measurement: tracking)
  double tracking_heading = 0.0;   // rad, per step (tracking; robots whose heading counts)
  // Physical parameters varied per rollout: factors drawn uniformly in [min, max].
  double friction_scale_min = 1.0, friction_scale_max = 1.0;  // one factor on every sliding friction
  double mass_scale_min = 1.0, mass_scale_max = 1.0;          // one factor per link (mass and inertia)

  bool observation_on() const;
  bool actuator_on() const;
  bool measurement_on() const;  // pose_measurement other than exact
  bool physics_on() const;
  // The simulated trajectory of an open-loop controller depends on these only.
  bool trajectory_on() const { return actuator_on() || physics_on(); }
  bool any() const { return observation_on() || contact_flip > 0.0 || trajectory_on() || measurement_on(); }
};

// Which parts of the model a task has: a key whose sensor the task lacks is refused, naming it
// and saying why, so a configured noise never silently does nothing.
struct SensorNoiseScope {
  std::string task;                  // for messages
  bool joints = false;               // the controller reads joint angles and velocities
  bool orientation = false;          // ... the body orientation
  bool body_position = false;        // ... the torso height (and position)
  bool velocities_observed = false;  // ... the body linear and angular velocities
  bool contacts = false;             // the descriptor counts foot contacts
  bool torque_actuators = false;     // commands are torques (else position targets)
  bool heading = false;              // fitness or descriptor uses the heading (tracking_heading)
};

// Reads `<prefix>.sensor_noise` (absent: `defaults`); every key validated, errors name the key.
SensorNoiseConfig sensor_noise_from_yaml(const YAML::Node& task_node, const std::string& prefix,
                                         const SensorNoiseScope& scope, const SensorNoiseConfig& defaults);
bool operator==(const SensorNoiseConfig& a, const SensorNoiseConfig& b);
inline bool operator!=(const SensorNoiseConfig& a, const SensorNoiseConfig& b) { return !(a == b); }

// Stream tags (derive_seed(sample seed, tag)): one stream per source.
enum class NoiseStream : std::uint64_t {
  kJointPosition = 0x6e6f697365000001ULL,
  kJointVelocity,
  kOrientation,
  kAngularVelocity,
  kLinearVelocity,
  kBodyPosition,
  kContact,
  kActuator,
  kActuatorGain,
  kTrackingPosition,
  kTrackingHeading,
  kFriction,
  kMass,
};
std::uint64_t noise_stream_seed(std::uint64_t sample_seed, NoiseStream stream);

// One sensor (or command) of `dims` values: per call, sd x N(0, 1) per value plus the rollout's
// bias (bias_sd x N(0, 1) per value, drawn first when the rollout starts). Off (sd and bias 0):
// apply() changes nothing and draws nothing.
class NoiseChannel {
 public:
  NoiseChannel() = default;
  NoiseChannel(double sd, double bias_sd, int dims);
  bool on() const { return on_; }
  int dims() const { return dims_; }
  void start(std::uint64_t seed);                      // a new rollout: reseed, draw the biases
  void apply(double* values);                          // values[0..dims) += noise; remembered as last()
  const double* last() const { return last_.data(); }  // what the last apply() added (zeros if off)

 private:
  bool on_ = false;
  double sd_ = 0.0, bias_sd_ = 0.0;
  int dims_ = 0;
  NoiseRng rng_{0};
  std::normal_distribution<double> normal_{0.0, 1.0};
  std::vector<double> bias_, last_;
};

// How many values each sensor has on a robot.
struct SensorLayout {
  int joints = 0;
  int orientation = 0;       // 1: a planar pitch angle; 3: a rotation vector on a quaternion
  int angular_velocity = 0;  // 1 (planar pitch rate; the hexapod's yaw rate) or 3
  int linear_velocity = 0;   // 2 (planar x, z; the hexapod's x, y) or 3
  int body_position = 0;
  int feet = 0;
  int actuators = 0;
  int bodies = 0;  // links whose mass may vary
};

// The per-rollout state of every noise source of one worker. start() before each rollout.
class RolloutNoise {
 public:
  RolloutNoise(const SensorNoiseConfig& config, const SensorLayout& layout);
  const SensorNoiseConfig& config() const { return config_; }
  // A new rollout: every stream reseeded from the sample seed; biases, motor gains and physical
  // factors drawn.
  void start(std::uint64_t sample_seed);

  NoiseChannel joint_position, joint_velocity, orientation, angular_velocity, linear_velocity, body_position;
  NoiseChannel actuator;  // torque (N m) or target (rad) noise per command
  // Perturbs a unit quaternion (w, x, y, z) by this step's orientation noise, a rotation vector
  // applied in the body frame: q <- q (x) exp(noise / 2).
  void perturb_quaternion(double* q);
  bool flip_contact();  // true with probability contact_flip (one draw per call when on)

  double gain(int actuator) const { return gains_.empty() ? 1.0 : gains_[static_cast<std::size_t>(actuator)]; }
  bool has_gains() const { return !gains_.empty(); }
  double friction_scale() const { return friction_scale_; }
  double mass_scale(int body) const { return masses_.empty() ? 1.0 : masses_[static_cast<std::size_t>(body)]; }
  bool has_mass_scales() const { return !masses_.empty(); }
  const std::vector<double>& gains() const { return gains_; }         // per actuator; empty: nominal
  const std::vector<double>& mass_scales() const { return masses_; }  // per body; empty: nominal

 private:
  SensorNoiseConfig config_;
  SensorLayout layout_;
  NoiseRng contact_rng_{0};
  std::uniform_real_distribution<double> unit_{0.0, 1.0};
  std::vector<double> gains_, masses_;
  double friction_scale_ = 1.0;
};

// The pose that fitness and descriptor read, as the configured measurement reports it. Planar
// robots use x only (y and yaw stay 0 and exact). Exact: the true pose, bit for bit.
// Tracking: the true pose plus N(0, tracking_position) per coordinate and N(0, tracking_heading)
// on the yaw, independently at every reading. Odometry: the pose is integrated from the step's
// displacement as the velocity and yaw-rate sensors report it: a heading error e (rad) grows by
// dt x (yaw-rate noise) per step and rotates each step's displacement; a position error grows by
// dt x (velocity noise) per step; both start at 0 at the start pose. With zero sensor noise the
// odometry pose equals the true pose exactly.
class PoseMeter {
 public:
  PoseMeter(const SensorNoiseConfig& config, bool planar);
  // A new rollout from the true start pose; a tracking system measures it too.
  void start(std::uint64_t sample_seed, double x, double y, double yaw);
  // After a control step of dt seconds: the true pose, and this step's velocity-sensor noise
  // (world x, y, m/s; planar: x) and yaw-rate noise (rad/s) as the sensors read them.
  void step(double x, double y, double yaw, double dt, const double* velocity_noise, double yaw_rate_noise);
  double x() const { return x_; }
  double y() const { return y_; }
  double yaw() const { return yaw_; }

 private:
  void track();
  PoseMeasurement mode_;
  bool planar_;
  NoiseChannel position_noise_, heading_noise_;
  double true_x_ = 0.0, true_y_ = 0.0, true_yaw_ = 0.0;
  double error_x_ = 0.0, error_y_ = 0.0, error_yaw_ = 0.0;  // odometry
  double x_ = 0.0, y_ = 0.0, yaw_ = 0.0;
};

// Yaw (rad) of a unit quaternion (w, x, y, z), Brax's Euler z angle (intrinsic x-y'-z'').
double quaternion_yaw(double w, double x, double y, double z);

}  // namespace eqd
