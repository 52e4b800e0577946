#pragma once
// A task declared entirely in YAML (`task.kind: external`) whose evaluations come from nodes
// outside this package that speak the protocol of docs/protocol.md (for instance the Python
// client `extract_qd.Evaluator`). The optimiser needs only the shapes and bounds.
#include <string>
#include <vector>

#include "extract_qd/tasks/task.hpp"

namespace eqd {

struct ExternalTaskConfig {
  std::string name;  // what evaluators announce in their heartbeats
  std::size_t genotype_size = 0;
  Vector genotype_lower, genotype_upper;  // variation clips offspring to these
  Vector initial_lower, initial_upper;    // random initial genotypes; default: the genotype bounds
  std::size_t descriptor_size = 0;
  Vector descriptor_lower, descriptor_upper;
  std::vector<int> cells_per_dimension;
  double fitness_offset = 0.0;       // added to every fitness in QD-scores
  bool has_ground_truth = false;     // evaluators answer noise-free jobs (a real robot: false)
  double evaluation_deadline = 0.0;  // s one sample may take at most; 0: the optimiser's deadlines

  // Reads and validates `section`; throws std::invalid_argument naming `prefix`.key.
  static ExternalTaskConfig from_yaml(const YAML::Node& section, const std::string& prefix);
};

class ExternalTask final : public Task {
 public:
  explicit ExternalTask(ExternalTaskConfig config);
  const TaskSpec& spec() const override { return spec_; }
  // Throws std::invalid_argument: nothing in this process can evaluate an external task.
  std::unique_ptr<TaskWorker> make_worker() const override;
  bool external() const override { return true; }
  bool evaluators_have_ground_truth() const override { return config_.has_ground_truth; }
  double evaluation_deadline() const override { return config_.evaluation_deadline; }
  const ExternalTaskConfig& config() const { return config_; }

 private:
  ExternalTaskConfig config_;
  TaskSpec spec_;
};

// The message every in-process path (eqd_run, eqd_replay's correction, simulator_node) gives when
// asked to evaluate an external task.
std::string external_task_refusal(const std::string& task_name, const std::string& program);

}  // namespace eqd
