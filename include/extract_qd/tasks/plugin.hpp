#pragma once
// C++ tasks from other packages, loaded by name at run time with class_loader. A task plugin is a
// shared library (lib<name>.so, in its own catkin package) holding a TaskPlugin registered with
//   #include <class_loader/register_macro.hpp>
//   CLASS_LOADER_REGISTER_CLASS(my_pkg::MyTasks, eqd::TaskPlugin)
// A task section with `plugin: <name>` loads it (eqd_run, the nodes and eqd_replay alike) and asks
// it for the task named by `task.name`. examples/task_plugin/ is a complete one.
#include <yaml-cpp/yaml.h>

#include <memory>
#include <string>
#include <vector>

#include "extract_qd/tasks/task.hpp"

namespace eqd {

class TaskPlugin {
 public:
  virtual ~TaskPlugin() = default;
  // The task.name values this plugin builds.
  virtual std::vector<std::string> task_names() const = 0;
  // Builds the task from its section (without the `plugin` key); throws std::invalid_argument
  // naming `prefix`.key, as every task does.
  virtual std::unique_ptr<Task> make_task(const YAML::Node& section, const std::string& prefix) const = 0;
};

// Where `plugin: NAME` is looked for: NAME itself when it is a path (holds a '/'), else
// lib<NAME>.so in each directory of $EXTRACT_QD_PLUGIN_PATH, then of $LD_LIBRARY_PATH (which a
// sourced catkin workspace sets to its lib folders). Throws std::invalid_argument naming
// `prefix`.plugin and every place tried.
std::string find_task_plugin(const std::string& name, const std::string& prefix);

// The task of a section with a `plugin` key. The library stays loaded until the process ends.
std::unique_ptr<Task> make_plugin_task(const YAML::Node& section, const std::string& prefix);

}  // namespace eqd
