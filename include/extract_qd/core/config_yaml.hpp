#pragma once
// Reading validated configuration from YAML. Every error names the offending key.
#include <yaml-cpp/yaml.h>

#include <cstdint>
#include <initializer_list>
#include <string>
#include <vector>

#include "extract_qd/core/config.hpp"

namespace eqd {

YAML::Node load_yaml_file(const std::string& path);

// Overlays `overlay` onto `base` (maps merged recursively, other values replaced).
void merge_yaml(YAML::Node base, const YAML::Node& overlay);

// Deterministic text of a YAML tree with map keys sorted, for fingerprints and logs.
std::string canonical_yaml(const YAML::Node& node);

// Applies "a.b.c=value" (value parsed as YAML, so 3 is a number and [1,2] a list).
void apply_override(YAML::Node root, const std::string& assignment);

// Typed access to one YAML map, reporting errors as `prefix.key`.
class ConfigReader {
 public:
  ConfigReader(YAML::Node node, std::string prefix);

  bool has(const std::string& key) const;
  std::string string(const std::string& key, const std::string& fallback) const;
  std::string choice(const std::string& key, const std::string& fallback,
                     std::initializer_list<const char*> allowed) const;
  std::string choice(const std::string& key, const std::string& fallback,
                     const std::vector<std::string>& allowed) const;
  double real(const std::string& key, double fallback) const;
  double real_in(const std::string& key, double fallback, double lo, double hi) const;
  std::uint64_t count(const std::string& key, std::uint64_t fallback, std::uint64_t minimum = 0) const;
  bool boolean(const std::string& key, bool fallback) const;
  // A list of integers, each at least `minimum` (e.g. layer sizes); an empty list is allowed.
  std::vector<int> integers(const std::string& key, const std::vector<int>& fallback, int minimum) const;
  ConfigReader child(const std::string& key) const;  // empty map when absent

  // Throws std::invalid_argument naming the first key not in `known`.
  void reject_unknown(std::initializer_list<const char*> known) const;
  void reject_unknown(const std::vector<std::string>& known) const;
  std::string path(const std::string& key) const;

 private:
  YAML::Node node_;
  std::string prefix_;
};

// The pga variation's `policy_gradient` map.
PolicyGradientConfig read_policy_gradient_config(const ConfigReader& reader);

AlgorithmConfig algorithm_config_from_yaml(const YAML::Node& node, const std::string& prefix = "algorithm");
RunConfig run_config_from_yaml(const YAML::Node& node, const std::string& prefix = "run");

}  // namespace eqd
