#include "pendulum/experiment/robustness.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "pendulum/base/files.hpp"

namespace pendulum::experiment {

RobustnessGrid default_robustness_grid() {
  RobustnessGrid g;
  g.parameters = env::randomized_by_default();
  g.factors = {0.8, 1.2};
  g.action_delay_s = {0.005, 0.01, 0.015, 0.02};
  g.sigma_theta = {0.0026, 0.00873, 0.0175};
  g.theta0_deg = {{30.0, 10.0}, {-10.0, -30.0}};
  g.start_x = {-0.1, 0.1};
  return g;
}

RobustnessGrid read_robustness_grid(base::ConfigSection s) {
  RobustnessGrid g = default_robustness_grid();
  g.parameters = s.get<std::vector<std::string>>("parameters", g.parameters);
  for (const auto& p : g.parameters) {
    const auto& names = sim::parameter_names();
    if (p == "dt" || std::find(names.begin(), names.end(), p) == names.end())
      s.fail("parameters", "'" + p + "' is not a plant parameter (sim's names, dt excluded)");
  }
  auto positive_list = [&](const char* key, std::vector<double>& v, bool zero_ok) {
    v = s.get<std::vector<double>>(key, v);
    for (double x : v)
      if (!std::isfinite(x) || x < 0.0 || (!zero_ok && x == 0.0))
        s.fail(key, fmt::format("= {}: values must be finite and {}", x, zero_ok ? ">= 0" : "> 0"));
  };
  positive_list("factors", g.factors, false);
  positive_list("action_delay_s", g.action_delay_s, true);
  positive_list("measurement_noise_sigma_theta", g.sigma_theta, true);
  g.start_x = s.get<std::vector<double>>("start_x", g.start_x);
  for (double x : g.start_x)
    if (!std::isfinite(x)) s.fail("start_x", "values must be finite");
  if (s.has("theta0_deg")) {
    const auto v = s.get<std::vector<std::vector<double>>>("theta0_deg", {});
    g.theta0_deg.clear();
    for (const auto& r : v) {
      if (r.size() != 2 || !std::isfinite(r[0]) || !std::isfinite(r[1]))
        s.fail("theta0_deg", "must be a list of [first, last] ranges in degrees");
      g.theta0_deg.emplace_back(r[0], r[1]);
    }
  }
  s.finish();
  return g;
}

std::vector<PlantCase> RobustnessGrid::cases() const {
  auto named = [](std::string group, std::string name) {
    PlantCase c;
    c.group = std::move(group);
    c.name = std::move(name);
    return c;
  };
  std::vector<PlantCase> out{named("nominal", "nominal")};
  for (const auto& p : parameters)
    for (double f : factors) {
      PlantCase c = named("parameter", fmt::format("{} x{:g}", p, f));
      c.factor = {p, f};
      out.push_back(c);
    }
  for (double d : action_delay_s) {
    PlantCase c = named("delay", fmt::format("delay {:g} ms", d * 1e3));
    c.action_delay_s = d;
    out.push_back(c);
  }
  for (double s : sigma_theta) {
    PlantCase c = named("noise", fmt::format("sigma_theta {:g} mrad", s * 1e3));
    c.sigma_theta = s;
    out.push_back(c);
  }
  for (const auto& [first, last] : theta0_deg) {
    PlantCase c = named("start angle", fmt::format("theta0 {:g}..{:g} deg", first, last));
    c.theta0_deg = {first, last};
    out.push_back(c);
  }
  for (double x : start_x) {
    PlantCase c = named("cart start", fmt::format("x0 {:+g} m", x));
    c.start_x = x;
    out.push_back(c);
  }
  return out;
}

std::pair<env::EnvironmentSpec, EvalProtocol> case_plant(const PlantCase& c, const env::EnvironmentSpec& nominal,
                                                         const EvalProtocol& protocol) {
  if (!nominal.in_process())
    // The caller's configuration, not a runtime failure (exit 2).
    throw base::ConfigError("the robustness grid changes the plant, so it runs on the in-process twin only "
                            "(env.endpoint: local), not on '" + nominal.endpoint + "'");
  env::EnvironmentSpec spec = nominal;
  spec.randomize = {};
  spec.seed = env::derive_seed(nominal.seed, env::kEvaluationRole, 0);  // as the agents' evaluations
  EvalProtocol p = protocol;
  if (c.factor)
    sim::set_parameter(spec.parameters, c.factor->first,
                       c.factor->second * sim::get_parameter(nominal.parameters, c.factor->first));
  if (c.action_delay_s) spec.action_delay_s = *c.action_delay_s;
  if (c.sigma_theta) spec.task.measurement_noise_sigma_theta = *c.sigma_theta;
  if (c.theta0_deg) {
    p.explicit_theta0.clear();
    p.theta0_first_deg = c.theta0_deg->first;
    p.theta0_last_deg = c.theta0_deg->second;
  }
  if (c.start_x) p.start_x = *c.start_x;
  sim::validate(spec.parameters);
  return {spec, p};
}

void check_cases(const std::vector<PlantCase>& cases, const env::EnvironmentSpec& nominal,
                 const EvalProtocol& protocol) {
  for (const PlantCase& c : cases) {
    try {
      env::make_environment(case_plant(c, nominal, protocol).first);
    } catch (const std::exception& e) {
      throw std::invalid_argument(fmt::format("plant '{}': {}", c.name, e.what()));
    }
  }
}

CaseResult case_result(const PlantCase& c, EvalResult result, int episode_steps) {
  CaseResult r{c, std::move(result), 0.0, 0};
  r.min_return = r.result.episodes.empty() ? NAN : r.result.episodes.front().normalised_return;
  for (const auto& e : r.result.episodes) {
    r.min_return = std::min(r.min_return, e.normalised_return);
    if (e.length < episode_steps) ++r.short_episodes;
  }
  return r;
}

std::vector<CaseResult> evaluate_cases(const std::vector<PlantCase>& cases, const env::EnvironmentSpec& nominal,
                                       const EvalProtocol& protocol, const Policy& policy,
                                       const std::function<void()>& begin_episode) {
  std::vector<CaseResult> out;
  for (const PlantCase& c : cases) {
    const auto [spec, p] = case_plant(c, nominal, protocol);
    auto env = env::make_environment(spec);
    EvalHooks hooks;
    hooks.begin_episode = begin_episode;
    out.push_back(case_result(c, evaluate(*env, p, spec.task.episode_steps, policy, hooks), spec.task.episode_steps));
  }
  return out;
}

void drop_training_only_keys(YAML::Node& root) {
  if (root["model"] && root["model"].IsMap()) root["model"].remove("randomize");
  if (root["eval"] && root["eval"].IsMap()) root["eval"].remove("selection");
}

std::string robustness_csv(const std::vector<CaseResult>& results) {
  std::string out = "group,plant,score,min_return,short_episodes,episodes\n";
  for (const auto& r : results)
    out += fmt::format("{},{},{:.6f},{:.6f},{},{}\n", r.plant.group, r.plant.name, r.result.score, r.min_return,
                       r.short_episodes, r.result.episodes.size());
  return out;
}

std::string robustness_markdown(const std::vector<CaseResult>& results, const std::string& title,
                                const std::string& note) {
  std::string out = fmt::format("**{}**\n\n| plant | score | worst episode | episodes cut short |\n|---|---|---|---|\n", title);
  for (const auto& r : results)
    out += fmt::format("| {} | {:.3f} | {:.3f} | {} of {} |\n", r.plant.name, r.result.score, r.min_return,
                       r.short_episodes, r.result.episodes.size());
  if (!note.empty()) out += "\n" + note + "\n";
  return out;
}

std::string write_robustness_report(const std::filesystem::path& dir, const std::vector<CaseResult>& results,
                                    const std::string& title, const std::string& note) {
  std::filesystem::create_directories(dir);
  base::write_file_atomically(dir / "robustness.csv", robustness_csv(results));
  std::string markdown = robustness_markdown(results, title, note);
  base::write_file_atomically(dir / "robustness.md", markdown);
  return markdown;
}

RobustnessGrid load_robustness_grid(const std::string& file) {
  if (file.empty()) return default_robustness_grid();
  return read_robustness_grid(base::ConfigSection(base::load_config(file), file));
}

}  // namespace pendulum::experiment
