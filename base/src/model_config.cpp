#include "pendulum/base/model_config.hpp"

#include <cmath>

namespace pendulum::base {
namespace {

[[noreturn]] void invalid(const ConfigSection& s, const std::invalid_argument& e) {
  throw ConfigError(s.file() + ": " + e.what() + " (in section '" + s.path() + "')");
}

}  // namespace

sim::Parameters read_model(ConfigSection section) {
  sim::Parameters p;
  if (section.has("kind")) {
    const auto kind = section.get<std::string>("kind", "full");
    try {
      p = kind == "basic" ? sim::basic_model_parameters() : sim::Parameters{};
      p.model = sim::parse_model_kind(kind);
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
    invalid(section, e);
  }
  return p;
}

sim::TaskConfig read_task(ConfigSection section) {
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
    invalid(section, e);
  }
  return t;
}

}  // namespace pendulum::base
