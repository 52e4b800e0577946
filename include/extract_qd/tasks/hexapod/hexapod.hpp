#pragma once
// The hexapod task of the Extract-QD paper: 24 genes drive 18 joints through periodic functions;
// fitness = minus the direction error; descriptor = final (x, y). Runs on Bullet or MuJoCo.
// See docs/hexapod.md for the robot, the formulas and the measured figures.
#include <yaml-cpp/yaml.h>

#include <array>
#include <cmath>
#include <memory>
#include <string>
#include <vector>

#include "extract_qd/tasks/hexapod/urdf_model.hpp"
#include "extract_qd/tasks/task.hpp"

namespace eqd {

constexpr int kHexapodLegs = 6;
constexpr int kHexapodJoints = 18;  // 3 per leg, index 3 * leg + (k - 1) for joint k
constexpr int kHexapodGenes = 24;

struct HexapodConfig {
  std::string simulator = "bullet";  // bullet | mujoco
  std::string urdf;                  // empty: urdf_directory()/hexapod.urdf
  double fitness_noise = 0.05;       // Gaussian sigma on each fitness sample (paper)
  double descriptor_noise = 0.05;    // Gaussian sigma on each descriptor dimension, descriptor units (paper)
  double episode_duration = 3.0;     // s of simulated time
  double time_step = 0.001;          // s, physics step of both simulators
  double control_step = 0.04;        // s per controller step: targets are held this long
  std::uint64_t gait_period_steps = 25;  // controller steps per gait cycle (authors' code: 2 pi t / 25)
  double position_gain = 20.0;       // kp, N m / rad
  double velocity_gain = 0.1;        // kd, N m s / rad
  double friction = 1.0;             // Coulomb coefficient, feet and ground
  double position_range = 0.75;      // m: final x, y in [-range, range] map to descriptor [0, 1]
  std::uint64_t cells_per_dimension = 32;
  double fitness_offset = M_PI + 0.1;  // pi + 2 fitness_noise; from_yaml derives it from the configured noise

  static HexapodConfig from_yaml(const YAML::Node& node, const std::string& prefix);
  std::string urdf_path() const;
  std::uint64_t substeps() const;          // physics steps per controller step
  std::uint64_t controller_steps() const;  // controller steps per episode
};

// Joint targets (rad) at controller step k (time k * control_step), genes clipped to [-1, 1]:
//   joint 1 of leg i:  pi/8 * g[i]      * sin(2 pi k / P + pi * g[6 + i])
//   joint 2 of leg i:  pi/4 * g[12 + i] * sin(2 pi k / P + pi * g[18 + i])
//   joint 3 of leg i:  minus joint 2 (the tibia stays parallel to its rest direction)
// with P = gait_period_steps. Output index 3 * i + (k - 1).
void hexapod_targets(const double* genes, std::uint64_t k, std::uint64_t period, double* targets);

// Direction error in [0, pi] of a robot that started at the origin heading along +x and ended at
// (x, y) with yaw `yaw` (rad, about +z): the circular arc tangent to +x at the origin that passes
// through (x, y) ends with heading 2 atan2(y, x); the error is |wrap(yaw - 2 atan2(y, x))|.
// Straight ahead or straight back with yaw 0 gives 0. Closer than `still_radius` to the start
// the arc is undefined and the desired heading is the initial one (0).
double direction_error(double x, double y, double yaw, double still_radius = 0.01);

// A rollout is declared unstable (ok = false) when the base leaves these bounds at a controller
// step: this 2.3 kg robot with 2 N m motors walks well under 1 m/s and cannot jump 2 m.
constexpr double kHexapodMaxBaseSpeed = 10.0;   // m/s
constexpr double kHexapodMaxBaseHeight = 2.0;   // m
constexpr double kHexapodMaxBaseDistance = 50.0;  // m from the start, in the plane

// Finite and within the bounds above.
bool hexapod_base_sane(double x, double y, double z, double vx, double vy, double vz);

// What one noise-free rollout produced. ok=false carries the reason (unstable physics...).
struct HexapodOutcome {
  bool ok = true;
  std::string error;
  double x = 0.0, y = 0.0, yaw = 0.0;  // final base-link pose relative to the start
  double z = 0.0;                      // final base-link height (m)
};

// One simulator instance (a Bullet world or an mjData). Not thread-safe: one per worker.
class HexapodSimulator {
 public:
  virtual ~HexapodSimulator() = default;
  // Runs one episode from rest for the genes (24, already validated and clipped). Never throws.
  virtual HexapodOutcome rollout(const double* genes) = 0;
  // World poses of every URDF link frame as this simulator builds them, for the root at `root`
  // and joint positions `q` (one per URDF joint), without stepping. Checks the model conversion.
  virtual std::vector<urdf_model::Pose> kinematics(const urdf_model::Pose& root, const std::vector<double>& q) = 0;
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
