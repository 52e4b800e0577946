#include "extract_qd/tasks/external.hpp"

#include <cmath>
#include <stdexcept>

#include "extract_qd/core/config_yaml.hpp"

namespace eqd {

namespace {

// A bound given as one number (every dimension) or as a list of `size` numbers.
Vector read_bounds(const YAML::Node& section, const ConfigReader& r, const std::string& key, std::size_t size,
                   const Vector* fallback) {
  const YAML::Node node = section[key];
  if (!node) {
    if (fallback) return *fallback;
    throw std::invalid_argument("config key '" + r.path(key) + "' is required (a number, or a list of " +
                                std::to_string(size) + " numbers)");
  }
  Vector out(static_cast<Eigen::Index>(size));
  auto number = [&](const YAML::Node& n, const std::string& where) {
    double v = 0.0;
    try {
      v = n.as<double>();
    } catch (const YAML::Exception&) {
      throw std::invalid_argument("config key '" + where + "' must be a number");
    }
    if (!std::isfinite(v)) throw std::invalid_argument("config key '" + where + "' must be finite");
    return v;
  };
  if (node.IsScalar()) {
    out.setConstant(number(node, r.path(key)));
  } else if (node.IsSequence()) {
    if (node.size() != size)
      throw std::invalid_argument("config key '" + r.path(key) + "' has " + std::to_string(node.size()) +
                                  " values; it needs " + std::to_string(size) + " (or one number for all)");
    for (std::size_t i = 0; i < size; ++i)
      out[static_cast<Eigen::Index>(i)] = number(node[i], r.path(key) + "[" + std::to_string(i) + "]");
  } else {
    throw std::invalid_argument("config key '" + r.path(key) + "' must be a number or a list of numbers");
  }
  return out;
}

void check_order(const Vector& lower, const Vector& upper, const ConfigReader& r, const std::string& lower_key,
                 const std::string& upper_key, bool strict) {
  for (Eigen::Index i = 0; i < lower.size(); ++i) {
    if (strict ? !(lower[i] < upper[i]) : !(lower[i] <= upper[i]))
      throw std::invalid_argument("config key '" + r.path(upper_key) + "': dimension " + std::to_string(i) +
                                  " has upper bound " + std::to_string(upper[i]) + (strict ? " <= " : " < ") +
                                  r.path(lower_key) + " " + std::to_string(lower[i]));
  }
}

}  // namespace

ExternalTaskConfig ExternalTaskConfig::from_yaml(const YAML::Node& section, const std::string& prefix) {
  const ConfigReader r(section, prefix);
  // `evaluator` is the evaluators' own map (their noise levels, robot address...): the optimiser
  // passes it on in experiment_config and never reads it.
  r.reject_unknown({"name", "kind", "genotype_size", "genotype_lower", "genotype_upper", "initial_genotype_lower",
                    "initial_genotype_upper", "descriptor_size", "descriptor_lower", "descriptor_upper",
                    "cells_per_dimension", "fitness_offset", "has_ground_truth", "evaluation_deadline", "evaluator"});
  ExternalTaskConfig c;
  if (!r.has("name"))
    throw std::invalid_argument("config key '" + r.path("name") + "' is required: the task name evaluators announce");
  c.name = r.string("name", "");
  if (c.name.empty()) throw std::invalid_argument("config key '" + r.path("name") + "' must not be empty");
  for (const char* key : {"genotype_size", "descriptor_size", "cells_per_dimension"})
    if (!r.has(key)) throw std::invalid_argument("config key '" + r.path(key) + "' is required for an external task");
  c.genotype_size = r.count("genotype_size", 0, 1);
  c.descriptor_size = r.count("descriptor_size", 0, 1);
  c.genotype_lower = read_bounds(section, r, "genotype_lower", c.genotype_size, nullptr);
  c.genotype_upper = read_bounds(section, r, "genotype_upper", c.genotype_size, nullptr);
  check_order(c.genotype_lower, c.genotype_upper, r, "genotype_lower", "genotype_upper", false);
  c.initial_lower = read_bounds(section, r, "initial_genotype_lower", c.genotype_size, &c.genotype_lower);
  c.initial_upper = read_bounds(section, r, "initial_genotype_upper", c.genotype_size, &c.genotype_upper);
  check_order(c.initial_lower, c.initial_upper, r, "initial_genotype_lower", "initial_genotype_upper", false);
  c.descriptor_lower = read_bounds(section, r, "descriptor_lower", c.descriptor_size, nullptr);
  c.descriptor_upper = read_bounds(section, r, "descriptor_upper", c.descriptor_size, nullptr);
  check_order(c.descriptor_lower, c.descriptor_upper, r, "descriptor_lower", "descriptor_upper", true);
  const YAML::Node cells = section["cells_per_dimension"];
  if (cells.IsScalar()) {
    const std::uint64_t n = r.count("cells_per_dimension", 0, 1);
    if (n > 1000000000ULL)
      throw std::invalid_argument("config key '" + r.path("cells_per_dimension") + "' is too large");
    c.cells_per_dimension.assign(c.descriptor_size, static_cast<int>(n));
  } else {
    c.cells_per_dimension = r.integers("cells_per_dimension", {}, 1);
    if (c.cells_per_dimension.size() != c.descriptor_size)
      throw std::invalid_argument(
          "config key '" + r.path("cells_per_dimension") + "' has " + std::to_string(c.cells_per_dimension.size()) +
          " values; it needs descriptor_size = " + std::to_string(c.descriptor_size) + " (or one number for all)");
  }
  c.fitness_offset = r.real("fitness_offset", 0.0);
  if (!std::isfinite(c.fitness_offset))
    throw std::invalid_argument("config key '" + r.path("fitness_offset") + "' must be finite");
  c.has_ground_truth = r.boolean("has_ground_truth", false);
  c.evaluation_deadline = r.real_in("evaluation_deadline", 0.0, 0.0, 1e7);
  return c;
}

ExternalTask::ExternalTask(ExternalTaskConfig config) : config_(std::move(config)) {
  if (config_.name.empty()) throw std::invalid_argument("config key 'task.name' must not be empty");
  if (config_.genotype_size < 1) throw std::invalid_argument("config key 'task.genotype_size' must be >= 1");
  if (config_.descriptor_size < 1) throw std::invalid_argument("config key 'task.descriptor_size' must be >= 1");
  const auto g = static_cast<Eigen::Index>(config_.genotype_size);
  const auto d = static_cast<Eigen::Index>(config_.descriptor_size);
  if (config_.genotype_lower.size() != g || config_.genotype_upper.size() != g || config_.initial_lower.size() != g ||
      config_.initial_upper.size() != g)
    throw std::invalid_argument("config key 'task.genotype_lower': bounds must have task.genotype_size values");
  if (config_.descriptor_lower.size() != d || config_.descriptor_upper.size() != d ||
      config_.cells_per_dimension.size() != config_.descriptor_size)
    throw std::invalid_argument(
        "config key 'task.descriptor_lower': bounds and cells must have task.descriptor_size values");
  spec_.name = config_.name;
  spec_.genotype = {config_.genotype_lower, config_.genotype_upper};
  spec_.initial_genotype = {config_.initial_lower, config_.initial_upper};
  spec_.descriptor = {config_.descriptor_lower, config_.descriptor_upper};
  spec_.cells_per_dimension = config_.cells_per_dimension;
  spec_.fitness_offset = config_.fitness_offset;
}

std::unique_ptr<TaskWorker> ExternalTask::make_worker() const {
  throw std::invalid_argument(external_task_refusal(spec_.name, "this process"));
}

std::string external_task_refusal(const std::string& task_name, const std::string& program) {
  return "task '" + task_name +
         "' is external (task.kind: external): its evaluations come from evaluator nodes "
         "that speak docs/protocol.md, and " +
         program +
         " has no evaluator for it. Run it through ROS: "
         "roslaunch extract_qd experiment.launch task:=" +
         task_name +
         " workers:=0, then start your evaluators "
         "(README, \"Evaluate on your own robot\")";
}

}  // namespace eqd
