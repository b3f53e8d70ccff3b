#include "pendulum/base/config.hpp"

#include <algorithm>
#include <map>
#include <mutex>
#include <sstream>

namespace pendulum::base {
namespace {

// (file, dotted key) -> where the value came from, for every override applied by load_config.
std::mutex g_origins_mutex;
std::map<std::pair<std::string, std::string>, std::string> g_origins;

}  // namespace

std::string override_origin(const std::string& file, const std::string& path) {
  std::lock_guard lock(g_origins_mutex);
  const auto it = g_origins.find({file, path});
  if (it != g_origins.end()) return it->second;
  // A key inside a value an override set ("--set 'eval.selection={factor: [1]}'") comes from it.
  for (std::string parent = path; parent.rfind('.') != std::string::npos;) {
    parent.resize(parent.rfind('.'));
    const auto p = g_origins.find({file, parent});
    if (p != g_origins.end()) return p->second;
  }
  // An override that made a whole section ("--set nosuch.key=1") is the origin of that section.
  for (auto i = g_origins.lower_bound({file, path + "."});
       i != g_origins.end() && i->first.first == file && i->first.second.rfind(path + ".", 0) == 0; ++i)
    return i->second;
  return "";
}

YAML::Node load_config(const std::filesystem::path& path, const std::vector<std::string>& overrides,
                       const std::vector<std::string>& origins) {
  const std::string file = path.string();
  YAML::Node root;
  try {
    root = YAML::LoadFile(file);
  } catch (const YAML::BadFile&) {
    throw ConfigError(file + ": cannot read the configuration file");
  } catch (const YAML::Exception& e) {
    throw ConfigError(file + ": " + e.what());
  }
  if (!root.IsMap()) throw ConfigError(file + ": the top level must be a mapping");
  for (std::size_t k = 0; k < overrides.size(); ++k) {
    const std::string& o = overrides[k];
    const std::string origin = k < origins.size() ? origins[k] : "--set " + o;
    const auto eq = o.find('=');
    if (eq == std::string::npos || eq == 0)
      throw ConfigError(origin + ": expected key.path=value");
    std::vector<std::string> parts;
    std::stringstream in(o.substr(0, eq));
    for (std::string part; std::getline(in, part, '.');) parts.push_back(part);
    YAML::Node value;
    try {
      value = YAML::Load(o.substr(eq + 1));
    } catch (const YAML::Exception& e) {
      throw ConfigError(origin + ": " + e.what());
    }
    {
      std::lock_guard lock(g_origins_mutex);
      g_origins[{file, o.substr(0, eq)}] = origin;
    }
    // yaml-cpp nodes are handles: walk with fresh handles so that no parent is rebound.
    std::vector<YAML::Node> chain{root};
    for (size_t i = 0; i + 1 < parts.size(); ++i) {
      YAML::Node next = chain.back()[parts[i]];
      if (!next.IsDefined() || next.IsNull()) {
        chain.back()[parts[i]] = YAML::Node(YAML::NodeType::Map);
        next = chain.back()[parts[i]];
      }
      if (!next.IsMap())
        throw ConfigError(origin + ": '" + parts[i] + "' is not a section");
      chain.push_back(next);
    }
    chain.back()[parts.back()] = value;
  }
  return root;
}

ConfigSection::ConfigSection(YAML::Node node, std::string file, std::string path)
    : node_(node), file_(std::move(file)), path_(std::move(path)),
      read_(std::make_shared<std::set<std::string>>()) {
  if (node_.IsDefined() && !node_.IsNull() && !node_.IsMap())
    throw ConfigError(file_ + ": '" + (path_.empty() ? "<top>" : path_) + "' must be a mapping");
}

std::string ConfigSection::key_path(const std::string& key) const {
  return path_.empty() ? key : path_ + "." + key;
}

void ConfigSection::fail(const std::string& key, const std::string& message) const {
  const std::string origin = override_origin(file_, key_path(key));
  if (!origin.empty())
    throw ConfigError(origin + " (command line): key '" + key_path(key) + "' " + message);
  throw ConfigError(file_ + ": key '" + key_path(key) + "' " + message);
}

bool ConfigSection::has(const std::string& key) const {
  if (!node_.IsDefined() || !node_.IsMap()) return false;
  const YAML::Node& map = node_;
  const YAML::Node n = map[key];
  return n.IsDefined() && !n.IsNull();
}

YAML::Node ConfigSection::lookup(const std::string& key) {
  read_->insert(key);
  if (!node_.IsDefined() || !node_.IsMap()) return YAML::Node(YAML::NodeType::Undefined);
  const YAML::Node& map = node_;  // const: looking up must not insert the key
  YAML::Node n = map[key];
  return n.IsDefined() && !n.IsNull() ? n : YAML::Node(YAML::NodeType::Undefined);
}

YAML::Node ConfigSection::raw(const std::string& key) { return lookup(key); }

ConfigSection ConfigSection::child(const std::string& key) {
  YAML::Node n = lookup(key);
  return ConfigSection(n.IsDefined() ? n : YAML::Node(YAML::NodeType::Map), file_, key_path(key));
}

void ConfigSection::finish() const {
  if (!node_.IsDefined() || !node_.IsMap()) return;
  const std::vector<std::string> known(read_->begin(), read_->end());
  std::string from_file, from_command_line;
  for (const auto& kv : node_) {
    const auto k = kv.first.as<std::string>();
    if (read_->count(k)) continue;
    const std::string suggestion = nearest(k, known);
    const std::string hint = suggestion.empty() ? "" : " (did you mean '" + key_path(suggestion) + "'?)";
    const std::string origin = override_origin(file_, key_path(k));
    if (!origin.empty())
      from_command_line +=
          (from_command_line.empty() ? "" : "; ") + origin + " (command line): unknown key '" + key_path(k) + "'" + hint;
    else
      from_file += (from_file.empty() ? "'" : ", '") + key_path(k) + "'" + hint;
  }
  if (!from_command_line.empty()) throw ConfigError(from_command_line);
  if (!from_file.empty()) throw ConfigError(file_ + ": unknown key(s) " + from_file);
}

}  // namespace pendulum::base
