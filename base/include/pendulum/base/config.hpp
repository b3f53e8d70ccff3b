#pragma once
// Strict YAML configuration, shared by pendulum-lli and the agents: every error names the file and
// the dotted key, and keys nobody read are refused, so a typo is an error instead of a default.
#include <yaml-cpp/yaml.h>

#include <filesystem>
#include <memory>
#include <set>
#include <stdexcept>
#include <string>
#include <vector>

#include "pendulum/base/cli.hpp"  // nearest()

namespace pendulum::base {

class ConfigError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// Loads `file` and applies overrides "a.b.c=value" (value parsed as YAML). Overrides may only
// replace keys the schema knows; that is checked when the sections are read (finish()). An error
// in an overridden key blames the override, named by origins[i] (default "--set a.b.c=value"),
// not the file.
YAML::Node load_config(const std::filesystem::path& file,
                       const std::vector<std::string>& overrides = {},
                       const std::vector<std::string>& origins = {});

// The command-line origin of key `path` of `file` if an override set it, else "".
std::string override_origin(const std::string& file, const std::string& path);

// One mapping of the file; records the keys read so that finish() can refuse the others. Copies
// share the record, so a section can be handed to a function that reads part of it.
class ConfigSection {
 public:
  ConfigSection(YAML::Node node, std::string file, std::string path = "");

  template <class T>
  T get(const std::string& key, const T& default_value) {
    YAML::Node n = lookup(key);
    return n.IsDefined() ? convert<T>(n, key) : default_value;
  }
  template <class T>
  T require(const std::string& key) {
    YAML::Node n = lookup(key);
    if (!n.IsDefined()) fail(key, "is required");
    return convert<T>(n, key);
  }
  bool has(const std::string& key) const;       // present and not null
  ConfigSection child(const std::string& key);  // a missing section reads as empty
  // Marks `key` read and returns it (undefined if absent or null): for sections handed on.
  YAML::Node raw(const std::string& key);
  void finish() const;                          // throws ConfigError naming every unread key
  [[noreturn]] void fail(const std::string& key, const std::string& message) const;
  std::string key_path(const std::string& key) const;
  const std::string& file() const { return file_; }
  const std::string& path() const { return path_; }

 private:
  // The value of `key`, or an undefined node when it is absent or null. (A default-constructed
  // YAML::Node counts as defined, so absence must be spelled NodeType::Undefined.)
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
  std::string file_;
  std::string path_;
  std::shared_ptr<std::set<std::string>> read_;
};

}  // namespace pendulum::base
