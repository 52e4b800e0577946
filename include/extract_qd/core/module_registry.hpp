#pragma once
// The one registry of an algorithm's modules: every selection, variation, extraction and depth
// ordering registers its name from its own source file, with the keys its YAML map accepts, how it
// reads them and how it is built. The YAML reader (config.cpp), the factories (make_selection, ...)
// and the budget (plan_budget, through Extraction::plan) look modules up here and never compare
// type names, so a new module touches only its own header, source and test (and, if it has new
// parameters, their fields in config.hpp).
#include <functional>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include "extract_qd/core/config.hpp"

namespace eqd {

class ConfigReader;
class DepthOrdering;
class Extraction;
class Selection;
class Variation;

template <class Module>
struct ModuleSpec {
  // Keys its YAML map may hold besides `type` (a selection has none).
  std::vector<std::string> keys;
  // Reads those keys into `config` (the reader is the module's map, so errors name its full key);
  // empty when the module has no parameters.
  std::function<void(const ConfigReader& reader, AlgorithmConfig& config)> read;
  std::function<std::shared_ptr<const Module>(const AlgorithmConfig& config)> make;
};

template <class Module>
class ModuleRegistry {
 public:
  static ModuleRegistry& instance();
  // Throws std::logic_error on a name registered twice (a programming error, caught by the tests).
  void add(const std::string& name, ModuleSpec<Module> spec);
  // Throws std::invalid_argument "config key '<key>': unknown value '<name>' (known: ...)".
  const ModuleSpec<Module>& find(const std::string& name, const std::string& key) const;
  std::vector<std::string> names() const;  // sorted

 private:
  std::map<std::string, ModuleSpec<Module>> specs_;
};

extern template class ModuleRegistry<Selection>;
extern template class ModuleRegistry<Variation>;
extern template class ModuleRegistry<Extraction>;
extern template class ModuleRegistry<DepthOrdering>;

// The spec of a module that has no parameters: no keys, no reader, a default-constructed Concrete.
template <class Module, class Concrete>
ModuleSpec<Module> without_keys() {
  return {{}, {}, [](const AlgorithmConfig&) { return std::make_shared<Concrete>(); }};
}

// A static object of this type in a module's source file registers it when the library loads.
template <class Module>
struct RegisterModule {
  RegisterModule(const std::string& name, ModuleSpec<Module> spec) {
    ModuleRegistry<Module>::instance().add(name, std::move(spec));
  }
};

}  // namespace eqd
