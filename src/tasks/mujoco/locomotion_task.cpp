// LocomotionTask: loads and checks the MJCF model once, builds the TaskSpec, registers the
// task names. The rollout itself is in rollout.cpp.
#include <mujoco/mujoco.h>

#include <cstdio>
#include <filesystem>
#include <mutex>
#include <stdexcept>

#include "extract_qd/tasks/mujoco/locomotion.hpp"
#include "mujoco_support.hpp"

namespace eqd {

namespace mujoco_detail {

namespace {
thread_local std::string last_warning_text;
void keep_warning(const char* message) { last_warning_text = message ? message : ""; }
}  // namespace

void install_quiet_warning_handler() {
  // MuJoCo's default warning handler prints to stdout and appends to ./MUJOCO_LOG.TXT. Our
  // rollouts detect every warning through mjData::warning and report it as a failed evaluation,
  // so the text is only kept (per thread) for that reason. Installed once, only if no other
  // handler is set.
  static std::once_flag once;
  std::call_once(once, [] {
    if (!mju_user_warning) mju_user_warning = &keep_warning;
  });
}

std::string last_warning() { return last_warning_text; }
void clear_last_warning() { last_warning_text.clear(); }

}  // namespace mujoco_detail

namespace {

struct RobotLayout {
  int nq, nv, nu;
  int root_joints;   // the unactuated root: x slide, z slide, pitch hinge; or the free joint
  int observations;  // Brax v1's layout (rollout.cpp)
  std::vector<const char*> feet;
};

RobotLayout layout_of(Robot robot, bool observe_xy) {
  switch (robot) {
    case Robot::kWalker: return {9, 9, 6, 3, 17, {"right_foot", "left_foot"}};
    case Robot::kHalfCheetah: return {9, 9, 6, 3, 18, {"ffoot", "bfoot"}};  // the authors' FEET_NAMES order
    case Robot::kAnt:
    default:
      return {15,
              14,
              8,
              1,
              observe_xy ? 29 : 27,
              {"front_left_foot", "front_right_foot", "back_left_foot", "back_right_foot"}};
  }
}

}  // namespace

LocomotionTask::LocomotionTask(LocomotionConfig config, const std::string& prefix) : config_(std::move(config)) {
  mujoco_detail::install_quiet_warning_handler();
  const std::string key = prefix + ".model";
  model_path_ = resolve_model_path(config_.model);
  if (!std::filesystem::is_regular_file(model_path_))
    throw std::invalid_argument("config key '" + key + "': no model file " + model_path_ +
                                " (relative names are looked up in " + model_directory() +
                                ", set EXTRACT_QD_URDF_DIR to change it)");
  char error[1000] = "";
  model_.reset(mj_loadXML(model_path_.c_str(), nullptr, error, sizeof(error)));
  if (!model_)
    throw std::invalid_argument("config key '" + key + "': MuJoCo cannot load " + model_path_ + ": " + error);

  {
    const RobotLayout layout = layout_of(config_.robot, config_.observe_xy);
    const auto fail = [&](const std::string& what) {
      return std::invalid_argument("config key '" + key + "': " + model_path_ + " does not fit task " + config_.name +
                                   ": " + what);
    };
    if (model_->nq != layout.nq || model_->nv != layout.nv || model_->nu != layout.nu)
      throw fail("expected nq " + std::to_string(layout.nq) + ", nv " + std::to_string(layout.nv) + ", nu " +
                 std::to_string(layout.nu) + "; the model has " + std::to_string(model_->nq) + ", " +
                 std::to_string(model_->nv) + ", " + std::to_string(model_->nu));
    const int root_type = model_->njnt > 0 ? model_->jnt_type[0] : -1;
    if (config_.robot == Robot::kAnt ? root_type != mjJNT_FREE : root_type != mjJNT_SLIDE)
      throw fail(config_.robot == Robot::kAnt ? "the first joint must be the torso's free joint"
                                              : "the first joint must be the root x slide");
    floor_geom_ = mj_name2id(model_.get(), mjOBJ_GEOM, "floor");
    if (floor_geom_ < 0) throw fail("no geom named 'floor'");
    for (const char* foot : layout.feet) {
      const int id = mj_name2id(model_.get(), mjOBJ_GEOM, foot);
      if (id < 0) throw fail(std::string("no foot geom named '") + foot + "'");
      foot_geoms_.push_back(id);
    }
    // The actuated joints: every joint after the root, each a hinge with one qpos and one qvel.
    for (int j = layout.root_joints; j < model_->njnt; ++j) {
      if (model_->jnt_type[j] != mjJNT_HINGE)
        throw fail("joint " + std::to_string(j) + " after the root is not a hinge");
      joint_qpos_.push_back(model_->jnt_qposadr[j]);
      joint_qvel_.push_back(model_->jnt_dofadr[j]);
    }
    if (static_cast<int>(joint_qpos_.size()) != layout.nu)
      throw fail("expected " + std::to_string(layout.nu) + " joints after the root, the model has " +
                 std::to_string(joint_qpos_.size()));
    observation_size_ = layout.observations;
    action_size_ = model_->nu;
    control_dt_ = model_->opt.timestep * static_cast<double>(config_.frame_skip);

    // Sensor noise: the torque noise is converted to ctrl units through each motor's gear and
    // gain, and the strength error scales the actuator's gain, bias and force range; both need a
    // plain joint actuator (fixed gain, no or affine bias, no activation dynamics).
    const SensorNoiseConfig& n = config_.sensor_noise;
    for (int a = 0; a < model_->nu; ++a) {
      const bool plain =
          model_->actuator_trntype[a] == mjTRN_JOINT && model_->actuator_gaintype[a] == mjGAIN_FIXED &&
          (model_->actuator_biastype[a] == mjBIAS_NONE || model_->actuator_biastype[a] == mjBIAS_AFFINE) &&
          model_->actuator_dyntype[a] == mjDYN_NONE;
      const double per_ctrl = model_->actuator_gear[6 * a] * model_->actuator_gainprm[mjNGAIN * a];
      if ((n.actuator_torque > 0.0 || n.actuator_gain > 0.0) && (!plain || !(per_ctrl != 0.0)))
        throw std::invalid_argument("config key '" + prefix + ".sensor_noise." +
                                    (n.actuator_torque > 0.0 ? "actuator_torque" : "actuator_gain") + "': actuator " +
                                    std::to_string(a) + " of " + model_path_ +
                                    " is not a plain joint motor (fixed non-zero gain, no activation dynamics)");
      torque_per_ctrl_.push_back(per_ctrl);
    }
    const bool planar = config_.robot != Robot::kAnt;
    sensor_layout_.joints = layout.nu;
    sensor_layout_.orientation = planar ? 1 : 3;
    sensor_layout_.angular_velocity = planar ? 1 : 3;
    sensor_layout_.linear_velocity = planar ? 2 : 3;
    sensor_layout_.body_position = planar || !config_.observe_xy ? 1 : 3;
    sensor_layout_.feet = static_cast<int>(layout.feet.size());
    sensor_layout_.actuators = layout.nu;
    sensor_layout_.bodies = model_->nbody - 1;  // every body but the world
  }

  const Mlp mlp(observation_size_, config_.hidden_layers, action_size_, config_.hidden_activation);
  genotype_size_ = mlp.parameter_count();
  const auto n = static_cast<Eigen::Index>(genotype_size_);
  spec_.name = config_.name;
  spec_.genotype = {Vector::Constant(n, -config_.genotype_bound), Vector::Constant(n, config_.genotype_bound)};
  spec_.initial_genotype = mlp.lecun_uniform_bounds();
  spec_.initial_genotype = {spec_.initial_genotype.lower.cwiseMax(spec_.genotype.lower),
                            spec_.initial_genotype.upper.cwiseMin(spec_.genotype.upper)};
  if (config_.descriptor == LocomotionDescriptor::kFinalPosition) {
    spec_.descriptor = {Vector::Constant(2, -config_.position_bound), Vector::Constant(2, config_.position_bound)};
  } else {
    const auto k = static_cast<Eigen::Index>(foot_geoms_.size());
    spec_.descriptor = {Vector::Zero(k), Vector::Ones(k)};
  }
  if (config_.cells_per_dimension.size() != spec_.descriptor.dimension()) {
    throw std::invalid_argument("config key '" + prefix + ".cells_per_dimension' needs " +
                                std::to_string(spec_.descriptor.dimension()) + " values");
  }
  spec_.cells_per_dimension = config_.cells_per_dimension;
  spec_.policy = PolicySpec{observation_size_, action_size_, config_.hidden_layers, config_.hidden_activation};
  spec_.fitness_offset = config_.fitness_offset_per_step * static_cast<double>(config_.episode_length);
}

LocomotionTask::~LocomotionTask() = default;
void LocomotionTask::ModelDeleter::operator()(mjModel_* m) const { mj_deleteModel(m); }

std::unique_ptr<TaskWorker> LocomotionTask::make_worker() const { return std::make_unique<LocomotionWorker>(*this); }

namespace {
std::unique_ptr<Task> make_locomotion(const YAML::Node& section, const std::string& prefix) {
  return std::make_unique<LocomotionTask>(LocomotionConfig::from_yaml(section, prefix), prefix);
}
const TaskRegistration locomotion_registration(locomotion_task_names(), &make_locomotion);
}  // namespace

}  // namespace eqd
