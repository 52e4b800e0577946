// Loading task plugins with class_loader (include/extract_qd/tasks/plugin.hpp).
#include <class_loader/class_loader.hpp>

#include <cstdlib>
#include <filesystem>
#include <map>
#include <mutex>
#include <sstream>
#include <stdexcept>

#include "extract_qd/core/config_yaml.hpp"
#include "extract_qd/tasks/plugin.hpp"

namespace eqd {

namespace {

std::vector<std::string> split_path(const char* variable) {
  std::vector<std::string> out;
  const char* value = std::getenv(variable);
  if (!value) return out;
  std::stringstream ss(value);
  for (std::string dir; std::getline(ss, dir, ':');)
    if (!dir.empty()) out.push_back(dir);
  return out;
}

// Loaded libraries and their plugins live until the process ends: every task, worker and result
// a plugin made runs its code, so unloading it earlier would leave them dangling.
struct LoadedPlugin {
  std::unique_ptr<class_loader::ClassLoader> loader;
  std::vector<std::pair<std::string, class_loader::ClassLoader::UniquePtr<TaskPlugin>>>
      plugins;  // class name, instance
};

std::mutex& plugins_mutex() {
  static std::mutex m;
  return m;
}

std::map<std::string, LoadedPlugin>& loaded() {
  // Never destroyed: at exit, class_loader's own registries may be gone before a static map here
  // would release its plugins (a crash in ClassLoader::onPluginDeletion); the OS unloads them.
  static auto* libraries = new std::map<std::string, LoadedPlugin>;
  return *libraries;
}

LoadedPlugin& load(const std::string& path, const std::string& key) {
  auto& libraries = loaded();
  const auto found = libraries.find(path);
  if (found != libraries.end()) return found->second;
  LoadedPlugin lib;
  try {
    lib.loader = std::make_unique<class_loader::ClassLoader>(path);
    for (const std::string& name : lib.loader->getAvailableClasses<TaskPlugin>())
      lib.plugins.emplace_back(name, lib.loader->createUniqueInstance<TaskPlugin>(name));
  } catch (const class_loader::ClassLoaderException& e) {
    throw std::invalid_argument("config key '" + key + "': cannot load the task plugin " + path + ": " + e.what());
  }
  if (lib.plugins.empty())
    throw std::invalid_argument(
        "config key '" + key + "': " + path +
        " registers no eqd::TaskPlugin (CLASS_LOADER_REGISTER_CLASS(YourPlugin, eqd::TaskPlugin))");
  return libraries.emplace(path, std::move(lib)).first->second;
}

}  // namespace

std::string find_task_plugin(const std::string& name, const std::string& prefix) {
  const std::string key = prefix + ".plugin";
  if (name.empty()) throw std::invalid_argument("config key '" + key + "' must name a task plugin library");
  if (name.find('/') != std::string::npos) {
    if (!std::filesystem::exists(name)) throw std::invalid_argument("config key '" + key + "': no file " + name);
    return name;
  }
  const std::string file = class_loader::systemLibraryFormat(name);  // lib<name>.so
  std::vector<std::string> dirs = split_path("EXTRACT_QD_PLUGIN_PATH");
  for (const std::string& d : split_path("LD_LIBRARY_PATH")) dirs.push_back(d);
  std::string tried;
  for (const std::string& d : dirs) {
    const std::filesystem::path candidate = std::filesystem::path(d) / file;
    if (std::filesystem::exists(candidate)) return candidate.string();
    tried += (tried.empty() ? "" : ", ") + d;
  }
  throw std::invalid_argument("config key '" + key + "': no " + file +
                              " in $EXTRACT_QD_PLUGIN_PATH or $LD_LIBRARY_PATH (" +
                              (tried.empty() ? std::string("both empty") : "looked in " + tried) +
                              "); build the plugin's package and source its workspace's setup.bash");
}

std::unique_ptr<Task> make_plugin_task(const YAML::Node& section, const std::string& prefix) {
  const ConfigReader r(section, prefix);
  if (!r.has("name")) throw std::invalid_argument("config key '" + r.path("name") + "' is required");
  const std::string name = r.string("name", "");
  const std::string path = find_task_plugin(r.string("plugin", ""), prefix);
  std::lock_guard<std::mutex> lock(plugins_mutex());
  LoadedPlugin& lib = load(path, r.path("plugin"));
  YAML::Node own = YAML::Clone(section);  // the plugin sees its own keys only
  own.remove("plugin");
  std::string known;
  for (const auto& [class_name, plugin] : lib.plugins) {
    for (const std::string& n : plugin->task_names()) {
      if (n == name) return plugin->make_task(own, prefix);
      known += (known.empty() ? "" : ", ") + n;
    }
  }
  throw std::invalid_argument("config key '" + r.path("name") + "': task plugin " + path + " has no task '" + name +
                              "' (it has: " + known + ")");
}

}  // namespace eqd
