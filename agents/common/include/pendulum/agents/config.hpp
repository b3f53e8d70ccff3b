#pragma once
// Strict YAML configuration: every error names the file and the key; unknown keys are refused.
#include <yaml-cpp/yaml.h>

#include <filesystem>
#include <memory>
#include <set>
#include <stdexcept>
#include <string>
#include <vector>

#include "pendulum/sim/parameters.hpp"
#include "pendulum/sim/task.hpp"

namespace pendulum::agents {

class ConfigError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// Loads `file` and applies overrides "a.b.c=value" (value parsed as YAML). Overrides may only
// replace keys the schema knows; that is checked when the sections are read.
YAML::Node load_config(const std::filesystem::path& file,
                       const std::vector<std::string>& overrides = {});

// A view of one mapping that records which keys were read; finish() refuses the rest.
class ConfigMap {
 public:
  ConfigMap(YAML::Node node, std::string source, std::string path = "");

  template <class T>
  T get(const std::string& key, const T& default_value) {
    YAML::Node n = lookup(key);
    if (!n) return default_value;
    return convert<T>(n, key);
  }
  template <class T>
  T require(const std::string& key) {
    YAML::Node n = lookup(key);
    if (!n) fail(key, "is required");
    return convert<T>(n, key);
  }
  bool has(const std::string& key) const { return bool(node_[key]); }
  ConfigMap child(const std::string& key);  // a missing section reads as empty
  void finish() const;                      // throws for every key not read
  [[noreturn]] void fail(const std::string& key, const std::string& message) const;
  std::string key_path(const std::string& key) const;

 private:
  YAML::Node lookup(const std::string& key);
  template <class T>
  T convert(const YAML::Node& n, const std::string& key) {
    try {
      return n.as<T>();
    } catch (const YAML::Exception&) {
      fail(key, "has a value of the wrong type: '" + YAML::Dump(n) + "'");
    }
  }
  YAML::Node node_;
  std::string source_;
  std::string path_;
  std::shared_ptr<std::set<std::string>> read_;
};

// Section "model:" (paper.md §1 names: dt, M_cart, ..., U, plus `kind: full|basic`), validated.
sim::Parameters read_parameters(ConfigMap section);
// Section "task:" (episode_steps, x_max, x0, out_of_track_penalty, thetadot_limit, reset_mode,
// start_state: [x, xdot, theta, thetadot], measurement_noise_sigma_theta), validated.
sim::TaskConfig read_task(ConfigMap section);

// Writes `text` to `path` atomically (temporary file in the same folder, fsync, rename).
void write_file_atomically(const std::filesystem::path& path, const std::string& text);

}  // namespace pendulum::agents
