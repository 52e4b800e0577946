// make_experiment_task: the task of an experiment (a task plugin's when the section names one),
// with the run-level test hook `task.debug_mujoco_error_above` (see experiment.hpp) taken off the
// task's own section.
#include <chrono>
#include <stdexcept>
#include <string>
#include <thread>

#include "extract_qd/core/config_yaml.hpp"
#include "extract_qd/runner/experiment.hpp"
#include "extract_qd/tasks/plugin.hpp"
#include "extract_qd/tasks/mujoco/error_guard.hpp"

namespace eqd {

namespace {

constexpr const char* kPoisonKey = "debug_mujoco_error_above";
constexpr const char* kDelayKey = "debug_delay_per_job";  // s slept per job (benchmarks of slow evaluations)

class PoisonWorker final : public TaskWorker {
 public:
  PoisonWorker(std::unique_ptr<TaskWorker> inner, double threshold) : inner_(std::move(inner)), threshold_(threshold) {}

  EvaluationResult evaluate(std::uint64_t job_id, const Vector& genotype, std::uint32_t samples,
                            std::uint64_t noise_seed) override {
    Job job;  // perturbations are already applied by TaskWorker::evaluate(job) on this worker
    job.id = job_id;
    job.genotype = genotype;
    job.samples = samples;
    job.noise_seed = noise_seed;
    job.record_transitions = record_transitions_;
    if (!(genotype.size() > 0 && genotype[0] > threshold_)) return inner_->evaluate(job);
    mujoco_guard::Poison poison;
    EvaluationResult r = inner_->evaluate(job);
    if (!poison.consumed()) {
      r = EvaluationResult{};
      r.job_id = job_id;
      r.ok = false;
      r.error = std::string("task.") + kPoisonKey +
                ": this task stepped no MuJoCo model (the key only works on "
                "MuJoCo tasks)";
    }
    return r;
  }
  bool can_record_transitions() const override { return inner_->can_record_transitions(); }

 private:
  std::unique_ptr<TaskWorker> inner_;
  double threshold_;
};

// A task whose every job takes `delay` seconds more (benchmarks: an evaluation of known cost).
class DelayWorker final : public TaskWorker {
 public:
  DelayWorker(std::unique_ptr<TaskWorker> inner, double delay) : inner_(std::move(inner)), delay_(delay) {}
  EvaluationResult evaluate(std::uint64_t job_id, const Vector& genotype, std::uint32_t samples,
                            std::uint64_t noise_seed) override {
    std::this_thread::sleep_for(std::chrono::duration<double>(delay_));
    Job job;
    job.id = job_id;
    job.genotype = genotype;
    job.samples = samples;
    job.noise_seed = noise_seed;
    job.record_transitions = record_transitions_;
    return inner_->evaluate(job);
  }
  bool can_record_transitions() const override { return inner_->can_record_transitions(); }

 private:
  std::unique_ptr<TaskWorker> inner_;
  double delay_;
};

// The inner task with each worker wrapped in `Worker` (built from the inner worker and `parameter`):
// everything else is the inner task's.
template <typename Worker>
class WrappedTask final : public Task {
 public:
  WrappedTask(std::unique_ptr<Task> inner, double parameter) : inner_(std::move(inner)), parameter_(parameter) {}
  const TaskSpec& spec() const override { return inner_->spec(); }
  std::unique_ptr<TaskWorker> make_worker() const override {
    return std::make_unique<Worker>(inner_->make_worker(), parameter_);
  }
  bool has_ground_truth() const override { return inner_->has_ground_truth(); }
  void ground_truth(const Vector& genotype, double& fitness, Vector& descriptor) const override {
    inner_->ground_truth(genotype, fitness, descriptor);
  }
  bool external() const override { return inner_->external(); }
  bool evaluators_have_ground_truth() const override { return inner_->evaluators_have_ground_truth(); }
  double evaluation_deadline() const override { return inner_->evaluation_deadline(); }

 private:
  std::unique_ptr<Task> inner_;
  double parameter_;
};

}  // namespace

std::unique_ptr<Task> make_experiment_task(const YAML::Node& section, const std::string& prefix) {
  const ConfigReader reader(section, prefix);
  const bool poison = reader.has(kPoisonKey);
  const bool slow = reader.has(kDelayKey);
  const double threshold = poison ? reader.real(kPoisonKey, 0.0) : 0.0;
  const double delay = slow ? reader.real_in(kDelayKey, 0.0, 0.0, 3600.0) : 0.0;
  YAML::Node task = YAML::Clone(section);
  task.remove(kPoisonKey);
  task.remove(kDelayKey);
  // A C++ task of another package when the section names a plugin.
  std::unique_ptr<Task> made = reader.has("plugin") ? make_plugin_task(task, prefix) : make_task(task, prefix);
  if (poison) made = std::make_unique<WrappedTask<PoisonWorker>>(std::move(made), threshold);
  if (slow) made = std::make_unique<WrappedTask<DelayWorker>>(std::move(made), delay);
  return made;
}

}  // namespace eqd
