// make_experiment_task: the task of an experiment, with the run-level test hook
// `task.debug_mujoco_error_above` (see experiment.hpp) taken off the task's own section.
#include <stdexcept>
#include <string>

#include "extract_qd/core/config_yaml.hpp"
#include "extract_qd/runner/experiment.hpp"
#include "extract_qd/tasks/mujoco/error_guard.hpp"

namespace eqd {

namespace {

constexpr const char* kPoisonKey = "debug_mujoco_error_above";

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
      r.error = std::string("task.") + kPoisonKey + ": this task stepped no MuJoCo model (the key only works on "
                "MuJoCo tasks)";
    }
    return r;
  }
  bool can_record_transitions() const override { return inner_->can_record_transitions(); }

 private:
  std::unique_ptr<TaskWorker> inner_;
  double threshold_;
};

class PoisonTask final : public Task {
 public:
  PoisonTask(std::unique_ptr<Task> inner, double threshold) : inner_(std::move(inner)), threshold_(threshold) {}
  const TaskSpec& spec() const override { return inner_->spec(); }
  std::unique_ptr<TaskWorker> make_worker() const override {
    return std::make_unique<PoisonWorker>(inner_->make_worker(), threshold_);
  }
  bool has_ground_truth() const override { return inner_->has_ground_truth(); }
  void ground_truth(const Vector& genotype, double& fitness, Vector& descriptor) const override {
    inner_->ground_truth(genotype, fitness, descriptor);
  }

 private:
  std::unique_ptr<Task> inner_;
  double threshold_;
};

}  // namespace

std::unique_ptr<Task> make_experiment_task(const YAML::Node& section, const std::string& prefix) {
  const ConfigReader reader(section, prefix);
  if (!reader.has(kPoisonKey)) return make_task(section, prefix);
  const double threshold = reader.real(kPoisonKey, 0.0);
  YAML::Node task = YAML::Clone(section);
  task.remove(kPoisonKey);
  return std::make_unique<PoisonTask>(make_task(task, prefix), threshold);
}

}  // namespace eqd
