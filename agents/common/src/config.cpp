#include "pendulum/agents/config.hpp"

#include <fcntl.h>
#include <unistd.h>

#include <cerrno>
#include <cmath>
#include <cstring>
#include <fstream>
#include <sstream>

namespace pendulum::agents {
namespace {

std::vector<std::string> split_dots(const std::string& s) {
  std::vector<std::string> parts;
  std::stringstream in(s);
  for (std::string part; std::getline(in, part, '.');) parts.push_back(part);
  return parts;
}

}  // namespace

YAML::Node load_config(const std::filesystem::path& file, const std::vector<std::string>& overrides) {
  YAML::Node root;
  try {
    root = YAML::LoadFile(file.string());
  } catch (const YAML::BadFile&) {
    throw ConfigError(file.string() + ": cannot read the configuration file");
  } catch (const YAML::Exception& e) {
    throw ConfigError(file.string() + ": " + e.what());
  }
  if (!root.IsMap()) throw ConfigError(file.string() + ": the top level must be a mapping");
  for (const auto& o : overrides) {
    const auto eq = o.find('=');
    if (eq == std::string::npos || eq == 0)
      throw ConfigError("override '" + o + "': expected key.path=value");
    const auto parts = split_dots(o.substr(0, eq));
    YAML::Node value;
    try {
      value = YAML::Load(o.substr(eq + 1));
    } catch (const YAML::Exception& e) {
      throw ConfigError("override '" + o + "': " + e.what());
    }
    // yaml-cpp nodes are handles: walk with fresh handles so that we never rebind a parent.
    std::vector<YAML::Node> chain{root};
    for (size_t i = 0; i + 1 < parts.size(); ++i) {
      YAML::Node next = chain.back()[parts[i]];
      if (!next.IsDefined() || next.IsNull()) {
        chain.back()[parts[i]] = YAML::Node(YAML::NodeType::Map);
        next = chain.back()[parts[i]];
      }
      if (!next.IsMap())
        throw ConfigError("override '" + o + "': '" + parts[i] + "' is not a section");
      chain.push_back(next);
    }
    chain.back()[parts.back()] = value;
  }
  return root;
}

ConfigMap::ConfigMap(YAML::Node node, std::string source, std::string path)
    : node_(node), source_(std::move(source)), path_(std::move(path)),
      read_(std::make_shared<std::set<std::string>>()) {
  if (node_ && !node_.IsNull() && !node_.IsMap())
    throw ConfigError(source_ + ": '" + (path_.empty() ? "<top>" : path_) + "' must be a mapping");
}

std::string ConfigMap::key_path(const std::string& key) const {
  return path_.empty() ? key : path_ + "." + key;
}

void ConfigMap::fail(const std::string& key, const std::string& message) const {
  throw ConfigError(source_ + ": key '" + key_path(key) + "' " + message);
}

YAML::Node ConfigMap::lookup(const std::string& key) {
  read_->insert(key);
  if (!node_ || node_.IsNull()) return YAML::Node(YAML::NodeType::Undefined);
  YAML::Node n = node_[key];
  return n.IsDefined() && !n.IsNull() ? n : YAML::Node(YAML::NodeType::Undefined);
}

ConfigMap ConfigMap::child(const std::string& key) {
  YAML::Node n = lookup(key);
  return ConfigMap(n ? n : YAML::Node(YAML::NodeType::Map), source_, key_path(key));
}

void ConfigMap::finish() const {
  if (!node_ || !node_.IsMap()) return;
  std::string unknown;
  for (const auto& kv : node_) {
    const auto k = kv.first.as<std::string>();
    if (!read_->count(k)) unknown += (unknown.empty() ? "'" : ", '") + key_path(k) + "'";
  }
  if (!unknown.empty()) throw ConfigError(source_ + ": unknown key(s) " + unknown);
}

sim::Parameters read_parameters(ConfigMap section) {
  sim::Parameters p;
  if (section.has("kind")) {
    try {
      p = section.get<std::string>("kind", "full") == "basic" ? sim::basic_model_parameters()
                                                              : sim::Parameters{};
      p.model = sim::parse_model_kind(section.get<std::string>("kind", "full"));
    } catch (const std::invalid_argument& e) {
      section.fail("kind", e.what());
    }
  }
  for (const auto& name : sim::parameter_names())
    sim::set_parameter(p, name, section.get<double>(name, sim::get_parameter(p, name)));
  section.finish();
  try {
    sim::validate(p);
  } catch (const std::invalid_argument& e) {
    throw ConfigError(std::string(e.what()) + " (in section '" + section.key_path("") + "')");
  }
  return p;
}

sim::TaskConfig read_task(ConfigMap section) {
  sim::TaskConfig t;
  t.episode_steps = section.get<int>("episode_steps", t.episode_steps);
  t.x_max = section.get<double>("x_max", t.x_max);
  t.x0 = section.get<double>("x0", t.x0);
  t.out_of_track_penalty = section.get<double>("out_of_track_penalty", t.out_of_track_penalty);
  if (section.has("thetadot_limit")) {
    const auto s = section.get<std::string>("thetadot_limit", "");
    t.thetadot_limit = (s == "off" || s == "none") ? INFINITY : section.get<double>("thetadot_limit", 0);
  }
  try {
    t.reset_mode = sim::parse_reset_mode(section.get<std::string>("reset_mode", "experimental"));
  } catch (const std::invalid_argument& e) {
    section.fail("reset_mode", e.what());
  }
  if (section.has("start_state")) {
    const auto v = section.get<std::vector<double>>("start_state", {});
    if (v.size() != 4) section.fail("start_state", "must be [x, xdot, theta, thetadot]");
    t.start_state = {v[0], v[1], v[2], v[3]};
  }
  t.measurement_noise_sigma_theta =
      section.get<double>("measurement_noise_sigma_theta", t.measurement_noise_sigma_theta);
  section.finish();
  try {
    sim::validate(t);
  } catch (const std::invalid_argument& e) {
    throw ConfigError(std::string(e.what()) + " (in section '" + section.key_path("") + "')");
  }
  return t;
}

void write_file_atomically(const std::filesystem::path& path, const std::string& text) {
  const auto tmp = path.string() + ".tmp";
  const int fd = ::open(tmp.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
  if (fd < 0) throw std::runtime_error(tmp + ": " + std::strerror(errno));
  size_t done = 0;
  while (done < text.size()) {
    const ssize_t n = ::write(fd, text.data() + done, text.size() - done);
    if (n < 0) {
      if (errno == EINTR) continue;
      const int err = errno;
      ::close(fd);
      ::unlink(tmp.c_str());
      throw std::runtime_error(tmp + ": " + std::strerror(err));
    }
    done += size_t(n);
  }
  if (::fsync(fd) != 0 || ::close(fd) != 0) {
    const int err = errno;
    ::unlink(tmp.c_str());
    throw std::runtime_error(tmp + ": " + std::strerror(err));
  }
  if (::rename(tmp.c_str(), path.c_str()) != 0)
    throw std::runtime_error(path.string() + ": " + std::strerror(errno));
}

}  // namespace pendulum::agents
