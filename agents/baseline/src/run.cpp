#include "pendulum/baseline/run.hpp"

#include <cmath>
#include <cstdio>
#include <fstream>
#include <numbers>
#include <sstream>
#include <stdexcept>

#include "pendulum/base/model_config.hpp"

namespace pendulum::baseline {
RunConfig read_run_config(const std::filesystem::path& file, const std::vector<std::string>& overrides) {
  using ConfigMap = base::ConfigSection;
  const std::string src = file.string();
  ConfigMap top(base::load_config(file, overrides), src);
  RunConfig c;
  const long long seed = top.get<long long>("seed", 1);
  if (seed < 0) top.fail("seed", "must be >= 0");
  c.seed = std::uint64_t(seed);
  c.env.seed = c.seed;
  c.env.parameters = base::read_model(top.child("model"));
  c.env.task = base::read_task(top.child("task"));
  env::read_environment(top.child("env"), c.env);
  c.eval = experiment::read_eval_protocol(top.child("eval"));

  ConfigMap b = top.child("baseline");
  Settings& s = c.settings;
  if (b.has("q")) {
    const auto q = b.get<std::vector<double>>("q", {});
    if (q.size() != 4) b.fail("q", "must be [x, xdot, theta, thetadot] weights");
    for (int i = 0; i < 4; ++i) {
      if (!(q[size_t(i)] >= 0.0)) b.fail("q", "weights must be >= 0");
      s.q(i) = q[size_t(i)];
    }
  }
  auto positive = [&](const char* key, double& field, bool allow_zero = false) {
    field = b.get<double>(key, field);
    if (!std::isfinite(field) || field < 0.0 || (!allow_zero && field == 0.0))
      b.fail(key, allow_zero ? "must be >= 0" : "must be > 0");
  };
  positive("r", s.r);
  positive("swing_gain", s.swing_gain);
  positive("energy_band", s.energy_band);
  positive("centre_x", s.centre_x, true);
  positive("centre_xdot", s.centre_xdot, true);
  positive("kick_energy", s.kick_energy, true);
  positive("catch_angle", s.catch_angle);
  positive("catch_rate", s.catch_rate);
  positive("release_angle", s.release_angle);
  if (s.release_angle < s.catch_angle) b.fail("release_angle", "must be >= catch_angle");
  s.lookahead = b.get<int>("lookahead", s.lookahead);
  if (s.lookahead < 1 || s.lookahead > 8) b.fail("lookahead", "must be 1..8 steps");
  b.finish();
  top.finish();
  return c;
}

EvalResult evaluate(Controller& controller, env::Environment& env, const EvalProtocol& protocol,
                    std::vector<experiment::TrajectoryRow>* trajectory, const std::atomic<bool>* stop) {
  EvalResult r;
  experiment::EvalHooks hooks;
  hooks.stop = stop;
  hooks.begin_episode = [&] {
    controller.reset();
    r.balance_steps.push_back(0);
  };
  if (trajectory) hooks.trajectory = [&](const experiment::TrajectoryRow& row) { trajectory->push_back(row); };
  static_cast<experiment::EvalResult&>(r) = experiment::evaluate(
      env, protocol, env.task().episode_steps,
      [&](const sim::Observation& obs) {
        const int a = controller.act(obs);
        r.balance_steps.back() += controller.mode() == Mode::balance;
        return a;
      },
      hooks, env.plant().dt());
  r.balance_steps.resize(r.episodes.size());  // an interrupted episode has no result
  env.stop();
  return r;
}

experiment::Json summary_json(const EvalResult& r, const Controller& c, double amplitude_V, double wall_s) {
  experiment::Json j;
  std::vector<double> K;
  for (int i = 0; i < 4; ++i) K.push_back(c.lqr().K(i));
  j.set("agent", std::string("baseline"))
      .set("best_score", r.score)
      .set("best_step", std::int64_t(0))
      .set("total_steps", std::int64_t(0))
      .set("wall_s", wall_s)
      .set("episodes", std::int64_t(0))
      .set("eval_episodes", std::uint64_t(r.episodes.size()))
      .set("amplitude_V", amplitude_V)
      .set("lqr_K", K)
      .set("lqr_spectral_radius", c.lqr().spectral_radius);
  return j;
}

}  // namespace pendulum::baseline
