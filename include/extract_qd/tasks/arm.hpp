#pragma once
#include <string>

#include "extract_qd/tasks/task.hpp"

namespace eqd {

// The planar redundant arm of the QD literature (Cully et al.; Vassiliades & Mouret).
struct ArmConfig {
  std::string name = "arm_fitness_noise";
  std::uint64_t dofs = 8;
  double fitness_noise = 0.1;     // standard deviation added to each fitness sample
  double descriptor_noise = 0.0;  // standard deviation added to each descriptor dimension
  std::uint64_t cells_per_dimension = 16;
  double fitness_offset = 1.2;  // QD-score offset: 1 + 2 sigma_fitness (authors' code)

  static ArmConfig defaults_for(const std::string& task_name);
  static ArmConfig from_yaml(const YAML::Node& node, const std::string& prefix);
};

// Joint angles theta_i = 2 pi x_i - pi, accumulated along the chain; links of length 1/dofs.
// Descriptor: end-effector (x, y) mapped from [-1, 1]^2 to [0, 1]^2. Fitness: -std(x).
void arm_kinematics(const Vector& genes, double& fitness, Vector& descriptor);

class ArmTask final : public Task {
 public:
  explicit ArmTask(ArmConfig config);
  const TaskSpec& spec() const override { return spec_; }
  std::unique_ptr<TaskWorker> make_worker() const override;
  bool has_ground_truth() const override { return true; }
  void ground_truth(const Vector& genotype, double& fitness, Vector& descriptor) const override;
  const ArmConfig& config() const { return config_; }

 private:
  ArmConfig config_;
  TaskSpec spec_;
};

}  // namespace eqd
