#include "extract_qd/tasks/task.hpp"

#include <stdexcept>

#include "extract_qd/core/config.hpp"
#include "extract_qd/tasks/arm.hpp"

namespace eqd {

void Task::ground_truth(const Vector&, double&, Vector&) const {
  throw std::logic_error("task '" + spec().name + "' has no ground truth; use re-evaluations");
}

std::vector<std::string> task_names() { return {"arm_fitness_noise", "arm_descriptor_noise"}; }

std::unique_ptr<Task> make_task(const YAML::Node& task_section, const std::string& prefix) {
  const ConfigReader r(task_section, prefix);
  if (!r.has("name")) throw std::invalid_argument("config key '" + r.path("name") + "' is required");
  const std::string name = r.string("name", "");
  if (name == "arm_fitness_noise" || name == "arm_descriptor_noise")
    return std::make_unique<ArmTask>(ArmConfig::from_yaml(task_section, prefix));
  std::string known;
  for (const auto& n : task_names()) known += (known.empty() ? "" : ", ") + n;
  throw std::invalid_argument("config key '" + r.path("name") + "': unknown task '" + name + "' (known: " + known + ")");
}

}  // namespace eqd
