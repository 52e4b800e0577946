#pragma once
#include <yaml-cpp/yaml.h>

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "extract_qd/core/algorithm.hpp"
#include "extract_qd/core/types.hpp"

namespace eqd {

// Evaluates jobs. One worker per thread: workers may hold mutable simulator state.
class TaskWorker {
 public:
  virtual ~TaskWorker() = default;
  // Never throws for bad genotypes or unstable rollouts: returns ok=false with a reason.
  virtual EvaluationResult evaluate(std::uint64_t job_id, const Vector& genotype, std::uint32_t samples,
                                    std::uint64_t noise_seed) = 0;
  // A whole job, perturbation sampling and transition recording included: every evaluation path
  // goes through here.
  EvaluationResult evaluate(const Job& job);
  // Workers that can return each rollout's transitions (MLP controllers) say so.
  virtual bool can_record_transitions() const { return false; }

 protected:
  // Set from the job for the duration of evaluate(job): fill EvaluationResult::trajectories.
  bool record_transitions_ = false;
};

class Task {
 public:
  virtual ~Task() = default;
  virtual const TaskSpec& spec() const = 0;
  virtual std::unique_ptr<TaskWorker> make_worker() const = 0;
  virtual bool has_ground_truth() const { return false; }
  // Noise-free fitness and descriptor; only when has_ground_truth().
  virtual void ground_truth(const Vector& genotype, double& fitness, Vector& descriptor) const;
  // External tasks (task.kind: external) are evaluated by nodes outside this package: no worker
  // runs in process, make_worker() throws.
  virtual bool external() const { return false; }
  // External tasks whose evaluators return noise-free values (jobs with noise_free set): the
  // corrected archive asks them instead of re-evaluating R times.
  virtual bool evaluators_have_ground_truth() const { return false; }
  // Seconds one sample may take at most (slow evaluations: a batch's deadline is at least this
  // times its samples); 0: the optimiser's own deadlines only.
  virtual double evaluation_deadline() const { return 0.0; }
};

using TaskFactory = std::unique_ptr<Task> (*)(const YAML::Node& task_section, const std::string& prefix);

// Each backend registers its task names from a static object in its own source file, so adding
// a backend never edits the factory. Registering a name twice throws at start-up.
struct TaskRegistration {
  TaskRegistration(std::vector<std::string> names, TaskFactory factory);
};

// Known task names, sorted, for messages and --help.
std::vector<std::string> task_names();
// Builds the task named by `task.name` from its config section (or, with `task.kind: external`, an
// external task declared by the section); throws std::invalid_argument naming the key.
std::unique_ptr<Task> make_task(const YAML::Node& task_section, const std::string& prefix = "task");

}  // namespace eqd
