// The hexapod task: configuration, controller, the episode loop (fitness, termination,
// descriptor) shared by both simulators, noise, registration. The simulators live in
// bullet_hexapod.cpp and mujoco_hexapod.cpp.
#include <algorithm>
#include <cmath>
#include <random>
#include <stdexcept>

#include "extract_qd/core/config_yaml.hpp"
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

SensorNoiseScope hexapod_noise_scope(const std::string& task_name) {
  SensorNoiseScope s;
  s.task = task_name;
  s.heading = true;  // the direction error reads the yaw; everything else stays false
  return s;
}

SensorLayout hexapod_sensor_layout(const urdf_model::Robot& robot) {
  SensorLayout l;
  l.actuators = kHexapodJoints;
  l.bodies = static_cast<int>(robot.links.size());
  l.linear_velocity = 2;   // odometry: world x, y
  l.angular_velocity = 1;  // odometry: yaw rate
  return l;
}

HexapodConfig HexapodConfig::defaults_for(const std::string& name) {
  HexapodConfig c;
  if (name == "hexapod") return c;
  if (name != "hexapod_sensor_noise")
    throw std::invalid_argument("config key 'task.name': '" + name + "' is not a hexapod task");
  // The paper's hexapod whose noise is the robot's own (docs/noise.md, "Named tasks", gives the
  // reasoning of every magnitude): no Gaussian noise added to the fitness and descriptor.
  c.name = name;
  c.fitness_noise = 0.0;
  c.descriptor_noise = 0.0;
  SensorNoiseConfig& n = c.sensor_noise;
  n.actuator_position = 0.003;  // rad: a smart servo's 12-bit encoder holds within ~2 counts (2 pi / 4096 each)
  n.actuator_gain = 0.05;       // motor-to-motor torque-constant spread, +-10 % at 2 sd
  n.pose_measurement = PoseMeasurement::kOdometry;  // on-board dead reckoning
  n.linear_velocity = 0.02;                         // m/s: a leg-odometry velocity estimate at 50 Hz (our choice)
  n.linear_velocity_bias = 0.005;                   // m/s: ~2.5 % of the 0.2 m/s tripod walk (foot slip)
  n.angular_velocity = 0.0005;      // rad/s: gyro noise density 0.005 deg/s/sqrt(Hz) over the 25 Hz Nyquist band
  n.angular_velocity_bias = 0.001;  // rad/s: residual bias after a start-up calibration (our choice)
  n.friction_scale_min = 0.8;       // floor friction +-20 % between trials (our choice)
  n.friction_scale_max = 1.2;
  n.mass_scale_min = 0.95;  // link masses +-5 %: cables, fasteners, battery (our choice)
  n.mass_scale_max = 1.05;
  return c;
}

HexapodConfig HexapodConfig::from_yaml(const YAML::Node& node, const std::string& prefix) {
  const ConfigReader r(node, prefix);
  r.reject_unknown({"name",
                    "simulator",
                    "urdf",
                    "fitness_noise",
                    "descriptor_noise",
                    "episode_duration",
                    "time_step",
                    "control_step",
                    "gait_period_steps",
                    "position_gain",
                    "velocity_gain",
                    "friction",
                    "clip_targets",
                    "terminate_when_unhealthy",
                    "healthy_z_min",
                    "healthy_z_max",
                    "position_bound",
                    "cells_per_dimension",
                    "genotype_bound",
                    "fitness_offset_per_step",
                    "sensor_noise"});
  const std::string name = r.string("name", "hexapod");
  if (name != "hexapod" && name != "hexapod_sensor_noise")
    throw std::invalid_argument("config key '" + r.path("name") + "': not a hexapod task");
  HexapodConfig c = defaults_for(name);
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
  c.clip_targets = r.boolean("clip_targets", c.clip_targets);
  c.terminate_when_unhealthy = r.boolean("terminate_when_unhealthy", c.terminate_when_unhealthy);
  c.healthy_z_min = r.real_in("healthy_z_min", c.healthy_z_min, -1e6, 1e6);
  c.healthy_z_max = r.real_in("healthy_z_max", c.healthy_z_max, -1e6, 1e6);
  c.position_bound = r.real_in("position_bound", c.position_bound, 1e-6, 1e6);
  c.cells_per_dimension = r.count("cells_per_dimension", c.cells_per_dimension, 1);
  c.genotype_bound = r.real_in("genotype_bound", c.genotype_bound, 1e-6, 1e6);
  c.fitness_offset_per_step = r.real_in("fitness_offset_per_step", c.fitness_offset_per_step, -1e6, 1e6);
  c.sensor_noise = sensor_noise_from_yaml(node, prefix, hexapod_noise_scope(c.name), c.sensor_noise);
  if (!(c.healthy_z_min < c.healthy_z_max))
    throw std::invalid_argument("config keys '" + r.path("healthy_z_min") + "' and '" + r.path("healthy_z_max") +
                                "': the minimum must be below the maximum");
  if (whole_steps(c.control_step, c.time_step) == 0)
    throw std::invalid_argument("config key '" + r.path("control_step") + "' must be a whole number of time_step (" +
                                std::to_string(c.time_step) + " s)");
  if (whole_steps(c.episode_duration, c.control_step) == 0)
    throw std::invalid_argument("config key '" + r.path("episode_duration") +
                                "' must be a whole number of control_step (" + std::to_string(c.control_step) + " s)");
  return c;
}

std::string HexapodConfig::urdf_path() const {
  return urdf.empty() ? urdf_model::urdf_directory() + "/hexapod.urdf" : urdf;
}
std::uint64_t HexapodConfig::substeps() const { return whole_steps(control_step, time_step); }
std::uint64_t HexapodConfig::controller_steps() const { return whole_steps(episode_duration, control_step); }

void hexapod_targets(const double* genes, std::uint64_t k, std::uint64_t period, bool clip, double* targets) {
  const double phase = 2.0 * M_PI * static_cast<double>(k % period) / static_cast<double>(period);
  const double first_limit = M_PI / 8.0;
  const double second_limit = M_PI / 4.0;
  for (int leg = 0; leg < kHexapodLegs; ++leg) {
    double first = first_limit * genes[leg] * std::sin(phase + M_PI * genes[6 + leg]);
    double second = second_limit * genes[12 + leg] * std::sin(phase + M_PI * genes[18 + leg]);
    if (clip) {
      first = std::clamp(first, -first_limit, first_limit);
      second = std::clamp(second, -second_limit, second_limit);
    }
    targets[3 * leg] = first;
    targets[3 * leg + 1] = second;
    targets[3 * leg + 2] = -second;
  }
}

double direction_error(double x, double y, double yaw) {
  const double desired = 2.0 * std::atan2(y, x);
  return std::abs(std::remainder(yaw - desired, 2.0 * M_PI));  // remainder wraps to [-pi, pi]
}

double hexapod_yaw(double w, double x, double y, double z) {
  return std::atan2(2.0 * (w * z - x * y), w * w + x * x - y * y - z * z);
}

bool hexapod_base_sane(double x, double y, double z, double vx, double vy, double vz) {
  if (!std::isfinite(x + y + z + vx + vy + vz)) return false;
  return std::hypot(x, y) <= kHexapodMaxBaseDistance && std::abs(z) <= kHexapodMaxBaseHeight &&
         std::sqrt(vx * vx + vy * vy + vz * vz) <= kHexapodMaxBaseSpeed;
}

HexapodOutcome HexapodSimulator::rollout(const double* genes, bool record_states, RolloutNoise* noise) {
  // The authors' episode (tasks/hexapod.py and tasks/brax_control_envs.py): the reward of a step
  // is read on the state after it; the step on which the torso leaves [healthy_z_min,
  // healthy_z_max] still counts and ends the episode; the descriptor is the position held before
  // the last counted step (QDax's get_final_xy_position reads the pre-step state descriptor).
  HexapodOutcome out;
  const HexapodConfig& c = config_;
  std::string error;
  HexapodPhysics physics;
  if (noise) {
    physics.friction_scale = noise->friction_scale();
    physics.link_mass_scales = noise->mass_scales();
    physics.motor_gains = noise->gains();
  }
  if (!reset(physics, error)) {
    out.ok = false;
    out.error = error;
    return out;
  }
  const std::uint64_t steps = c.controller_steps();
  if (record_states) out.states.reserve(steps);
  double before_x = 0.0, before_y = 0.0;  // the robot starts at the origin
  double targets[kHexapodJoints];
  HexapodBaseState s;
  for (std::uint64_t k = 0; k < steps; ++k) {
    hexapod_targets(genes, k, c.gait_period_steps, c.clip_targets, targets);
    if (noise) noise->actuator.apply(targets);  // the servos' position error (actuator_position)
    if (!step(targets, s, error)) {
      out.ok = false;
      out.error = error + " at t = " + std::to_string(static_cast<double>(k + 1) * c.control_step) + " s";
      return out;
    }
    if (!hexapod_base_sane(s.x, s.y, s.z, s.vx, s.vy, s.vz)) {
      out.ok = false;
      out.error = c.simulator +
                  ": unstable simulation at t = " + std::to_string(static_cast<double>(k + 1) * c.control_step) + " s";
      return out;
    }
    const double yaw = hexapod_yaw(s.qw, s.qx, s.qy, s.qz);
    const double reward = -direction_error(s.x, s.y, yaw);
    out.fitness += reward;
    ++out.steps;
    out.descriptor_x = before_x;
    out.descriptor_y = before_y;
    before_x = s.x;
    before_y = s.y;
    out.x = s.x;
    out.y = s.y;
    out.z = s.z;
    out.yaw = yaw;
    if (record_states) out.states.push_back(HexapodStep{s.x, s.y, s.z, yaw, reward});
    if (c.terminate_when_unhealthy && (s.z < c.healthy_z_min || s.z > c.healthy_z_max)) {
      out.terminated = true;
      break;
    }
  }
  return out;
}

void hexapod_measure(const HexapodConfig& c, const HexapodOutcome& o, RolloutNoise& noise, PoseMeter& meter,
                     std::uint64_t sample_seed, double& fitness, double& descriptor_x, double& descriptor_y) {
  // The same episode as rollout(), read through the measurement: the robot starts at the origin
  // heading +x; after each counted step the meter integrates (odometry) or measures (tracking).
  meter.start(sample_seed, 0.0, 0.0, 0.0);
  fitness = 0.0;
  descriptor_x = meter.x();
  descriptor_y = meter.y();
  const double dt = c.control_step;
  for (const HexapodStep& s : o.states) {
    descriptor_x = meter.x();  // the measured position before this step
    descriptor_y = meter.y();
    double velocity[2] = {0.0, 0.0};  // odometry: this step's velocity and yaw-rate sensor noise
    double yaw_rate = 0.0;
    noise.linear_velocity.apply(velocity);
    noise.angular_velocity.apply(&yaw_rate);
    meter.step(s.x, s.y, s.yaw, dt, velocity, yaw_rate);
    fitness += -direction_error(meter.x(), meter.y(), meter.yaw());
  }
}

namespace {

class HexapodWorker final : public TaskWorker {
 public:
  HexapodWorker(const HexapodTask& task, std::unique_ptr<HexapodSimulator> sim)
      : task_(task),
        sim_(std::move(sim)),
        noise_(task.setup().config.sensor_noise, hexapod_sensor_layout(task.setup().robot)),
        meter_(task.setup().config.sensor_noise, false) {}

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
    const HexapodConfig& c = task_.setup().config;
    const SensorNoiseConfig& n = c.sensor_noise;
    // The simulation is deterministic: unless the motors or the physics vary per sample, one
    // rollout per job, and the samples differ only by their measurement and noise.
    const bool per_sample = n.trajectory_on();
    const bool measuring = n.measurement_on();
    HexapodOutcome shared;
    if (!per_sample) {
      shared = sim_->rollout(genes.data(), measuring);
      if (!shared.ok) {
        r.ok = false;
        r.error = shared.error;
        return r;
      }
    }
    r.fitness.reserve(samples);
    r.descriptors.reserve(2 * static_cast<std::size_t>(samples));
    for (std::uint32_t s = 0; s < samples; ++s) {
      const std::uint64_t seed = derive_seed(noise_seed, s);  // sample s depends on (job seed, s) only
      HexapodOutcome own;
      if (per_sample || measuring) noise_.start(seed);
      if (per_sample) {
        own = sim_->rollout(genes.data(), measuring, &noise_);
        if (!own.ok) {
          r.ok = false;
          r.error = "sample " + std::to_string(s) + ": " + own.error;
          r.fitness.clear();
          r.descriptors.clear();
          return r;
        }
      }
      const HexapodOutcome& o = per_sample ? own : shared;
      double fitness = o.fitness, x = o.descriptor_x, y = o.descriptor_y;
      if (measuring) hexapod_measure(c, o, noise_, meter_, seed, fitness, x, y);
      // The authors clip the final position to the descriptor bounds (XYPositionWrapper) and add
      // the descriptor noise after that, unclipped (scoring_function_time_brax_envs); the grid
      // puts a descriptor beyond the bounds into the edge cell.
      const double dx = std::clamp(x, -c.position_bound, c.position_bound);
      const double dy = std::clamp(y, -c.position_bound, c.position_bound);
      NoiseRng rng(seed);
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
  RolloutNoise noise_;
  PoseMeter meter_;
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

  spec_.name = c.name;
  const double b = c.genotype_bound;
  spec_.genotype = {Vector::Constant(kHexapodGenes, -b), Vector::Constant(kHexapodGenes, b)};
  const double init = std::min(1.0, b);  // U(-1, 1) (authors' init_policies_fn)
  spec_.initial_genotype = {Vector::Constant(kHexapodGenes, -init), Vector::Constant(kHexapodGenes, init)};
  spec_.descriptor = {Vector::Constant(2, -c.position_bound), Vector::Constant(2, c.position_bound)};
  const int n = static_cast<int>(c.cells_per_dimension);
  spec_.cells_per_dimension = {n, n};
  spec_.fitness_offset = c.fitness_offset_per_step * static_cast<double>(c.controller_steps());
}

std::unique_ptr<HexapodSimulator> HexapodTask::make_simulator() const { return backend_->make_simulator(); }

std::unique_ptr<TaskWorker> HexapodTask::make_worker() const {
  return std::make_unique<HexapodWorker>(*this, make_simulator());
}

namespace {
std::unique_ptr<Task> make_hexapod(const YAML::Node& section, const std::string& prefix) {
  return std::make_unique<HexapodTask>(HexapodConfig::from_yaml(section, prefix));
}
const TaskRegistration hexapod_registration({"hexapod", "hexapod_sensor_noise"}, &make_hexapod);
}  // namespace

}  // namespace eqd
