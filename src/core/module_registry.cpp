#include "extract_qd/core/module_registry.hpp"

#include <stdexcept>

#include "extract_qd/core/depth_ordering.hpp"
#include "extract_qd/core/extraction.hpp"
#include "extract_qd/core/selection.hpp"
#include "extract_qd/core/variation.hpp"

namespace eqd {

template <class Module>
ModuleRegistry<Module>& ModuleRegistry<Module>::instance() {
  static ModuleRegistry registry;  // built on first use, so registration order across files is free
  return registry;
}

template <class Module>
void ModuleRegistry<Module>::add(const std::string& name, ModuleSpec<Module> spec) {
  if (!spec.make) throw std::logic_error("module '" + name + "' registered without a factory");
  if (!specs_.emplace(name, std::move(spec)).second) throw std::logic_error("module '" + name + "' registered twice");
}

template <class Module>
const ModuleSpec<Module>& ModuleRegistry<Module>::find(const std::string& name, const std::string& key) const {
  const auto it = specs_.find(name);
  if (it != specs_.end()) return it->second;
  std::string known;
  for (const auto& entry : specs_) known += (known.empty() ? "" : ", ") + entry.first;
  throw std::invalid_argument("config key '" + key + "': unknown value '" + name + "' (known: " + known + ")");
}

template <class Module>
std::vector<std::string> ModuleRegistry<Module>::names() const {
  std::vector<std::string> out;
  for (const auto& entry : specs_) out.push_back(entry.first);
  return out;
}

template class ModuleRegistry<Selection>;
template class ModuleRegistry<Variation>;
template class ModuleRegistry<Extraction>;
template class ModuleRegistry<DepthOrdering>;

}  // namespace eqd
