#include "extract_qd/tasks/task.hpp"

#include <map>
#include <stdexcept>

#include "extract_qd/core/config_yaml.hpp"
#include "extract_qd/tasks/external.hpp"

namespace eqd {

namespace {
std::map<std::string, TaskFactory>& registry() {
  static std::map<std::string, TaskFactory> factories;  // built during static initialisation
  return factories;
}
}  // namespace

TaskRegistration::TaskRegistration(std::vector<std::string> names, TaskFactory factory) {
  for (const std::string& name : names) {
    if (!registry().emplace(name, factory).second) throw std::logic_error("task '" + name + "' registered twice");
  }
}

EvaluationResult TaskWorker::evaluate(const Job& job) {
  if (job.record_transitions && !can_record_transitions()) {
    EvaluationResult refused;
    refused.job_id = job.id;
    refused.ok = false;
    refused.error = "this task's worker cannot record transitions (it has no neural-network controller)";
    return refused;
  }
  if (job.noise_free) {
    EvaluationResult refused;
    refused.job_id = job.id;
    refused.ok = false;
    refused.error = "noise-free evaluations are asked of external evaluators only (task.has_ground_truth)";
    return refused;
  }
  // Only for this job: a later direct evaluate() must not inherit the request.
  struct Recording {
    bool& flag;
    ~Recording() { flag = false; }
  } recording{record_transitions_};
  record_transitions_ = job.record_transitions;
  if (!(job.perturbation_sigma > 0.0)) return evaluate(job.id, job.genotype, job.samples, job.noise_seed);
  // Perturbation sampling: sample s is one evaluation of genotype + sigma * eps_s, with its own seed.
  EvaluationResult out;
  out.job_id = job.id;
  const std::size_t dim = static_cast<std::size_t>(job.genotype.size());
  for (std::uint32_t s = 0; s < job.samples; ++s) {
    const Vector genotype = job.genotype + job.perturbation_sigma * perturbation_direction(dim, job.noise_seed, s);
    EvaluationResult r = evaluate(job.id, genotype, 1, derive_seed(job.noise_seed, s));
    if (!r.ok) {
      r.error = "perturbed sample " + std::to_string(s) + ": " + r.error;
      return r;
    }
    out.fitness.insert(out.fitness.end(), r.fitness.begin(), r.fitness.end());
    out.descriptors.insert(out.descriptors.end(), r.descriptors.begin(), r.descriptors.end());
    for (Trajectory& t : r.trajectories) out.trajectories.push_back(std::move(t));
  }
  return out;
}

void Task::ground_truth(const Vector&, double&, Vector&) const {
  throw std::logic_error("task '" + spec().name + "' has no ground truth; use re-evaluations");
}

std::vector<std::string> task_names() {
  std::vector<std::string> names;
  for (const auto& entry : registry()) names.push_back(entry.first);
  return names;
}

std::unique_ptr<Task> make_task(const YAML::Node& task_section, const std::string& prefix) {
  const ConfigReader r(task_section, prefix);
  if (r.has("kind")) {
    const std::string kind = r.choice("kind", "external", {"external"});
    if (kind == "external") return std::make_unique<ExternalTask>(ExternalTaskConfig::from_yaml(task_section, prefix));
  }
  if (!r.has("name")) throw std::invalid_argument("config key '" + r.path("name") + "' is required");
  const std::string name = r.string("name", "");
  const auto found = registry().find(name);
  if (found != registry().end()) return found->second(task_section, prefix);
  std::string known;
  for (const auto& n : task_names()) known += (known.empty() ? "" : ", ") + n;
  throw std::invalid_argument("config key '" + r.path("name") + "': unknown task '" + name + "' (known: " + known +
                              ")");
}

}  // namespace eqd
