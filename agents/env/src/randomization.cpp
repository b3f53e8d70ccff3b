#include "pendulum/env/randomization.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "pendulum/base/model_config.hpp"
#include "pendulum/env/make_environment.hpp"

namespace pendulum::env {
namespace {

// The stream of the plants drawn for training episodes (the DQN's other roles are 1, 2, 11-13).
constexpr std::uint64_t kRandomizationRole = 21;

std::uint64_t splitmix(std::uint64_t& z) {
  std::uint64_t x = (z += 0x9e3779b97f4a7c15ULL);
  x = (x ^ (x >> 30)) * 0xbf58476d1ce4e5b9ULL;
  x = (x ^ (x >> 27)) * 0x94d049bb133111ebULL;
  return x ^ (x >> 31);
}

// Written out rather than std::uniform_real_distribution, whose algorithm the standard leaves to
// the library: the same seed gives the same plants with any compiler.
double unit(std::uint64_t& z) { return double(splitmix(z) >> 11) * 0x1.0p-53; }

Range read_range(base::ConfigSection& s, const std::string& key, bool factor) {
  std::vector<double> v;
  try {
    v = s.require<std::vector<double>>(key);
  } catch (const base::ConfigError&) {
    s.fail(key, "must be a range [low, high]");
  }
  if (v.size() != 2 || !std::isfinite(v[0]) || !std::isfinite(v[1]))
    s.fail(key, "must be a range [low, high] of two finite numbers");
  if (v[0] > v[1]) s.fail(key, fmt::format("= [{}, {}]: low is above high", v[0], v[1]));
  if (v[0] < 0.0)
    s.fail(key, fmt::format("= [{}, {}]: {} must be >= 0", v[0], v[1], factor ? "factors" : "values"));
  return {v[0], v[1]};
}

}  // namespace

std::uint64_t derive_seed(std::uint64_t seed, std::uint64_t role, std::uint64_t index) {
  std::uint64_t z = seed;
  for (std::uint64_t w : {role, index}) {
    z += 0x9e3779b97f4a7c15ULL + w;
    z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
    z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
    z ^= z >> 31;
  }
  return z;
}

const std::vector<std::string>& randomized_by_default() {
  static const std::vector<std::string> names{"M_cart", "m_pole", "omega", "inv_tau",
                                              "kU_over_tau", "f_c", "f_d", "k_nu"};
  return names;
}

std::string Randomization::describe() const {
  if (!enabled()) return "off";
  std::string out;
  auto add = [&](const std::string& s) { out += (out.empty() ? "" : ", ") + s; };
  for (const auto& [name, r] : factors) add(fmt::format("{} x[{}, {}]", name, r.low, r.high));
  if (action_delay_s) add(fmt::format("action_delay_s [{}, {}]", action_delay_s->low, action_delay_s->high));
  if (measurement_noise_sigma_theta)
    add(fmt::format("measurement_noise_sigma_theta [{}, {}]", measurement_noise_sigma_theta->low,
                    measurement_noise_sigma_theta->high));
  return out;
}

Randomization read_randomization(base::ConfigSection s, const sim::Parameters& nominal) {
  Randomization r;
  std::optional<Range> all;
  if (s.has("factor")) all = read_range(s, "factor", true);
  if (s.has("dt")) s.fail("dt", "cannot be randomised: the control period belongs to the task, not the plant");
  for (const auto& name : sim::parameter_names()) {
    if (name == "dt") continue;
    std::optional<Range> range;
    if (s.has(name))
      range = read_range(s, name, true);
    else if (all && std::find(randomized_by_default().begin(), randomized_by_default().end(), name) !=
                        randomized_by_default().end())
      range = all;
    if (!range) continue;
    // Both ends must give a plant sim accepts (a zero mass, a zero frequency).
    for (double f : {range->low, range->high}) {
      sim::Parameters p = nominal;
      sim::set_parameter(p, name, f * sim::get_parameter(nominal, name));
      try {
        sim::validate(p);
      } catch (const std::invalid_argument& e) {
        s.fail(s.has(name) ? name : "factor", fmt::format("gives an invalid plant at factor {}: {}", f, e.what()));
      }
    }
    r.factors.emplace_back(name, *range);
  }
  if (s.has("action_delay_s")) {
    r.action_delay_s = read_range(s, "action_delay_s", false);
    if (r.action_delay_s->high > 64 * nominal.dt) s.fail("action_delay_s", "must be at most 64 control periods");
  }
  if (s.has("measurement_noise_sigma_theta"))
    r.measurement_noise_sigma_theta = read_range(s, "measurement_noise_sigma_theta", false);
  s.finish();
  return r;
}

sim::Parameters read_randomized_model(base::ConfigSection model, Randomization& randomize) {
  base::ConfigSection section = model.child("randomize");  // marks the key read before read_model's check
  const sim::Parameters p = base::read_model(model);
  randomize = read_randomization(section, p);
  return p;
}

EnvironmentSpec draw_plant(const EnvironmentSpec& spec, std::uint64_t episode) {
  EnvironmentSpec out = spec;
  const Randomization& r = spec.randomize;
  if (!r.enabled()) return out;
  // A fixed order of draws (parameters in sim's order, then delay, then noise), one per entry.
  std::uint64_t z = derive_seed(spec.seed, kRandomizationRole, episode);
  for (const auto& [name, range] : r.factors)
    sim::set_parameter(out.parameters, name, range.at(unit(z)) * sim::get_parameter(spec.parameters, name));
  if (r.action_delay_s) out.action_delay_s = r.action_delay_s->at(unit(z));
  if (r.measurement_noise_sigma_theta) out.task.measurement_noise_sigma_theta = r.measurement_noise_sigma_theta->at(unit(z));
  return out;
}

}  // namespace pendulum::env
