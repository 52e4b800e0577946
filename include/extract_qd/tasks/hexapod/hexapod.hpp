#pragma once
// The hexapod task of the Extract-QD paper: 24 genes drive 18 joints through periodic functions;
// fitness = minus the direction error summed over every controller step (the authors'
// HexapodAngleDiff), the episode ends when the torso leaves a height band; descriptor = final
// (x, y) in metres. Runs on Bullet or MuJoCo with the same meaning for every key. See
// docs/hexapod.md for the robot and the formulas, docs/tasks.md for the source of every value.
#include <yaml-cpp/yaml.h>

#include <array>
#include <cmath>
#include <memory>
#include <string>
#include <vector>

#include "extract_qd/tasks/hexapod/urdf_model.hpp"
#include "extract_qd/tasks/sensor_noise.hpp"
#include "extract_qd/tasks/task.hpp"

namespace eqd {

constexpr int kHexapodLegs = 6;
constexpr int kHexapodJoints = 18;  // 3 per leg, index 3 * leg + (k - 1) for joint k
constexpr int kHexapodGenes = 24;

struct HexapodConfig {
  std::string name = "hexapod";          // hexapod | hexapod_sensor_noise (the same robot with sensor noise)
  std::string simulator = "bullet";      // bullet | mujoco
  std::string urdf;                      // empty: urdf_directory()/hexapod.urdf
  double fitness_noise = 0.05;           // Gaussian sigma on each (summed) fitness sample (paper)
  double descriptor_noise = 0.05;        // Gaussian sigma on each descriptor dimension, metres (paper)
  double episode_duration = 20.0;        // s: 1000 controller steps (authors' main.py episode length)
  double time_step = 0.001;              // s, physics step of both simulators
  double control_step = 0.02;            // s per controller step (authors' Brax dt); targets held this long
  std::uint64_t gait_period_steps = 25;  // controller steps per gait cycle (authors' code: 2 pi t / 25)
  double position_gain = 10.0;           // kp, N m / rad (ours: docs/tasks.md)
  double velocity_gain = 0.1;            // kd, N m s / rad
  double friction = 0.6;                 // Coulomb coefficient, feet and ground (authors' Brax config)
  bool clip_targets = true;              // targets clipped to the amplitude-1 range (Brax's joint limits)
  bool terminate_when_unhealthy = true;
  double healthy_z_min = 0.05;  // m: the episode ends when the torso is below ...
  double healthy_z_max = 0.19;  // ... or above these (authors' Hexapod.step)
  double position_bound = 2.0;  // m: descriptor bounds [-b, b]^2 (authors' hexapod_omni)
  std::uint64_t cells_per_dimension = 32;
  double genotype_bound = 3.0;           // variation clips genes to [-b, b] (authors' min/max genotype)
  double fitness_offset_per_step = 3.6;  // QD-score offset = this x controller steps (authors')
  SensorNoiseConfig sensor_noise;        // `sensor_noise` (docs/noise.md): all zero but in hexapod_sensor_noise

  // The defaults of `hexapod` or `hexapod_sensor_noise`; throws naming task.name otherwise.
  static HexapodConfig defaults_for(const std::string& name);
  static HexapodConfig from_yaml(const YAML::Node& node, const std::string& prefix);
  std::string urdf_path() const;
  std::uint64_t substeps() const;          // physics steps per controller step
  std::uint64_t controller_steps() const;  // controller steps per episode
};

// Joint targets (rad) at controller step k (time k * control_step):
//   joint 1 of leg i:  pi/8 * g[i]      * sin(2 pi k / P + pi * g[6 + i])
//   joint 2 of leg i:  pi/4 * g[12 + i] * sin(2 pi k / P + pi * g[18 + i])
//   joint 3 of leg i:  minus joint 2 (the tibia stays parallel to its rest direction)
// with P = gait_period_steps. With `clip`, joint 1 is clipped to [-pi/8, pi/8] and joints 2 and 3
// to [-pi/4, pi/4]: the joint limits of the authors' Brax robot, which its angle actuators clip
// their targets to, so amplitudes above 1 flatten the sine. Output index 3 * i + (k - 1).
void hexapod_targets(const double* genes, std::uint64_t k, std::uint64_t period, bool clip, double* targets);

// Direction error in [0, pi] of a robot that started at the origin heading along +x and is at
// (x, y) with yaw `yaw` (rad, about +z): the circular arc tangent to +x at the origin that passes
// through (x, y) ends with heading 2 atan2(y, x); the error is |wrap(yaw - 2 atan2(y, x))|.
// Straight ahead or straight back with yaw 0 gives 0; at the origin itself the desired heading
// is 0 (atan2(0, 0) = 0), as in the authors' formula.
double direction_error(double x, double y, double yaw);

// Yaw of a unit quaternion (w, x, y, z) as Brax's quat_to_euler()[2] computes it (intrinsic
// x-y'-z'' Tait-Bryan angles): atan2(2 (w z - x y), w^2 + x^2 - y^2 - z^2).
double hexapod_yaw(double w, double x, double y, double z);

// A rollout is declared unstable (ok = false) when the base leaves these bounds at a controller
// step: this 2.3 kg robot with 2 N m motors walks well under 1 m/s and cannot jump 2 m.
constexpr double kHexapodMaxBaseSpeed = 10.0;     // m/s
constexpr double kHexapodMaxBaseHeight = 2.0;     // m
constexpr double kHexapodMaxBaseDistance = 50.0;  // m from the start, in the plane

// Finite and within the bounds above.
bool hexapod_base_sane(double x, double y, double z, double vx, double vy, double vz);

// The base link after a physics step: origin (world frame, m), orientation, linear velocity.
struct HexapodBaseState {
  double x = 0.0, y = 0.0, z = 0.0;
  double qw = 1.0, qx = 0.0, qy = 0.0, qz = 0.0;
  double vx = 0.0, vy = 0.0, vz = 0.0;
};

// One counted controller step: the base after it and the step's reward (minus the direction error).
struct HexapodStep {
  double x = 0.0, y = 0.0, z = 0.0, yaw = 0.0;
  double reward = 0.0;
};

// What one noise-free rollout produced. ok=false carries the reason (unstable physics...).
struct HexapodOutcome {
  bool ok = true;
  std::string error;
  double fitness = 0.0;                         // sum of the counted steps' rewards, in [-pi steps, 0]
  double descriptor_x = 0.0;                    // m, base (x, y) before the last counted step (QDax's convention),
  double descriptor_y = 0.0;                    //    not yet clipped to the descriptor bounds
  std::uint64_t steps = 0;                      // counted controller steps (the last one may be the terminating one)
  bool terminated = false;                      // ended by the torso-height condition
  double x = 0.0, y = 0.0, yaw = 0.0, z = 0.0;  // base pose after the last simulated step
  std::vector<HexapodStep> states;              // one per counted step, when the rollout was asked to record
};

// What the hexapod's controller and measurement read, for `sensor_noise`'s keys: an open-loop
// gait reads no sensor; position-servo targets; the fitness reads the heading; its velocity
// sensors only matter through odometry.
SensorNoiseScope hexapod_noise_scope(const std::string& task_name);
// The noise layout of the hexapod: 18 servo targets, one mass factor per URDF link, and the
// odometry's sensors (world x, y velocity; yaw rate).
SensorLayout hexapod_sensor_layout(const urdf_model::Robot& robot);

// One rollout's physical parameters (the physics and motor parts of sensor_noise), as the common
// episode loop hands them to either backend. Default: the nominal robot.
struct HexapodPhysics {
  double friction_scale = 1.0;           // times every robot-ground sliding friction
  std::vector<double> link_mass_scales;  // per URDF link (robot.links order): mass and inertia; empty: nominal
  std::vector<double> motor_gains;       // per target: the servo applies this times its PD torque; empty: nominal
};

// One simulator instance (a Bullet world or an mjData). Not thread-safe: one per worker. The
// episode loop (targets, termination, fitness, descriptor) is common to both backends.
class HexapodSimulator {
 public:
  virtual ~HexapodSimulator() = default;
  // Runs one episode from rest for the genes (24, already validated and clipped). Never throws.
  // With `noise` (started for this sample: RolloutNoise::start), its friction, link masses and
  // motor gains set the robot, and its actuator channel perturbs every target of every step.
  HexapodOutcome rollout(const double* genes, bool record_states = false, RolloutNoise* noise = nullptr);
  // World poses of every URDF link frame as this simulator builds them, for the root at `root`
  // and joint positions `q` (one per URDF joint), without stepping. Checks the model conversion.
  virtual std::vector<urdf_model::Pose> kinematics(const urdf_model::Pose& root, const std::vector<double>& q) = 0;

 protected:
  explicit HexapodSimulator(const HexapodConfig& config) : config_(config) {}
  // Puts the robot, with these physical parameters, at rest at its spawn pose; false with
  // `error` set when it cannot.
  virtual bool reset(const HexapodPhysics& physics, std::string& error) = 0;
  // Holds the 18 targets (target order) for one controller step (config.substeps() physics
  // steps) and reports the base state after it; false with `error` set when the simulation
  // cannot be trusted (simulator-specific warnings).
  virtual bool step(const double* targets, HexapodBaseState& state, std::string& error) = 0;

 private:
  const HexapodConfig& config_;
};

// Immutable, shared by every worker of a task: the validated robot and the settings.
struct HexapodSetup {
  HexapodConfig config;
  urdf_model::Robot robot;
  std::array<int, kHexapodJoints> joint_of_target{};  // robot joint index of each target
  double spawn_height = 0.0;  // base-link z at which the lowest collision point is 2 mm above ground
};

// Simulator-specific state shared by every worker of a task (the compiled mjModel, ...).
class HexapodBackend {
 public:
  virtual ~HexapodBackend() = default;
  virtual std::unique_ptr<HexapodSimulator> make_simulator() const = 0;
};
std::shared_ptr<const HexapodBackend> make_bullet_backend(std::shared_ptr<const HexapodSetup> setup);
std::shared_ptr<const HexapodBackend> make_mujoco_backend(std::shared_ptr<const HexapodSetup> setup);
// The MJCF text generated for MuJoCo (free joint, position actuators, floor), for inspection.
std::string hexapod_mjcf(const HexapodSetup& setup);

// Fitness and descriptor of a recorded rollout (`states` of every counted step) as the pose
// measurement of sensor_noise reports the poses: the per-step direction errors of the measured
// poses, and the measured position before the last counted step (the start pose when the first
// step ended the episode). `noise` must be started for the sample (its odometry sensors), the
// meter is restarted from `sample_seed`. Not clipped, no fitness or descriptor noise.
void hexapod_measure(const HexapodConfig& config, const HexapodOutcome& outcome, RolloutNoise& noise, PoseMeter& meter,
                     std::uint64_t sample_seed, double& fitness, double& descriptor_x, double& descriptor_y);

class HexapodTask final : public Task {
 public:
  explicit HexapodTask(HexapodConfig config);
  const TaskSpec& spec() const override { return spec_; }
  std::unique_ptr<TaskWorker> make_worker() const override;
  const HexapodSetup& setup() const { return *setup_; }
  // A fresh simulator (what a worker owns), for tests and benchmarks.
  std::unique_ptr<HexapodSimulator> make_simulator() const;

 private:
  std::shared_ptr<const HexapodSetup> setup_;
  std::shared_ptr<const HexapodBackend> backend_;
  TaskSpec spec_;
};

}  // namespace eqd
