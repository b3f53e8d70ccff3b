// Domain randomisation (model.randomize), the in-process twin's action delay, and the robustness
// grid: what both agents share (agents/env, agents/experiment).
#include <catch2/catch.hpp>

#include <algorithm>
#include <cmath>
#include <map>

#include "pendulum/base/config.hpp"
#include "pendulum/env/make_environment.hpp"
#include "pendulum/env/randomization.hpp"
#include "pendulum/experiment/robustness.hpp"
#include "pendulum/sim/model.hpp"

using namespace pendulum;

namespace {

// A whole agent-style configuration read the way the agents read it (model, then env).
env::EnvironmentSpec read_spec(const std::string& yaml) {
  base::ConfigSection top(YAML::Load(yaml), "agent.yaml");
  env::EnvironmentSpec spec;
  spec.parameters = env::read_randomized_model(top.child("model"), spec.randomize);
  env::read_environment(top.child("env"), spec);
  top.finish();
  return spec;
}

std::string error_of(const std::string& yaml) {
  try {
    read_spec(yaml);
  } catch (const base::ConfigError& e) {
    return e.what();
  }
  return "accepted";
}

const char* kRandomized = R"(
model:
  U: 12
  randomize:
    factor: [0.8, 1.2]
    f_c: [0.5, 1.5]
    action_delay_s: [0.0, 0.02]
    measurement_noise_sigma_theta: [0.001, 0.0175]
)";

}  // namespace

TEST_CASE("agents: randomize: drawn plants stay inside their ranges and fill them") {
  env::EnvironmentSpec spec = read_spec(kRandomized);
  spec.seed = 7;
  const sim::Parameters nominal = spec.parameters;
  REQUIRE(spec.randomize.enabled());
  REQUIRE(spec.randomize.factors.size() == env::randomized_by_default().size());

  std::map<std::string, std::pair<double, double>> seen;  // smallest and largest factor drawn
  double delay_lo = 1, delay_hi = -1, sigma_lo = 1, sigma_hi = -1;
  for (std::uint64_t k = 0; k < 2000; ++k) {
    const env::EnvironmentSpec d = env::draw_plant(spec, k);
    for (const auto& name : sim::parameter_names()) {
      const double f = sim::get_parameter(d.parameters, name) / sim::get_parameter(nominal, name);
      auto [it, fresh] = seen.try_emplace(name, f, f);
      it->second.first = std::min(it->second.first, f);
      it->second.second = std::max(it->second.second, f);
    }
    delay_lo = std::min(delay_lo, d.action_delay_s);
    delay_hi = std::max(delay_hi, d.action_delay_s);
    sigma_lo = std::min(sigma_lo, d.task.measurement_noise_sigma_theta);
    sigma_hi = std::max(sigma_hi, d.task.measurement_noise_sigma_theta);
    CHECK_NOTHROW(sim::validate(d.parameters));
  }
  for (const auto& name : env::randomized_by_default()) {
    INFO(name);
    const double lo = name == "f_c" ? 0.5 : 0.8, hi = name == "f_c" ? 1.5 : 1.2;  // f_c: its own range wins
    CHECK(seen[name].first >= lo - 1e-12);
    CHECK(seen[name].second <= hi + 1e-12);
    CHECK(seen[name].first < lo + 0.01 * (hi - lo));   // 2000 draws reach both ends
    CHECK(seen[name].second > hi - 0.01 * (hi - lo));
  }
  for (const char* fixed : {"dt", "g", "U", "dry_sharpness"}) {
    INFO(fixed);
    CHECK(seen[fixed].first == 1.0);
    CHECK(seen[fixed].second == 1.0);
  }
  CHECK(delay_lo >= 0.0);
  CHECK(delay_hi <= 0.02);
  CHECK(delay_lo < 0.0005);
  CHECK(delay_hi > 0.0195);
  CHECK(sigma_lo >= 0.001);
  CHECK(sigma_hi <= 0.0175);
}

TEST_CASE("agents: randomize: a plant depends on (seed, episode) only") {
  env::EnvironmentSpec spec = read_spec(kRandomized);
  spec.seed = 3;
  const auto a = env::draw_plant(spec, 41), b = env::draw_plant(spec, 41), c = env::draw_plant(spec, 42);
  for (const auto& name : sim::parameter_names())
    CHECK(sim::get_parameter(a.parameters, name) == sim::get_parameter(b.parameters, name));
  CHECK(a.action_delay_s == b.action_delay_s);
  CHECK(a.parameters.omega != c.parameters.omega);
  env::EnvironmentSpec other = spec;
  other.seed = 4;
  CHECK(env::draw_plant(other, 41).parameters.omega != a.parameters.omega);
  // Without model.randomize the plant is the configured one.
  env::EnvironmentSpec plain = read_spec("model: {U: 12}\n");
  const auto p = env::draw_plant(plain, 5);
  CHECK(p.parameters.omega == plain.parameters.omega);
  CHECK(p.action_delay_s == 0.0);
  CHECK_FALSE(plain.randomize.enabled());
}

TEST_CASE("agents: randomize: bad ranges, unknown keys and a daemon are refused naming the file and the key") {
  auto with = [](const std::string& randomize, const std::string& rest = "") {
    return "model:\n  U: 12\n  randomize:\n" + randomize + rest;
  };
  using Catch::Contains;
  CHECK_THAT(error_of(with("    omgea: [0.8, 1.2]\n")), Contains("agent.yaml") && Contains("model.randomize.omgea") && Contains("unknown"));
  CHECK_THAT(error_of(with("    omega: [1.2, 0.8]\n")), Contains("model.randomize.omega") && Contains("low is above high"));
  CHECK_THAT(error_of(with("    omega: [0.8]\n")), Contains("model.randomize.omega") && Contains("[low, high]"));
  CHECK_THAT(error_of(with("    omega: fast\n")), Contains("model.randomize.omega"));
  CHECK_THAT(error_of(with("    f_c: [-0.5, 1]\n")), Contains("model.randomize.f_c") && Contains(">= 0"));
  CHECK_THAT(error_of(with("    M_cart: [0, 1]\n")), Contains("model.randomize.M_cart") && Contains("invalid plant"));
  CHECK_THAT(error_of(with("    factor: [0, 1.2]\n")), Contains("model.randomize.factor") && Contains("invalid plant"));
  CHECK_THAT(error_of(with("    dt: [0.9, 1.1]\n")), Contains("model.randomize.dt") && Contains("control period"));
  CHECK_THAT(error_of(with("    action_delay_s: [0, 5]\n")), Contains("model.randomize.action_delay_s"));
  CHECK_THAT(error_of(with("    measurement_noise_sigma_theta: [0, .nan]\n")),
             Contains("model.randomize.measurement_noise_sigma_theta"));
  CHECK_THAT(error_of("model:\n  randomize: 0.2\n"), Contains("model.randomize") && Contains("mapping"));
  CHECK_THAT(error_of(with("    factor: [0.8, 1.2]\n", "env:\n  endpoint: tcp://127.0.0.1:10010\n")),
             Contains("env.endpoint") && Contains("model.randomize") && Contains("in-process"));
  CHECK_THAT(error_of("env:\n  endpoint: tcp://127.0.0.1:10010\n  action_delay_s: 0.01\n"),
             Contains("env.action_delay_s") && Contains("twin.action_delay_s"));
  CHECK_THAT(error_of("env:\n  action_delay_s: -0.01\n"), Contains("env.action_delay_s"));
  CHECK(error_of(kRandomized) == "accepted");
  CHECK(error_of("model:\n  U: 12\n  randomize: {}\n") == "accepted");
}

TEST_CASE("agents: the twin's action delay applies each command one delay later") {
  sim::Parameters p;
  const std::vector<int> actions{2, 2, 0, 1, 0, 2, 2, 2, 1, 0, 0, 0, 2, 1, 2};
  auto twin = [&](double delay, double noise) {
    env::EnvironmentSpec s;
    s.parameters = p;
    s.action_delay_s = delay;
    s.action_noise_percent = noise;
    s.seed = 11;
    return env::make_environment(s);
  };

  SECTION("a whole period: the undelayed twin driven by the actions shifted by one, 0 V first") {
    auto delayed = twin(p.dt, 0.0), plain = twin(0.0, 0.0);
    delayed->reset(sim::State{0.0, 0.0, 0.3, 0.0});
    plain->reset(sim::State{0.0, 0.0, 0.3, 0.0});
    int previous = 1;
    for (int a : actions) {
      const auto d = delayed->step(a), q = plain->step(previous);
      CHECK(d.state == q.state);
      CHECK(d.applied_voltage == q.applied_voltage);
      previous = a;
    }
  }
  SECTION("a fraction f of a period: f s of the previous command, then dt - f s of the one before") {
    const double f = 0.01;
    auto delayed = twin(f, 0.0);
    sim::Parameters a = p, b = p;
    a.dt = f;
    b.dt = p.dt - f;
    const sim::Simulator first(a), second(b);
    sim::State s{0.02, 0.0, 0.1, 0.5};
    delayed->reset(s);
    double before = 0.0;
    for (int act : actions) {
      const double now = sim::action_sign(act) * p.U;
      s = second.step(first.step(s, before), now);
      CHECK(delayed->step(act).state == s);
      before = now;
    }
  }
  SECTION("no delay is the plain twin, noise stream included") {
    auto zero = twin(0.0, 1.0);
    sim::TwinPlant plant(p, 1.0, 11 ^ 0x9e3779b97f4a7c15ULL);
    zero->reset(sim::State{});
    plant.reset(sim::State{});
    for (int act : actions) CHECK(zero->step(act).state == plant.step(act).state);
  }
}

TEST_CASE("agents: the robustness grid changes one thing per case, and its nominal case is the plain evaluation") {
  env::EnvironmentSpec spec;
  spec.task.episode_steps = 60;
  spec.seed = 5;
  experiment::EvalProtocol protocol;
  protocol.episodes = 3;
  // Energy pumping: the pendulum swings, so that every change of the plant shows in the returns.
  const experiment::Policy pump = [](const sim::Observation& o) { return o[4] * o[2] > 0 ? 0 : 2; };

  experiment::RobustnessGrid grid = experiment::default_robustness_grid();
  const auto cases = grid.cases();
  REQUIRE(cases.size() == 1 + 8 * 2 + 4 + 3 + 2 + 2);
  const auto results = experiment::evaluate_grid(grid, spec, protocol, pump);
  REQUIRE(results.size() == cases.size());

  env::EnvironmentSpec eval_spec = spec;
  eval_spec.seed = env::derive_seed(spec.seed, env::kEvaluationRole, 0);
  auto plain = env::make_environment(eval_spec);
  const auto reference = experiment::evaluate(*plain, protocol, spec.task.episode_steps, pump);
  CHECK(results[0].plant.name == "nominal");
  CHECK(results[0].result.score == reference.score);
  for (std::size_t i = 1; i < results.size(); ++i) {
    INFO(results[i].plant.name);
    CHECK(results[i].result.episodes.size() == 3);
    CHECK(results[i].result.score != results[0].result.score);
    CHECK(results[i].min_return <= results[i].result.score);
  }
  const std::string csv = experiment::robustness_csv(results);
  CHECK(std::count(csv.begin(), csv.end(), '\n') == std::ptrdiff_t(results.size() + 1));
  CHECK_THAT(csv, Catch::StartsWith("group,plant,score,min_return,short_episodes,episodes\n"));
  CHECK_THAT(experiment::robustness_markdown(results, "t"), Catch::Contains("| omega x0.8 |"));

  base::ConfigSection bad(YAML::Load("factors: [0.8]\nparameter: [omega]\n"), "grid.yaml");
  CHECK_THROWS_WITH(experiment::read_robustness_grid(bad), Catch::Contains("grid.yaml") && Catch::Contains("parameter"));
  base::ConfigSection small(YAML::Load("parameters: [omega]\nfactors: [0.5]\naction_delay_s: []\n"
                                       "measurement_noise_sigma_theta: []\ntheta0_deg: []\nstart_x: []\n"),
                            "grid.yaml");
  CHECK(experiment::read_robustness_grid(small).cases().size() == 2);
  env::EnvironmentSpec remote = spec;
  remote.endpoint = "tcp://127.0.0.1:1";
  CHECK_THROWS_WITH(experiment::evaluate_grid(grid, remote, protocol, pump), Catch::Contains("in-process"));
}
