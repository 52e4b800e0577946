// The hexapod task: configuration, controller, fitness and descriptor, noise, registration.
// The simulators live in bullet_hexapod.cpp and mujoco_hexapod.cpp.
#include <algorithm>
#include <cmath>
#include <random>
#include <stdexcept>

#include "extract_qd/core/config.hpp"
#include "extract_qd/core/random.hpp"
#include "extract_qd/tasks/hexapod/hexapod.hpp"

namespace eqd {

namespace {

// n when `total` is n whole steps of `step` (to 1e-9 relative), else 0.
std::uint64_t whole_steps(double total, double step) {
  const double n = std::round(total / step);
  if (n < 1 || std::abs(n * step - total) > 1e-9 * total) return 0;
  return static_cast<std::uint64_t>(n);
}

}  // namespace

HexapodConfig HexapodConfig::from_yaml(const YAML::Node& node, const std::string& prefix) {
  const ConfigReader r(node, prefix);
  r.reject_unknown({"name", "simulator", "urdf", "fitness_noise", "descriptor_noise", "episode_duration", "time_step",
                    "control_step", "gait_period_steps", "position_gain", "velocity_gain", "friction",
                    "position_range", "cells_per_dimension", "fitness_offset"});
  HexapodConfig c;
  if (r.string("name", "hexapod") != "hexapod")
    throw std::invalid_argument("config key '" + r.path("name") + "': not the hexapod task");
  c.simulator = r.choice("simulator", c.simulator, {"bullet", "mujoco"});
  c.urdf = r.string("urdf", c.urdf);
  c.fitness_noise = r.real_in("fitness_noise", c.fitness_noise, 0.0, 1e6);
  c.descriptor_noise = r.real_in("descriptor_noise", c.descriptor_noise, 0.0, 1e6);
  c.episode_duration = r.real_in("episode_duration", c.episode_duration, 1e-6, 3600.0);
  c.time_step = r.real_in("time_step", c.time_step, 1e-6, 0.1);
  c.control_step = r.real_in("control_step", c.control_step, 1e-6, 10.0);
  c.gait_period_steps = r.count("gait_period_steps", c.gait_period_steps, 1);
  c.position_gain = r.real_in("position_gain", c.position_gain, 0.0, 1e6);
  c.velocity_gain = r.real_in("velocity_gain", c.velocity_gain, 0.0, 1e6);
  c.friction = r.real_in("friction", c.friction, 0.0, 100.0);
  c.position_range = r.real_in("position_range", c.position_range, 1e-6, 1e6);
  c.cells_per_dimension = r.count("cells_per_dimension", c.cells_per_dimension, 1);
  c.fitness_offset = r.real("fitness_offset", M_PI + 2.0 * c.fitness_noise);
  if (whole_steps(c.control_step, c.time_step) == 0)
    throw std::invalid_argument("config key '" + r.path("control_step") + "' must be a whole number of time_step (" +
                                std::to_string(c.time_step) + " s)");
  if (whole_steps(c.episode_duration, c.control_step) == 0)
    throw std::invalid_argument("config key '" + r.path("episode_duration") +
                                "' must be a whole number of control_step (" + std::to_string(c.control_step) + " s)");
  return c;
}

std::string HexapodConfig::urdf_path() const { return urdf.empty() ? urdf_model::urdf_directory() + "/hexapod.urdf" : urdf; }
std::uint64_t HexapodConfig::substeps() const { return whole_steps(control_step, time_step); }
std::uint64_t HexapodConfig::controller_steps() const { return whole_steps(episode_duration, control_step); }

void hexapod_targets(const double* genes, std::uint64_t k, std::uint64_t period, double* targets) {
  const double phase = 2.0 * M_PI * static_cast<double>(k % period) / static_cast<double>(period);
  for (int leg = 0; leg < kHexapodLegs; ++leg) {
    const double first = M_PI / 8.0 * genes[leg] * std::sin(phase + M_PI * genes[6 + leg]);
    const double second = M_PI / 4.0 * genes[12 + leg] * std::sin(phase + M_PI * genes[18 + leg]);
    targets[3 * leg] = first;
    targets[3 * leg + 1] = second;
    targets[3 * leg + 2] = -second;
  }
}

double direction_error(double x, double y, double yaw, double still_radius) {
  const double desired = std::hypot(x, y) < still_radius ? 0.0 : 2.0 * std::atan2(y, x);
  return std::abs(std::remainder(yaw - desired, 2.0 * M_PI));  // remainder wraps to [-pi, pi]
}

bool hexapod_base_sane(double x, double y, double z, double vx, double vy, double vz) {
  if (!std::isfinite(x + y + z + vx + vy + vz)) return false;
  return std::hypot(x, y) <= kHexapodMaxBaseDistance && std::abs(z) <= kHexapodMaxBaseHeight &&
         std::sqrt(vx * vx + vy * vy + vz * vz) <= kHexapodMaxBaseSpeed;
}

namespace {

class HexapodWorker final : public TaskWorker {
 public:
  HexapodWorker(const HexapodTask& task, std::unique_ptr<HexapodSimulator> sim) : task_(task), sim_(std::move(sim)) {}

  EvaluationResult evaluate(std::uint64_t job_id, const Vector& genotype, std::uint32_t samples,
                            std::uint64_t noise_seed) override {
    EvaluationResult r;
    r.job_id = job_id;
    if (genotype.size() != kHexapodGenes) {
      r.ok = false;
      r.error = "hexapod genotype has " + std::to_string(genotype.size()) + " genes, expected 24";
      return r;
    }
    if (!genotype.allFinite()) {
      r.ok = false;
      r.error = "hexapod genotype has non-finite genes";
      return r;
    }
    const Vector genes = task_.spec().genotype.clip(genotype);
    // The simulation is deterministic: one rollout per job; the samples differ only by their noise.
    const HexapodOutcome o = sim_->rollout(genes.data());
    if (!o.ok) {
      r.ok = false;
      r.error = o.error;
      return r;
    }
    const HexapodConfig& c = task_.setup().config;
    const double fitness = -direction_error(o.x, o.y, o.yaw);
    const auto normalise = [&](double p) { return std::clamp((p + c.position_range) / (2.0 * c.position_range), 0.0, 1.0); };
    const double dx = normalise(o.x);
    const double dy = normalise(o.y);
    r.fitness.reserve(samples);
    r.descriptors.reserve(2 * static_cast<std::size_t>(samples));
    for (std::uint32_t s = 0; s < samples; ++s) {
      NoiseRng rng(derive_seed(noise_seed, s));  // sample s's noise depends on (job seed, s) only
      std::normal_distribution<double> normal(0.0, 1.0);
      const double nf = normal(rng);  // three draws per sample whatever the sigmas
      const double nx = normal(rng);
      const double ny = normal(rng);
      r.fitness.push_back(fitness + c.fitness_noise * nf);
      r.descriptors.push_back(dx + c.descriptor_noise * nx);
      r.descriptors.push_back(dy + c.descriptor_noise * ny);
    }
    return r;
  }

 private:
  const HexapodTask& task_;
  std::unique_ptr<HexapodSimulator> sim_;
};

std::array<int, kHexapodJoints> map_joints(const urdf_model::Robot& robot, const std::string& path) {
  std::array<int, kHexapodJoints> out{};
  int revolute = 0;
  for (const auto& j : robot.joints) revolute += j.type == urdf_model::Joint::Type::kRevolute ? 1 : 0;
  if (revolute != kHexapodJoints)
    throw std::invalid_argument("hexapod URDF '" + path + "' has " + std::to_string(revolute) +
                                " revolute joints; it needs exactly 18, named leg<i>_joint<k> (i 0-5, k 1-3)");
  for (int leg = 0; leg < kHexapodLegs; ++leg) {
    for (int k = 1; k <= 3; ++k) {
      const std::string name = "leg" + std::to_string(leg) + "_joint" + std::to_string(k);
      const int j = robot.joint_index(name);
      if (j < 0 || robot.joints[static_cast<std::size_t>(j)].type != urdf_model::Joint::Type::kRevolute)
        throw std::invalid_argument("hexapod URDF '" + path + "' has no revolute joint '" + name + "'");
      out[static_cast<std::size_t>(3 * leg + k - 1)] = j;
    }
  }
  return out;
}

}  // namespace

HexapodTask::HexapodTask(HexapodConfig config) {
  auto setup = std::make_shared<HexapodSetup>();
  setup->config = std::move(config);
  const HexapodConfig& c = setup->config;
  if (c.substeps() == 0 || c.controller_steps() == 0)
    throw std::invalid_argument("hexapod: episode_duration, control_step and time_step must nest in whole steps");
  setup->robot = urdf_model::parse_urdf_file(c.urdf_path());
  setup->joint_of_target = map_joints(setup->robot, c.urdf_path());
  // Spawn so the lowest collision point at zero joint angles is 2 mm above the ground.
  const std::vector<urdf_model::Pose> rest =
      urdf_model::link_poses(setup->robot, urdf_model::Pose(), std::vector<double>(setup->robot.joints.size(), 0.0));
  setup->spawn_height = 0.002 - urdf_model::lowest_point(setup->robot, rest);
  setup_ = setup;
  backend_ = c.simulator == "mujoco" ? make_mujoco_backend(setup_) : make_bullet_backend(setup_);

  spec_.name = "hexapod";
  spec_.genotype = {Vector::Constant(kHexapodGenes, -1.0), Vector::Constant(kHexapodGenes, 1.0)};
  spec_.initial_genotype = spec_.genotype;  // U(-1, 1) (authors' code)
  spec_.descriptor = {Vector::Zero(2), Vector::Ones(2)};
  const int n = static_cast<int>(c.cells_per_dimension);
  spec_.cells_per_dimension = {n, n};
  spec_.fitness_offset = c.fitness_offset;
}

std::unique_ptr<HexapodSimulator> HexapodTask::make_simulator() const { return backend_->make_simulator(); }

std::unique_ptr<TaskWorker> HexapodTask::make_worker() const {
  return std::make_unique<HexapodWorker>(*this, make_simulator());
}

namespace {
std::unique_ptr<Task> make_hexapod(const YAML::Node& section, const std::string& prefix) {
  return std::make_unique<HexapodTask>(HexapodConfig::from_yaml(section, prefix));
}
const TaskRegistration hexapod_registration({"hexapod"}, &make_hexapod);
}  // namespace

}  // namespace eqd
