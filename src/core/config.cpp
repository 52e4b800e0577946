#include "extract_qd/core/config_yaml.hpp"

#include "extract_qd/core/module_registry.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <sstream>
#include <stdexcept>

namespace eqd {

YAML::Node load_yaml_file(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw std::invalid_argument("cannot open configuration file '" + path + "'");
  try {
    YAML::Node node = YAML::LoadFile(path);
    if (node.IsNull()) return YAML::Node(YAML::NodeType::Map);
    if (!node.IsMap()) throw std::invalid_argument("configuration file '" + path + "' must hold a YAML map");
    return node;
  } catch (const YAML::Exception& e) {
    throw std::invalid_argument("malformed YAML in '" + path + "': " + e.what());
  }
}

void merge_yaml(YAML::Node base, const YAML::Node& overlay) {
  if (!overlay || overlay.IsNull()) return;
  if (!overlay.IsMap()) throw std::invalid_argument("configuration overlay must be a YAML map");
  for (const auto& entry : overlay) {
    const std::string key = entry.first.as<std::string>();
    if (entry.second.IsMap() && base[key] && base[key].IsMap()) {
      merge_yaml(base[key], entry.second);
    } else {
      base[key] = YAML::Clone(entry.second);
    }
  }
}

namespace {
void canonical_into(const YAML::Node& node, const std::string& indent, std::string& out) {
  if (node.IsMap()) {
    // Sort the keys, never the Nodes: assigning a yaml-cpp Node writes through to the tree.
    std::vector<std::string> keys;
    for (const auto& e : node) keys.push_back(e.first.as<std::string>());
    std::sort(keys.begin(), keys.end());
    for (const std::string& key : keys) {
      const YAML::Node value = node[key];
      out += indent + key + ":";
      if (value.IsMap()) {
        out += "\n";
        canonical_into(value, indent + "  ", out);
      } else {
        out += " ";
        canonical_into(value, indent, out);
      }
    }
  } else if (node.IsSequence()) {
    out += "[";
    for (std::size_t i = 0; i < node.size(); ++i) {
      if (i) out += ", ";
      std::string item;
      canonical_into(node[i], "", item);
      if (!item.empty() && item.back() == '\n') item.pop_back();
      out += item;
    }
    out += "]\n";
  } else if (node.IsScalar()) {
    // Numbers in one canonical spelling, so 0.5 from a file and 0.50 from rosparam agree.
    const std::string text = node.as<std::string>();
    char* end = nullptr;
    const double value = std::strtod(text.c_str(), &end);
    if (!text.empty() && end && *end == '\0') {
      char buffer[40];
      std::snprintf(buffer, sizeof(buffer), "%.17g", value);
      out += std::string(buffer) + "\n";
    } else {
      out += text + "\n";
    }
  } else {
    out += "~\n";
  }
}
}  // namespace

std::string canonical_yaml(const YAML::Node& node) {
  std::string out;
  canonical_into(node, "", out);
  return out;
}

void apply_override(YAML::Node root, const std::string& assignment) {
  const auto eq = assignment.find('=');
  if (eq == std::string::npos || eq == 0)
    throw std::invalid_argument("--set expects KEY=VALUE (for example algorithm.depth=4), got '" + assignment + "'");
  const std::string key = assignment.substr(0, eq);
  const std::string value = assignment.substr(eq + 1);
  if (value.empty()) throw std::invalid_argument("--set " + key + ": empty value (write " + key + "=VALUE)");
  YAML::Node parsed;
  try {
    parsed = YAML::Load(value);
  } catch (const YAML::Exception& e) {
    throw std::invalid_argument("--set " + key + ": value '" + value + "' is not valid YAML");
  }
  std::vector<std::string> parts;
  std::stringstream ss(key);
  for (std::string part; std::getline(ss, part, '.');) {
    if (part.empty()) throw std::invalid_argument("--set: malformed key '" + key + "'");
    parts.push_back(part);
  }
  // Walk down with fresh handles: reassigning a yaml-cpp Node would rebind, not descend.
  std::vector<YAML::Node> chain{root};
  for (std::size_t i = 0; i + 1 < parts.size(); ++i) {
    YAML::Node next = chain.back()[parts[i]];
    if (next.IsDefined() && !next.IsNull() && !next.IsMap())
      throw std::invalid_argument("--set " + key + ": '" + parts[i] + "' is not a section");
    if (!next.IsDefined() || next.IsNull()) chain.back()[parts[i]] = YAML::Node(YAML::NodeType::Map);
    chain.push_back(chain.back()[parts[i]]);
  }
  chain.back()[parts.back()] = parsed;
}

ConfigReader::ConfigReader(YAML::Node node, std::string prefix) : node_(std::move(node)), prefix_(std::move(prefix)) {
  if (node_.IsDefined() && !node_.IsNull() && !node_.IsMap())
    throw std::invalid_argument("config key '" + prefix_ + "' must be a map of keys");
}

std::string ConfigReader::path(const std::string& key) const { return prefix_.empty() ? key : prefix_ + "." + key; }

bool ConfigReader::has(const std::string& key) const {
  return node_.IsDefined() && node_.IsMap() && node_[key].IsDefined() && !node_[key].IsNull();
}

std::string ConfigReader::string(const std::string& key, const std::string& fallback) const {
  if (!has(key)) return fallback;
  const YAML::Node v = node_[key];
  if (!v.IsScalar()) throw std::invalid_argument("config key '" + path(key) + "' must be a string");
  return v.as<std::string>();
}

std::string ConfigReader::choice(const std::string& key, const std::string& fallback,
                                 std::initializer_list<const char*> allowed) const {
  return choice(key, fallback, std::vector<std::string>(allowed.begin(), allowed.end()));
}

std::string ConfigReader::choice(const std::string& key, const std::string& fallback,
                                 const std::vector<std::string>& allowed) const {
  const std::string value = string(key, fallback);
  std::string list;
  for (const std::string& a : allowed) {
    if (value == a) return value;
    list += (list.empty() ? "" : ", ") + a;
  }
  throw std::invalid_argument("config key '" + path(key) + "': unknown value '" + value + "' (choose one of: " + list +
                              ")");
}

double ConfigReader::real(const std::string& key, double fallback) const {
  if (!has(key)) return fallback;
  const YAML::Node v = node_[key];
  double out = 0.0;
  try {
    if (!v.IsScalar()) throw YAML::Exception(YAML::Mark(), "not a scalar");
    out = v.as<double>();
  } catch (const YAML::Exception&) {
    throw std::invalid_argument("config key '" + path(key) + "' must be a number, got '" +
                                (v.IsScalar() ? v.as<std::string>() : std::string("a non-scalar")) + "'");
  }
  if (!std::isfinite(out)) throw std::invalid_argument("config key '" + path(key) + "' must be finite");
  return out;
}

double ConfigReader::real_in(const std::string& key, double fallback, double lo, double hi) const {
  const double v = real(key, fallback);
  if (v < lo || v > hi) {
    std::ostringstream msg;
    msg << "config key '" << path(key) << "' must lie in [" << lo << ", " << hi << "], got " << v;
    throw std::invalid_argument(msg.str());
  }
  return v;
}

std::uint64_t ConfigReader::count(const std::string& key, std::uint64_t fallback, std::uint64_t minimum) const {
  std::uint64_t out = fallback;
  if (has(key)) {
    const YAML::Node v = node_[key];
    const std::string text = v.IsScalar() ? v.as<std::string>() : std::string("a non-scalar");
    bool ok = v.IsScalar() && !text.empty() && text.find_first_not_of("0123456789") == std::string::npos;
    if (ok) {
      try {
        out = std::stoull(text);
      } catch (const std::exception&) {
        ok = false;
      }
    }
    if (!ok)
      throw std::invalid_argument("config key '" + path(key) + "' must be a non-negative integer, got '" + text + "'");
  }
  if (out < minimum)
    throw std::invalid_argument("config key '" + path(key) + "' must be at least " + std::to_string(minimum) +
                                ", got " + std::to_string(out));
  return out;
}

bool ConfigReader::boolean(const std::string& key, bool fallback) const {
  if (!has(key)) return fallback;
  const YAML::Node v = node_[key];
  const std::string text = v.IsScalar() ? v.as<std::string>() : std::string("a non-scalar");
  if (text == "true") return true;
  if (text == "false") return false;
  throw std::invalid_argument("config key '" + path(key) + "' must be true or false, got '" + text + "'");
}

std::vector<int> ConfigReader::integers(const std::string& key, const std::vector<int>& fallback, int minimum) const {
  if (!has(key)) return fallback;
  const YAML::Node v = node_[key];
  if (!v.IsSequence()) throw std::invalid_argument("config key '" + path(key) + "' must be a list of integers");
  std::vector<int> out;
  for (std::size_t i = 0; i < v.size(); ++i) {
    const std::string text = v[i].IsScalar() ? v[i].as<std::string>() : std::string("a non-scalar");
    const bool digits = !text.empty() && text.find_first_not_of("0123456789") == std::string::npos && text.size() < 10;
    if (!digits || std::stoi(text) < minimum)
      throw std::invalid_argument("config key '" + path(key) + "' entry " + std::to_string(i) +
                                  " must be an integer >= " + std::to_string(minimum) + ", got '" + text + "'");
    out.push_back(std::stoi(text));
  }
  return out;
}

ConfigReader ConfigReader::child(const std::string& key) const {
  if (!has(key)) return ConfigReader(YAML::Node(YAML::NodeType::Map), path(key));
  return ConfigReader(node_[key], path(key));
}

void ConfigReader::reject_unknown(std::initializer_list<const char*> known) const {
  reject_unknown(std::vector<std::string>(known.begin(), known.end()));
}

void ConfigReader::reject_unknown(const std::vector<std::string>& known) const {
  if (!node_.IsDefined() || !node_.IsMap()) return;
  for (const auto& entry : node_) {
    const std::string key = entry.first.as<std::string>();
    if (std::find(known.begin(), known.end(), key) != known.end()) continue;
    std::string list;
    for (const std::string& k : known) list += (list.empty() ? "" : ", ") + k;
    throw std::invalid_argument("unknown config key '" + path(key) + "' (known keys here: " + list + ")");
  }
}

namespace {
// A module's map (or, for a depth ordering, its bare name): `type` chosen from the registry, its
// own keys checked and read by its registered reader.
template <class Module>
std::string read_module(const ConfigReader& map, const std::string& fallback, AlgorithmConfig& c) {
  const ModuleRegistry<Module>& registry = ModuleRegistry<Module>::instance();
  const std::string type = map.choice("type", fallback, registry.names());
  const ModuleSpec<Module>& spec = registry.find(type, map.path("type"));
  std::vector<std::string> known{"type"};
  known.insert(known.end(), spec.keys.begin(), spec.keys.end());
  map.reject_unknown(known);
  if (spec.read) spec.read(map, c);
  return type;
}
}  // namespace

AlgorithmConfig algorithm_config_from_yaml(const YAML::Node& node, const std::string& prefix) {
  ConfigReader r(node, prefix);
  r.reject_unknown({"name", "sampling_size", "samples", "depth", "depth_ordering", "selection", "variation",
                    "extraction", "fitness_estimator", "sample_buffer_size"});
  AlgorithmConfig c;
  c.name = r.string("name", c.name);
  c.sampling_size = r.count("sampling_size", c.sampling_size, 1);
  c.samples = r.count("samples", c.samples, 1);
  c.depth = r.count("depth", c.depth, 1);
  // depth_ordering: a name, or a map with `type` and that ordering's parameters.
  if (r.has("depth_ordering") && node["depth_ordering"].IsMap())
    c.depth_ordering = read_module<DepthOrdering>(r.child("depth_ordering"), c.depth_ordering, c);
  else
    c.depth_ordering = r.choice("depth_ordering", c.depth_ordering, ModuleRegistry<DepthOrdering>::instance().names());
  c.selection = r.choice("selection", c.selection, ModuleRegistry<Selection>::instance().names());
  c.fitness_estimator = r.choice("fitness_estimator", "mean", {"median", "mean"}) == "mean" ? FitnessEstimator::kMean
                                                                                            : FitnessEstimator::kMedian;
  c.sample_buffer_size = r.count("sample_buffer_size", c.sample_buffer_size, 1);
  c.variation.type = read_module<Variation>(r.child("variation"), c.variation.type, c);
  c.extraction.type = read_module<Extraction>(r.child("extraction"), c.extraction.type, c);
  return c;
}

RunConfig run_config_from_yaml(const YAML::Node& node, const std::string& prefix) {
  ConfigReader r(node, prefix);
  r.reject_unknown({"seed", "generations", "reevaluations", "threads", "output", "checkpoint_every", "resume_from"});
  RunConfig c;
  c.seed = r.count("seed", c.seed);
  c.generations = r.count("generations", c.generations, 1);
  c.reevaluations = r.count("reevaluations", c.reevaluations, 1);
  c.threads = r.count("threads", c.threads);
  c.output = r.string("output", c.output);
  c.checkpoint_every = r.count("checkpoint_every", c.checkpoint_every);
  c.resume_from = r.string("resume_from", c.resume_from);
  return c;
}

}  // namespace eqd
