// One rollout of an MLP controller on a MuJoCo model: reset with the seeded initial-state
// perturbation, control steps of `frame_skip` physics steps each, health-based termination,
// reward and feet contacts accumulated per control step. Never throws for a bad genotype or an
// unstable simulation: those become failed evaluations with a reason.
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

constexpr double kWalkerVelocityClip = 10.0;  // Gym Walker2d clips observed velocities to +-10

// Warnings that mean the simulation can no longer be trusted. On a bad qpos/qvel/qacc MuJoCo
// resets the mjData and carries on, so the counter is the only trace left.
constexpr int kFatalWarnings[] = {mjWARN_BADQPOS, mjWARN_BADQVEL, mjWARN_BADQACC, mjWARN_BADCTRL,
                                  mjWARN_CONTACTFULL, mjWARN_CNSTRFULL};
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
      mlp_(task.observation_size(), task.config().hidden_layers, task.action_size()),
      observation_(static_cast<std::size_t>(task.observation_size())),
      action_(static_cast<std::size_t>(task.action_size())),
      contact_steps_(task.foot_geoms().size()) {
  if (!data_) throw std::runtime_error("MuJoCo could not allocate mjData for task " + task.config().name);
}

LocomotionWorker::~LocomotionWorker() { mj_deleteData(data_); }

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
    if (std::string e = mujoco_guard::run([&] { why = rollout(derive_seed(noise_seed, s), r.fitness[s], r.descriptors.data() + s * dim, rollouts_[s], record_transitions_ ? &r.trajectories[s] : nullptr); }); !e.empty()) why = e;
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
  const mjModel* m = task_.model();
  mjData* d = data_;
  const LocomotionConfig& c = task_.config();
  const bool planar = c.robot != Robot::kAnt;
  NoiseRng rng(seed);
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  std::normal_distribution<double> normal(0.0, 1.0);

  // Initial state: the model's rest pose plus U(-r, r) on every qpos and qvel (nq + nv draws
  // whatever r, so r = 0 gives the unperturbed state exactly).
  mj_resetData(m, d);
  mujoco_detail::clear_last_warning();
  const double r = c.initial_state_noise;
  for (int i = 0; i < m->nq; ++i) d->qpos[i] += r * (2.0 * unit(rng) - 1.0);
  for (int i = 0; i < m->nv; ++i) d->qvel[i] += r * (2.0 * unit(rng) - 1.0);
  if (!planar) mju_normalize4(d->qpos + 3);  // the free joint's quaternion
  mj_forward(m, d);
  if (std::string bad = check_state(m, d); !bad.empty()) return "initial state invalid: " + bad;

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
  // Observation (Gym definitions): walker qpos[1:] and clipped qvel; cheetah and ant the whole
  // qpos (x, and y for the ant, included) and qvel.
  auto observe = [&] {
    double* o = observation_.data();
    if (c.robot == Robot::kWalker) {
      for (int i = 1; i < nq; ++i) *o++ = d->qpos[i];
      for (int i = 0; i < nv; ++i) *o++ = std::clamp(d->qvel[i], -kWalkerVelocityClip, kWalkerVelocityClip);
    } else {
      for (int i = 0; i < nq; ++i) *o++ = d->qpos[i];
      for (int i = 0; i < nv; ++i) *o++ = d->qvel[i];
    }
    if (trajectory) trajectory->observations.insert(trajectory->observations.end(), observation_.begin(), observation_.end());
  };
  if (trajectory) {
    *trajectory = Trajectory{};
    trajectory->observations.reserve((c.episode_length + 1) * observation_.size());
    trajectory->actions.reserve(c.episode_length * action_.size());
    trajectory->rewards.reserve(c.episode_length);
  }
  observe();
  for (std::uint64_t t = 0; t < c.episode_length; ++t) {
    mlp_.forward(observation_.data(), action_.data());
    double energy = 0.0;
    for (int j = 0; j < nu; ++j) {
      double a = action_[j];
      if (!std::isfinite(a)) return "controller output " + std::to_string(j) + " is not finite at step " + std::to_string(t);
      if (m->actuator_ctrllimited[j]) a = std::clamp(a, m->actuator_ctrlrange[2 * j], m->actuator_ctrlrange[2 * j + 1]);
      d->ctrl[j] = a;
      energy += a * a;
    }
    const double x_before = d->qpos[0];
    for (std::uint64_t k = 0; k < c.frame_skip; ++k) mj_step(m, d);
    physics_steps_ += c.frame_skip;
    if (std::string bad = check_state(m, d); !bad.empty())
      return "rollout diverged at control step " + std::to_string(t) + ": " + bad;
    ++steps;

    const double z = planar ? d->qpos[1] : d->qpos[2];
    const double pitch = planar ? d->qpos[2] : 0.0;
    const bool healthy = z > c.healthy_z_min && z < c.healthy_z_max && std::abs(pitch) < c.healthy_angle_max;
    const double reward = c.forward_reward_weight * (d->qpos[0] - x_before) / dt - c.ctrl_cost_weight * energy +
                          (healthy ? c.survival_reward : 0.0);
    total += reward;
    observe();  // the next observation, so the trajectory holds steps + 1 of them
    if (trajectory) {
      // The action the policy chose (the MLP's tanh output), as the critic will see it.
      trajectory->actions.insert(trajectory->actions.end(), action_.begin(), action_.end());
      trajectory->rewards.push_back(static_cast<float>(reward));
    }

    // Feet contact at the end of the control step: any contact between a foot geom and the floor.
    for (std::size_t f = 0; f < feet.size(); ++f) {
      for (int i = 0; i < d->ncon; ++i) {
        const mjContact& con = d->contact[i];
        if ((con.geom1 == floor && con.geom2 == feet[f]) || (con.geom2 == floor && con.geom1 == feet[f])) {
          ++contact_steps_[f];
          break;
        }
      }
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
  const Bounds& bounds = task_.spec().descriptor;
  const std::size_t dim = bounds.dimension();
  if (c.descriptor == LocomotionDescriptor::kFinalPosition) {
    descriptor[0] = info.final_x;
    descriptor[1] = info.final_y;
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
