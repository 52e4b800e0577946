#pragma once
// MuJoCo locomotion tasks: `walker`, `ant` (omnidirectional), `qdrl_walker`, `qdrl_cheetah`,
// `qdrl_ant`. One read-only mjModel per task, one mjData per worker; an MLP controller (ReLU
// hidden layers, tanh output, as the authors' QDax MLP) whose genotype is its flattened weights
// and biases. See docs/mujoco_tasks.md, and docs/tasks.md for the source of every value.
//
// MuJoCo types are only forward-declared here: mujoco.h stays private to extract_qd_core.
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "extract_qd/tasks/mlp.hpp"
#include "extract_qd/tasks/sensor_noise.hpp"
#include "extract_qd/tasks/task.hpp"

struct mjModel_;
struct mjData_;

namespace eqd {

enum class Robot { kWalker, kAnt, kHalfCheetah };
enum class LocomotionDescriptor { kFeetContact, kFinalPosition };

struct LocomotionConfig {
  std::string name = "walker";
  Robot robot = Robot::kWalker;
  LocomotionDescriptor descriptor = LocomotionDescriptor::kFeetContact;
  std::string model = "walker.xml";     // MJCF file: absolute, or relative to the model folder
  std::uint64_t episode_length = 1000;  // control steps
  std::uint64_t frame_skip = 4;         // physics steps per control step
  std::vector<int> hidden_layers{8, 8};
  HiddenActivation hidden_activation = HiddenActivation::kRelu;  // output layer: always tanh
  bool observe_xy = true;              // ant robots: the torso's x, y lead the observation (29, else 27)
  double initial_state_noise = 0.05;   // half-width of U(-r, r) on the joints' angles and velocities
  double fitness_noise = 0.0;          // sd of Gaussian noise on each fitness sample
  double descriptor_noise = 0.0;       // sd of Gaussian noise on each descriptor dimension
  double forward_reward_weight = 1.0;  // x velocity (m/s) per control step
  double ctrl_cost_weight = 0.001;     // times sum of squared actions per control step
  double contact_cost_weight = 0.0;    // ant robots: times sum of squared clipped external forces
  double survival_reward = 1.0;        // per counted control step (while healthy without termination)
  bool terminate_when_unhealthy = true;
  double healthy_z_min = 0.7;  // torso height range of the health condition
  double healthy_z_max = 2.0;
  double healthy_angle_max = 1.0;  // planar robots: |torso pitch| (rad) of the health condition
  double position_bound = 0.0;     // final-position descriptor: bounds [-b, b]^2
  std::vector<int> cells_per_dimension{16, 16};
  double fitness_offset_per_step = 0.0;  // QD-score offset = this x episode_length
  double genotype_bound = 10.0;          // genes clipped to [-b, b] by variation
  SensorNoiseConfig sensor_noise;        // `sensor_noise`: all zero except in the *_sensor_noise tasks

  // Defaults of a registered task name; throws std::invalid_argument naming task.name otherwise.
  static LocomotionConfig defaults_for(const std::string& task_name);
  // Every key validated; a key unknown for this task throws std::invalid_argument naming it.
  static LocomotionConfig from_yaml(const YAML::Node& node, const std::string& prefix);
};

// Names registered by this backend: the five tasks, then walker_sensor_noise and
// ant_sensor_noise (the walker and the ant with the sensor noise of docs/noise.md).
std::vector<std::string> locomotion_task_names();
// What the task's controller and descriptor read, for `sensor_noise`'s keys.
SensorNoiseScope locomotion_noise_scope(const LocomotionConfig& c);
// Folder of the robot models: $EXTRACT_QD_URDF_DIR, else the source tree's urdf/.
std::string model_directory();
// `model` if absolute, else model_directory()/model.
std::string resolve_model_path(const std::string& model);

class LocomotionTask final : public Task {
 public:
  // Loads and checks the model; throws std::invalid_argument naming `<prefix>.model` on failure.
  explicit LocomotionTask(LocomotionConfig config, const std::string& prefix = "task");
  ~LocomotionTask() override;
  const TaskSpec& spec() const override { return spec_; }
  std::unique_ptr<TaskWorker> make_worker() const override;

  const LocomotionConfig& config() const { return config_; }
  const mjModel_* model() const { return model_.get(); }
  const std::string& model_path() const { return model_path_; }
  int observation_size() const { return observation_size_; }
  int action_size() const { return action_size_; }
  double control_dt() const { return control_dt_; }  // timestep x frame_skip (s)
  int floor_geom() const { return floor_geom_; }
  const std::vector<int>& foot_geoms() const { return foot_geoms_; }
  // qpos and qvel addresses of the actuated joints (every joint but the root): where the
  // initial-state noise goes, as Brax's reset perturbs joint angles and velocities only.
  const std::vector<int>& joint_qpos() const { return joint_qpos_; }
  const std::vector<int>& joint_qvel() const { return joint_qvel_; }
  std::size_t genotype_size() const { return genotype_size_; }
  // Joint torque (N m) per unit of each actuator's ctrl (gear x gain): converts the torque noise.
  const std::vector<double>& torque_per_ctrl() const { return torque_per_ctrl_; }
  // How many values each sensor has on this robot (the noise layout).
  const SensorLayout& sensor_layout() const { return sensor_layout_; }

 private:
  LocomotionConfig config_;
  std::string model_path_;
  struct ModelDeleter {
    void operator()(mjModel_* m) const;
  };
  std::unique_ptr<mjModel_, ModelDeleter> model_;
  TaskSpec spec_;
  int observation_size_ = 0;
  int action_size_ = 0;
  double control_dt_ = 0.0;
  int floor_geom_ = -1;
  std::vector<int> foot_geoms_;
  std::vector<int> joint_qpos_;
  std::vector<int> joint_qvel_;
  std::size_t genotype_size_ = 0;
  std::vector<double> torque_per_ctrl_;
  SensorLayout sensor_layout_;
};

// What one rollout did, for tests and benchmarks.
struct RolloutInfo {
  std::uint64_t control_steps = 0;  // control steps taken (<= episode_length)
  bool terminated = false;          // ended early by the health condition
  double final_x = 0.0;             // torso after the last step
  double final_y = 0.0;
  std::vector<double> initial_qpos;  // the perturbed initial state (after the noise, before any step)
  std::vector<double> initial_qvel;
  std::vector<double> final_qpos;  // the state after the last step
  std::vector<double> final_qvel;
  double measured_x = 0.0;  // the torso after the last step as the pose measurement saw it
  double measured_y = 0.0;
  double friction_scale = 1.0;      // this rollout's physical factors (sensor_noise)
  std::vector<double> mass_scales;  // per body after the world; empty: nominal
  std::vector<double> gains;        // per actuator; empty: nominal
};

class LocomotionWorker final : public TaskWorker {
 public:
  explicit LocomotionWorker(const LocomotionTask& task);
  ~LocomotionWorker() override;
  LocomotionWorker(const LocomotionWorker&) = delete;
  LocomotionWorker& operator=(const LocomotionWorker&) = delete;

  EvaluationResult evaluate(std::uint64_t job_id, const Vector& genotype, std::uint32_t samples,
                            std::uint64_t noise_seed) override;
  bool can_record_transitions() const override { return true; }
  // Rollouts of the last evaluate(), one per sample (empty entries after a failure).
  const std::vector<RolloutInfo>& last_rollouts() const { return rollouts_; }
  // Physics steps (mj_step calls) since construction.
  std::uint64_t physics_steps() const { return physics_steps_; }

 private:
  // One rollout; returns an empty string on success, else why it failed.
  // `trajectory`, when given, receives the rollout's transitions.
  std::string rollout(std::uint64_t seed, double& fitness, double* descriptor, RolloutInfo& info,
                      Trajectory* trajectory);

  // Applies this rollout's physical factors to the worker's own copy of the model; returns it
  // (the task's shared model when sensor_noise varies no parameter).
  const mjModel_* vary_model();

  const LocomotionTask& task_;
  mjData_* data_ = nullptr;
  mjModel_* varied_ = nullptr;  // the worker's model copy, only when parameters vary
  RolloutNoise noise_;
  PoseMeter meter_;
  Mlp mlp_;
  std::vector<double> observation_;
  std::vector<double> action_;
  std::vector<std::uint64_t> contact_steps_;
  std::vector<char> touching_;         // feet in contact with the floor in the current state
  std::vector<double> command_noise_;  // this step's actuator noise (N m)
  std::vector<RolloutInfo> rollouts_;
  std::uint64_t physics_steps_ = 0;
};

}  // namespace eqd
