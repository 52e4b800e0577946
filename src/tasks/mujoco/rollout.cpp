// One rollout of an MLP controller on a MuJoCo model, defined as the authors' Brax v1 episodes
// (docs/tasks.md): reset with the seeded perturbation of the joints' angles and velocities,
// control steps of `frame_skip` physics steps each, Brax's observations, reward and health
// condition, and QDax's descriptors (read on the state before each counted step). Never throws
// for a bad genotype or an unstable simulation: those become failed evaluations with a reason.
#include <mujoco/mujoco.h>

#include <algorithm>
#include <cmath>
#include <random>
#include <stdexcept>

#include "extract_qd/core/random.hpp"
#include "extract_qd/tasks/mujoco/error_guard.hpp"
#include "extract_qd/tasks/mujoco/locomotion.hpp"
#include "mujoco_support.hpp"

namespace eqd {

namespace {

// Warnings that mean the simulation can no longer be trusted. On a bad qpos/qvel/qacc MuJoCo
// resets the mjData and carries on, so the counter is the only trace left.
constexpr int kFatalWarnings[] = {mjWARN_BADQPOS, mjWARN_BADQVEL,     mjWARN_BADQACC,
                                  mjWARN_BADCTRL, mjWARN_CONTACTFULL, mjWARN_CNSTRFULL};
constexpr double kZeros[3] = {0.0, 0.0, 0.0};

const char* warning_name(int w) {
  switch (w) {
    case mjWARN_BADQPOS: return "BADQPOS (bad number in qpos)";
    case mjWARN_BADQVEL: return "BADQVEL (bad number in qvel)";
    case mjWARN_BADQACC: return "BADQACC (bad number in qacc)";
    case mjWARN_BADCTRL: return "BADCTRL (bad number in ctrl)";
    case mjWARN_CONTACTFULL: return "CONTACTFULL (contact list full)";
    case mjWARN_CNSTRFULL: return "CNSTRFULL (constraint buffer full)";
    default: return "unknown";
  }
}

// Empty if the state is sound, else what is wrong with it.
std::string check_state(const mjModel* m, const mjData* d) {
  for (int w : kFatalWarnings) {
    if (d->warning[w].number > 0) {
      std::string text = std::string("MuJoCo warning ") + warning_name(w);
      const std::string detail = mujoco_detail::last_warning();
      if (!detail.empty()) text += ": " + detail;
      return text;
    }
  }
  for (int i = 0; i < m->nq; ++i)
    if (!std::isfinite(d->qpos[i])) return "non-finite qpos[" + std::to_string(i) + "]";
  for (int i = 0; i < m->nv; ++i) {
    if (!std::isfinite(d->qvel[i])) return "non-finite qvel[" + std::to_string(i) + "]";
    if (!std::isfinite(d->qacc[i])) return "non-finite qacc[" + std::to_string(i) + "]";
  }
  return {};
}

}  // namespace

LocomotionWorker::LocomotionWorker(const LocomotionTask& task)
    : task_(task),
      data_(mj_makeData(task.model())),
      noise_(task.config().sensor_noise, task.sensor_layout()),
      meter_(task.config().sensor_noise, task.config().robot != Robot::kAnt),
      mlp_(task.observation_size(), task.config().hidden_layers, task.action_size(), task.config().hidden_activation),
      observation_(static_cast<std::size_t>(task.observation_size())),
      action_(static_cast<std::size_t>(task.action_size())),
      contact_steps_(task.foot_geoms().size()) {
  if (!data_) throw std::runtime_error("MuJoCo could not allocate mjData for task " + task.config().name);
  const SensorNoiseConfig& n = task.config().sensor_noise;
  if (n.physics_on() || n.actuator_gain > 0.0) {
    varied_ = mj_copyModel(nullptr, task.model());
    if (!varied_) throw std::runtime_error("MuJoCo could not copy the model of task " + task.config().name);
  }
  command_noise_.assign(static_cast<std::size_t>(task.action_size()), 0.0);
}

LocomotionWorker::~LocomotionWorker() {
  mj_deleteData(data_);
  if (varied_) mj_deleteModel(varied_);
}

const mjModel* LocomotionWorker::vary_model() {
  if (!varied_) return task_.model();
  mujoco_detail::vary_model(task_.model(), varied_, data_, noise_.friction_scale(), noise_.mass_scales(),
                            noise_.gains());
  return varied_;
}

EvaluationResult LocomotionWorker::evaluate(std::uint64_t job_id, const Vector& genotype, std::uint32_t samples,
                                            std::uint64_t noise_seed) {
  EvaluationResult r;
  r.job_id = job_id;
  rollouts_.assign(samples, RolloutInfo{});
  const std::string& name = task_.config().name;
  if (static_cast<std::size_t>(genotype.size()) != task_.genotype_size()) {
    r.ok = false;
    r.error = name + " genotype has " + std::to_string(genotype.size()) + " genes, expected " +
              std::to_string(task_.genotype_size());
    return r;
  }
  if (!genotype.allFinite()) {
    r.ok = false;
    r.error = name + " genotype has non-finite genes";
    return r;
  }
  mlp_.set_parameters(genotype);  // used as given: the optimiser keeps genotypes in their bounds
  const std::size_t dim = task_.spec().descriptor.dimension();
  r.fitness.resize(samples);
  r.descriptors.resize(static_cast<std::size_t>(samples) * dim);
  if (record_transitions_) r.trajectories.resize(samples);
  for (std::uint32_t s = 0; s < samples; ++s) {
    // Sample s draws only from (noise_seed, s): the same on any worker, thread or process.
    std::string why;  // a MuJoCo error (mju_error) fails this job only: error_guard.hpp
    if (std::string e = mujoco_guard::run([&] {
          why = rollout(derive_seed(noise_seed, s), r.fitness[s], r.descriptors.data() + s * dim, rollouts_[s],
                        record_transitions_ ? &r.trajectories[s] : nullptr);
        });
        !e.empty())
      why = e;
    if (!why.empty()) {
      r.ok = false;
      r.error = name + " sample " + std::to_string(s) + ": " + why;
      r.fitness.clear();
      r.descriptors.clear();
      r.trajectories.clear();
      return r;
    }
  }
  return r;
}

std::string LocomotionWorker::rollout(std::uint64_t seed, double& fitness, double* descriptor, RolloutInfo& info,
                                      Trajectory* trajectory) {
  mjData* d = data_;
  const LocomotionConfig& c = task_.config();
  const bool planar = c.robot != Robot::kAnt;
  // Sensor noise (docs/noise.md): its streams derive from this sample's seed, apart from `rng`;
  // with every source off nothing below draws or changes a value.
  const SensorNoiseConfig& sn = c.sensor_noise;
  const bool noisy = sn.any();
  if (noisy) noise_.start(seed);
  const mjModel* m = noisy ? vary_model() : task_.model();
  info.friction_scale = noise_.friction_scale();
  info.mass_scales = noise_.mass_scales();
  info.gains = noise_.gains();
  const bool sensing = sn.observation_on();
  const bool measuring = sn.measurement_on();
  NoiseRng rng(seed);
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  std::normal_distribution<double> normal(0.0, 1.0);

  // Initial state: the model's rest pose plus U(-r, r) on each actuated joint's angle, then on
  // each one's velocity, as Brax's reset (qpos = default_angle + noise, qvel = noise, over
  // num_joint_dof); the root is not perturbed. Always 2 x joints draws, so r = 0 gives the rest
  // pose exactly.
  mj_resetData(m, d);
  mujoco_detail::clear_last_warning();
  const double r = c.initial_state_noise;
  for (int a : task_.joint_qpos()) d->qpos[a] += r * (2.0 * unit(rng) - 1.0);
  for (int a : task_.joint_qvel()) d->qvel[a] += r * (2.0 * unit(rng) - 1.0);
  mj_forward(m, d);
  if (std::string bad = check_state(m, d); !bad.empty()) return "initial state invalid: " + bad;
  info.initial_qpos.assign(d->qpos, d->qpos + m->nq);
  info.initial_qvel.assign(d->qvel, d->qvel + m->nv);

  const double dt = task_.control_dt();
  const int nq = m->nq;
  const int nv = m->nv;
  const int nu = m->nu;
  const int floor = task_.floor_geom();
  const std::vector<int>& feet = task_.foot_geoms();
  std::fill(contact_steps_.begin(), contact_steps_.end(), 0);
  double total = 0.0;
  std::uint64_t steps = 0;
  bool terminated = false;
  // Observations (Brax v1, without contact forces):
  //   walker  z, pitch, 6 joint angles; vx, vz, pitch rate, 6 joint velocities         (17)
  //   cheetah z, torso quaternion (w, y), 6 joint angles; vx, vz, pitch rate, 6 joint velocities (18)
  //   ant     [x, y,] z, quaternion, 8 joint angles; velocity, world angular velocity,
  //           8 joint velocities                                                  (29 with x, y; 27)
  // With observation noise, each sensor's values get its channel's noise (sensor_noise.hpp).
  const int joints = static_cast<int>(task_.joint_qpos().size());
  auto observe = [&] {
    double* o = observation_.data();
    if (c.robot == Robot::kWalker) {
      for (int i = 1; i < nq; ++i) *o++ = d->qpos[i];
      for (int i = 0; i < nv; ++i) *o++ = d->qvel[i];
      if (sensing) {  // z, pitch, joints; vx, vz, pitch rate, joint velocities
        double* b = observation_.data();
        noise_.body_position.apply(b);
        noise_.orientation.apply(b + 1);
        noise_.joint_position.apply(b + 2);
        noise_.linear_velocity.apply(b + 2 + joints);
        noise_.angular_velocity.apply(b + 4 + joints);
        noise_.joint_velocity.apply(b + 5 + joints);
      }
    } else if (c.robot == Robot::kHalfCheetah) {
      double pitch = d->qpos[2];
      if (sensing) noise_.orientation.apply(&pitch);
      *o++ = d->qpos[1];
      *o++ = std::cos(0.5 * pitch);  // rotation about +y by the pitch: w, then y
      *o++ = std::sin(0.5 * pitch);
      for (int i = 3; i < nq; ++i) *o++ = d->qpos[i];
      for (int i = 0; i < nv; ++i) *o++ = d->qvel[i];
      if (sensing) {  // z, (w, y), joints; vx, vz, pitch rate, joint velocities
        double* b = observation_.data();
        noise_.body_position.apply(b);
        noise_.joint_position.apply(b + 3);
        noise_.linear_velocity.apply(b + 3 + joints);
        noise_.angular_velocity.apply(b + 5 + joints);
        noise_.joint_velocity.apply(b + 6 + joints);
      }
    } else {
      const int first = c.observe_xy ? 0 : 2;
      for (int i = first; i < nq; ++i) *o++ = d->qpos[i];
      for (int i = 0; i < 3; ++i) *o++ = d->qvel[i];
      double world[3];
      mju_rotVecQuat(world, d->qvel + 3, d->qpos + 3);  // MuJoCo's free joint: body frame; Brax: world
      for (double w : world) *o++ = w;
      for (int i = 6; i < nv; ++i) *o++ = d->qvel[i];
      if (sensing) {  // [x, y,] z, quaternion, joints; velocity, world angular velocity, joint velocities
        double* b = observation_.data();
        const int p = 3 - first;
        noise_.body_position.apply(b);
        noise_.perturb_quaternion(b + p);
        noise_.joint_position.apply(b + p + 4);
        noise_.linear_velocity.apply(b + p + 4 + joints);
        noise_.angular_velocity.apply(b + p + 7 + joints);
        noise_.joint_velocity.apply(b + p + 10 + joints);
      }
    }
    if (trajectory)
      trajectory->observations.insert(trajectory->observations.end(), observation_.begin(), observation_.end());
  };
  // Feet contact of the current state: any contact between a foot geom and the floor.
  std::vector<char>& touching = touching_;  // a member: no allocation per rollout
  touching.assign(feet.size(), 0);
  auto sense_feet = [&] {
    for (std::size_t f = 0; f < feet.size(); ++f) {
      touching[f] = 0;
      for (int i = 0; i < d->ncon; ++i) {
        const mjContact& con = d->contact[i];
        if ((con.geom1 == floor && con.geom2 == feet[f]) || (con.geom2 == floor && con.geom1 == feet[f])) {
          touching[f] = 1;
          break;
        }
      }
      if (noise_.flip_contact()) touching[f] ^= 1;  // a misread contact sensor (contact_flip)
    }
  };
  if (trajectory) {
    *trajectory = Trajectory{};
    trajectory->observations.reserve((c.episode_length + 1) * observation_.size());
    trajectory->actions.reserve(c.episode_length * action_.size());
    trajectory->rewards.reserve(c.episode_length);
  }
  observe();
  sense_feet();
  // QDax reads descriptors on the state *before* each counted step (the transitions' state
  // descriptor): the contact fractions average over the states before steps 0..L, the final
  // position is the one before the last counted step L.
  // The pose fitness and descriptor read: the simulator's, or the measurement's (sensor_noise).
  const auto yaw_now = [&] { return planar ? 0.0 : quaternion_yaw(d->qpos[3], d->qpos[4], d->qpos[5], d->qpos[6]); };
  if (measuring) meter_.start(seed, d->qpos[0], planar ? 0.0 : d->qpos[1], yaw_now());
  const auto pose_x = [&] { return measuring ? meter_.x() : d->qpos[0]; };
  const auto pose_y = [&] { return planar ? 0.0 : measuring ? meter_.y() : d->qpos[1]; };
  double position_x = pose_x();
  double position_y = pose_y();
  const bool actuating = noise_.actuator.on();
  for (std::uint64_t t = 0; t < c.episode_length; ++t) {
    mlp_.forward(observation_.data(), action_.data());
    double energy = 0.0;
    for (int j = 0; j < nu; ++j) {
      double a = action_[j];
      if (!std::isfinite(a))
        return "controller output " + std::to_string(j) + " is not finite at step " + std::to_string(t);
      if (m->actuator_ctrllimited[j]) a = std::clamp(a, m->actuator_ctrlrange[2 * j], m->actuator_ctrlrange[2 * j + 1]);
      d->ctrl[j] = a;
      energy += a * a;  // the cost of the command, whatever the motor then does with it
    }
    if (actuating) {
      // The motor's torque error (N m) in ctrl units, then the driver's saturation.
      std::fill(command_noise_.begin(), command_noise_.end(), 0.0);
      noise_.actuator.apply(command_noise_.data());
      for (int j = 0; j < nu; ++j) {
        double u = d->ctrl[j] +
                   command_noise_[static_cast<std::size_t>(j)] / task_.torque_per_ctrl()[static_cast<std::size_t>(j)];
        if (m->actuator_ctrllimited[j])
          u = std::clamp(u, m->actuator_ctrlrange[2 * j], m->actuator_ctrlrange[2 * j + 1]);
        d->ctrl[j] = u;
      }
    }
    for (std::size_t f = 0; f < feet.size(); ++f) contact_steps_[f] += touching[f] ? 1 : 0;
    position_x = pose_x();
    position_y = pose_y();
    const double x_before = pose_x();
    for (std::uint64_t k = 0; k < c.frame_skip; ++k) mj_step(m, d);
    physics_steps_ += c.frame_skip;
    if (std::string bad = check_state(m, d); !bad.empty())
      return "rollout diverged at control step " + std::to_string(t) + ": " + bad;
    ++steps;

    // Health (Brax v1): unhealthy when z < min, z > max or |pitch| > max, checked after the step.
    const double z = planar ? d->qpos[1] : d->qpos[2];
    const double pitch = planar ? d->qpos[2] : 0.0;
    const bool healthy = !(z < c.healthy_z_min) && !(z > c.healthy_z_max) && !(std::abs(pitch) > c.healthy_angle_max);
    // With termination, Brax pays the survival reward on every counted step, the last included.
    const double survival = c.terminate_when_unhealthy || healthy ? c.survival_reward : 0.0;
    observe();  // the next observation, so the trajectory holds steps + 1 of them
    sense_feet();
    if (measuring) {
      // Odometry integrates the velocity and yaw-rate readings this observation drew.
      const double* v = noise_.linear_velocity.on() ? noise_.linear_velocity.last() : kZeros;
      const double yaw_rate = !planar && noise_.angular_velocity.on() ? noise_.angular_velocity.last()[2] : 0.0;
      const double velocity[2] = {v[0], planar ? 0.0 : v[1]};
      meter_.step(d->qpos[0], planar ? 0.0 : d->qpos[1], yaw_now(), dt, velocity, yaw_rate);
    }
    double contact_cost = 0.0;
    if (c.contact_cost_weight > 0.0) {
      // Gym Ant-v3's contact cost: external contact forces on every body, clipped to [-1, 1].
      mj_rnePostConstraint(m, d);
      for (int i = 6; i < 6 * m->nbody; ++i) {
        const double f = std::clamp(d->cfrc_ext[i], -1.0, 1.0);
        contact_cost += f * f;
      }
      contact_cost *= c.contact_cost_weight;
    }
    const double reward =
        c.forward_reward_weight * (pose_x() - x_before) / dt - c.ctrl_cost_weight * energy - contact_cost + survival;
    total += reward;
    if (trajectory) {
      // The action the policy chose (the MLP's tanh output), as the critic will see it.
      trajectory->actions.insert(trajectory->actions.end(), action_.begin(), action_.end());
      trajectory->rewards.push_back(static_cast<float>(reward));
    }
    if (c.terminate_when_unhealthy && !healthy) {
      terminated = true;
      break;
    }
  }

  info.control_steps = steps;
  info.terminated = terminated;
  if (trajectory) {
    trajectory->steps = static_cast<std::uint32_t>(steps);
    trajectory->terminated = terminated;
  }
  info.final_x = d->qpos[0];
  info.final_y = planar ? 0.0 : d->qpos[1];
  info.final_qpos.assign(d->qpos, d->qpos + m->nq);
  info.final_qvel.assign(d->qvel, d->qvel + m->nv);
  info.measured_x = pose_x();
  info.measured_y = pose_y();
  const Bounds& bounds = task_.spec().descriptor;
  const std::size_t dim = bounds.dimension();
  if (c.descriptor == LocomotionDescriptor::kFinalPosition) {
    descriptor[0] = position_x;
    descriptor[1] = position_y;
  } else {
    for (std::size_t f = 0; f < dim; ++f)
      descriptor[f] = static_cast<double>(contact_steps_[f]) / static_cast<double>(steps);
  }
  // Sensor noise (1 + dim draws whatever the sigmas), then clipping to the descriptor bounds.
  fitness = total + c.fitness_noise * normal(rng);
  for (std::size_t k = 0; k < dim; ++k) {
    const auto e = static_cast<Eigen::Index>(k);
    descriptor[k] = std::clamp(descriptor[k] + c.descriptor_noise * normal(rng), bounds.lower[e], bounds.upper[e]);
  }
  if (!std::isfinite(fitness)) return "non-finite fitness";
  return {};
}

}  // namespace eqd
