#include "extract_qd/core/config_yaml.hpp"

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
  const std::string value = string(key, fallback);
  std::string list;
  for (const char* a : allowed) {
    if (value == a) return value;
    list += std::string(list.empty() ? "" : ", ") + a;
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
  if (!node_.IsDefined() || !node_.IsMap()) return;
  for (const auto& entry : node_) {
    const std::string key = entry.first.as<std::string>();
    bool found = false;
    for (const char* k : known) found = found || key == k;
    if (!found) {
      std::string list;
      for (const char* k : known) list += std::string(list.empty() ? "" : ", ") + k;
      throw std::invalid_argument("unknown config key '" + path(key) + "' (known keys here: " + list + ")");
    }
  }
}

namespace {
PolicyGradientConfig read_policy_gradient(const ConfigReader& p) {
  p.reject_unknown({"proportion_ga", "inject_greedy_actor", "replay_buffer_size", "batch_size", "critic_hidden_layers",
                    "critic_learning_rate", "greedy_learning_rate", "policy_learning_rate", "discount",
                    "soft_tau_update", "policy_noise", "noise_clip", "policy_delay", "critic_training_steps",
                    "pg_training_steps", "reward_scaling", "threads"});
  PolicyGradientConfig c;
  c.proportion_ga = p.real_in("proportion_ga", c.proportion_ga, 0.0, 1.0);
  c.inject_greedy_actor = p.boolean("inject_greedy_actor", c.inject_greedy_actor);
  c.batch_size = p.count("batch_size", c.batch_size, 1);
  c.replay_buffer_size = p.count("replay_buffer_size", c.replay_buffer_size, 1);
  if (c.replay_buffer_size < c.batch_size)
    throw std::invalid_argument("config key '" + p.path("replay_buffer_size") + "' (" +
                                std::to_string(c.replay_buffer_size) + ") must be at least batch_size (" +
                                std::to_string(c.batch_size) + ")");
  c.critic_hidden_layers = p.integers("critic_hidden_layers", c.critic_hidden_layers, 1);
  c.critic_learning_rate = p.real_in("critic_learning_rate", c.critic_learning_rate, 1e-12, 10.0);
  c.greedy_learning_rate = p.real_in("greedy_learning_rate", c.greedy_learning_rate, 1e-12, 10.0);
  c.policy_learning_rate = p.real_in("policy_learning_rate", c.policy_learning_rate, 1e-12, 10.0);
  c.discount = p.real_in("discount", c.discount, 0.0, 1.0);
  c.soft_tau_update = p.real_in("soft_tau_update", c.soft_tau_update, 0.0, 1.0);
  c.policy_noise = p.real_in("policy_noise", c.policy_noise, 0.0, 1e3);
  c.noise_clip = p.real_in("noise_clip", c.noise_clip, 0.0, 1e3);
  c.policy_delay = p.count("policy_delay", c.policy_delay, 1);
  c.critic_training_steps = p.count("critic_training_steps", c.critic_training_steps, 0);
  c.pg_training_steps = p.count("pg_training_steps", c.pg_training_steps, 0);
  c.reward_scaling = p.real_in("reward_scaling", c.reward_scaling, 0.0, 1e9);
  c.threads = p.count("threads", c.threads, 1);
  return c;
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
  const std::initializer_list<const char*> orderings = {"fitness",  "reproducibility", "weighted",    "low_spread",
                                                        "delta",    "seniority",       "pareto_rank", "pareto_front",
                                                        "adaptive", "sample_gated"};
  if (r.has("depth_ordering") && node["depth_ordering"].IsMap()) {
    const ConfigReader o = r.child("depth_ordering");
    c.depth_ordering = o.choice("type", c.depth_ordering, orderings);
    if (c.depth_ordering == "weighted") {
      o.reject_unknown({"type", "fitness_weight", "reproducibility_weight"});
    } else if (c.depth_ordering == "delta") {
      o.reject_unknown({"type", "delta_fitness", "delta_reproducibility"});
    } else if (c.depth_ordering == "seniority") {
      o.reject_unknown({"type", "replacement"});
    } else if (c.depth_ordering == "sample_gated") {
      o.reject_unknown({"type", "gate", "descriptor_noise_only"});
    } else {
      o.reject_unknown({"type"});
    }
    c.ordering.fitness_weight = o.real("fitness_weight", c.ordering.fitness_weight);
    c.ordering.reproducibility_weight = o.real("reproducibility_weight", c.ordering.reproducibility_weight);
    c.ordering.delta_fitness = o.real_in("delta_fitness", c.ordering.delta_fitness, 0.0, 1e12);
    c.ordering.delta_reproducibility = o.real_in("delta_reproducibility", c.ordering.delta_reproducibility, 0.0, 1e12);
    c.ordering.seniority_replacement = o.choice("replacement", c.ordering.seniority_replacement, {"oldest", "random"});
    c.ordering.gate = o.count("gate", c.ordering.gate, 1);
    c.ordering.gate_descriptor_noise_only = o.boolean("descriptor_noise_only", c.ordering.gate_descriptor_noise_only);
  } else {
    c.depth_ordering = r.choice("depth_ordering", c.depth_ordering, orderings);
  }
  c.selection = r.choice("selection", c.selection, {"uniform", "fitness_proportional", "edge", "crowding"});
  c.fitness_estimator = r.choice("fitness_estimator", "mean", {"median", "mean"}) == "mean" ? FitnessEstimator::kMean
                                                                                            : FitnessEstimator::kMedian;
  c.sample_buffer_size = r.count("sample_buffer_size", c.sample_buffer_size, 1);

  const ConfigReader v = r.child("variation");
  c.variation.type = v.choice("type", c.variation.type, {"gaussian", "iso_line_dd", "polynomial", "aria_nes", "pga"});
  if (c.variation.type == "gaussian") {
    v.reject_unknown({"type", "sigma"});
  } else if (c.variation.type == "polynomial") {
    v.reject_unknown({"type", "eta", "proportion"});
  } else if (c.variation.type == "aria_nes") {
    v.reject_unknown({"type", "perturbation", "learning_rate"});
  } else if (c.variation.type == "pga") {
    v.reject_unknown({"type", "sigma_iso", "sigma_line", "policy_gradient"});
    c.variation.policy_gradient = read_policy_gradient(v.child("policy_gradient"));
  } else {
    v.reject_unknown({"type", "sigma_iso", "sigma_line"});
  }
  c.variation.sigma = v.real_in("sigma", c.variation.sigma, 0.0, 1e9);
  c.variation.sigma_iso = v.real_in("sigma_iso", c.variation.sigma_iso, 0.0, 1e9);
  c.variation.sigma_line = v.real_in("sigma_line", c.variation.sigma_line, 0.0, 1e9);
  c.variation.eta = v.real_in("eta", c.variation.eta, 0.0, 1e9);
  c.variation.proportion = v.real_in("proportion", c.variation.proportion, 0.0, 1.0);
  c.variation.perturbation = v.real_in("perturbation", c.variation.perturbation, 1e-12, 1e9);
  c.variation.learning_rate = v.real_in("learning_rate", c.variation.learning_rate, 1e-12, 1e9);

  const ConfigReader e = r.child("extraction");
  c.extraction.type =
      e.choice("type", c.extraction.type,
               {"none", "random_exponential", "whole_container", "adaptive", "adaptive_sequential", "uncertainty"});
  if (c.extraction.type == "random_exponential") {
    e.reject_unknown({"type", "proportion", "max_extracts"});
  } else if (c.extraction.type == "uncertainty") {
    e.reject_unknown({"type", "proportion", "max_extracts", "floor_weight"});
    c.extraction.floor_weight = e.real_in("floor_weight", c.extraction.floor_weight, 1e-9, 1e9);
  } else if (c.extraction.type == "adaptive") {
    e.reject_unknown({"type", "max_extracts"});
  } else if (c.extraction.type == "adaptive_sequential") {
    e.reject_unknown({"type", "emptied_slots_count_as_full", "resample_full_elites"});
    c.extraction.emptied_slots_count_as_full =
        e.boolean("emptied_slots_count_as_full", c.extraction.emptied_slots_count_as_full);
    c.extraction.resample_full_elites = e.boolean("resample_full_elites", c.extraction.resample_full_elites);
  } else {
    e.reject_unknown({"type"});
  }
  c.extraction.proportion = e.real_in("proportion", c.extraction.proportion, 0.0, 1.0);
  c.extraction.max_extracts = e.count("max_extracts", c.extraction.max_extracts, 0);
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
