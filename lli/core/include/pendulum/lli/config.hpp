#pragma once
// Strict YAML for pendulum-lli: base/'s reader (shared with the agents; lli/ never depends on
// agents/). Every error names the file and the key, and keys nobody read are refused. Backends
// (twin, rig) read their own section with the same class, so a typo anywhere in the file is
// reported the same way.
#include <string>
#include <vector>

#include "pendulum/base/config.hpp"

namespace pendulum::lli {

using ConfigError = base::ConfigError;
using ConfigSection = base::ConfigSection;

// Loads `file` and applies command-line overrides "a.b.c=value" (value parsed as YAML).
// origins[i] names where override i came from (default "--set <override>").
inline YAML::Node load_config_file(const std::string& file, const std::vector<std::string>& overrides = {},
                                   const std::vector<std::string>& origins = {}) {
  return base::load_config(file, overrides, origins);
}

}  // namespace pendulum::lli
