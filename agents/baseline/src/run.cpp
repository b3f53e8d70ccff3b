#include "pendulum/baseline/run.hpp"

#include <cmath>
#include <cstdio>
#include <fstream>
#include <numbers>
#include <sstream>
#include <stdexcept>

#include "pendulum/agents/config.hpp"

namespace pendulum::baseline {
namespace {

std::string num(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.17g", v);
  return buf;
}

}  // namespace

std::vector<double> EvalProtocol::start_angles() const {
  std::vector<double> out;
  const double a = theta0_first_deg * std::numbers::pi / 180.0;
  const double b = theta0_last_deg * std::numbers::pi / 180.0;
  for (int i = 0; i < episodes; ++i)
    out.push_back(episodes == 1 ? a : a + (b - a) * double(i) / double(episodes - 1));
  return out;
}

RunConfig read_run_config(const std::filesystem::path& file, const std::vector<std::string>& overrides) {
  using agents::ConfigMap;
  const std::string src = file.string();
  ConfigMap top(agents::load_config(file, overrides), src);
  RunConfig c;
  const long long seed = top.get<long long>("seed", 1);
  if (seed < 0) top.fail("seed", "must be >= 0");
  c.seed = std::uint64_t(seed);
  c.env.seed = c.seed;
  c.env.parameters = agents::read_parameters(top.child("model"));
  c.env.task = agents::read_task(top.child("task"));

  ConfigMap env = top.child("env");
  c.env.endpoint = env.get<std::string>("endpoint", "local");
  c.env.action_noise_percent = env.get<double>("action_noise_percent", 0.0);
  if (!(c.env.action_noise_percent >= 0.0)) env.fail("action_noise_percent", "must be >= 0");
  c.env.timeout_ms = env.get<int>("timeout_ms", c.env.timeout_ms);
  if (c.env.timeout_ms <= 0) env.fail("timeout_ms", "must be > 0");
  env.finish();

  ConfigMap ev = top.child("eval");
  c.eval.every_steps = ev.get<int>("every_steps", c.eval.every_steps);
  if (ev.has("theta0_deg")) {
    const auto v = ev.get<std::vector<double>>("theta0_deg", {});
    if (v.size() != 2) ev.fail("theta0_deg", "must be [first, last] in degrees");
    c.eval.theta0_first_deg = v[0];
    c.eval.theta0_last_deg = v[1];
  }
  c.eval.episodes = ev.get<int>("episodes", c.eval.episodes);
  if (c.eval.episodes < 1) ev.fail("episodes", "must be >= 1");
  ev.finish();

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

EvalResult evaluate(Controller& controller, sim::Environment& env, const EvalProtocol& protocol,
                    std::vector<TrajectoryRow>* trajectory, const std::atomic<bool>* stop) {
  EvalResult r;
  const auto angles = protocol.start_angles();
  const double dt = env.plant().dt();
  const int steps = env.task().episode_steps;
  double total = 0;
  for (int i = 0; i < int(angles.size()); ++i) {
    controller.reset();
    const sim::State start{0.0, 0.0, angles[size_t(i)], 0.0};
    sim::Observation obs = env.reset(start);
    // Row 0 is the start state (action -1: none yet), as pendulum-dqn writes it.
    if (trajectory)
      trajectory->push_back({i, start.theta, 0, 0.0, start.x, start.xdot, start.theta,
                             start.thetadot, -1, 0.0, 0.0});
    double ret = 0;
    int length = 0, balance = 0;
    for (;;) {
      if (stop && stop->load()) {
        r.interrupted = true;
        break;
      }
      const int a = controller.act(obs);
      balance += controller.mode() == Mode::balance;
      const sim::Transition tr = env.step(a);
      ret += tr.reward;
      ++length;
      if (trajectory)
        trajectory->push_back({i, angles[size_t(i)], length, length * dt, tr.state.x, tr.state.xdot,
                               tr.state.theta, tr.state.thetadot, a, tr.applied_voltage, tr.reward});
      obs = tr.observation;
      if (tr.terminated || tr.truncated) break;
    }
    if (r.interrupted) break;
    r.episodes.push_back({i, angles[size_t(i)], ret / steps, length, balance});
    total += ret / steps;
  }
  // A plant that holds its last command (the rig through the daemon) is left at 0 V.
  env.plant().step(1);
  r.score = r.episodes.empty() ? 0.0 : total / double(r.episodes.size());
  return r;
}

void write_inference_csv(const std::filesystem::path& path, const EvalResult& r) {
  std::ostringstream o;
  o << "train_step,episode_index,theta0,return,length\n";
  for (const auto& e : r.episodes)
    o << 0 << ',' << e.episode_index << ',' << num(e.theta0) << ',' << num(e.normalised_return)
      << ',' << e.length << '\n';
  agents::write_file_atomically(path, o.str());
}

void write_trajectory_csv(const std::filesystem::path& path, const std::vector<TrajectoryRow>& rows) {
  std::ostringstream o;
  o << "episode_index,theta0,step,t,x,xdot,theta,thetadot,action,voltage,reward\n";
  for (const auto& w : rows)
    o << w.episode_index << ',' << num(w.theta0) << ',' << w.step << ',' << num(w.t) << ','
      << num(w.x) << ',' << num(w.xdot) << ',' << num(w.theta) << ',' << num(w.thetadot) << ','
      << w.action << ',' << num(w.voltage) << ',' << num(w.reward) << '\n';
  agents::write_file_atomically(path, o.str());
}

std::string summary_json(const EvalResult& r, const Controller& c, double wall_s) {
  std::ostringstream o;
  o << "{\n  \"agent\": \"baseline\",\n"
    << "  \"best_score\": " << num(r.score) << ",\n"
    << "  \"best_step\": 0,\n  \"total_steps\": 0,\n"
    << "  \"wall_s\": " << num(wall_s) << ",\n  \"episodes\": 0,\n"
    << "  \"eval_episodes\": " << r.episodes.size() << ",\n"
    << "  \"amplitude_V\": " << num(c.amplitude()) << ",\n  \"lqr_K\": [";
  for (int i = 0; i < 4; ++i) o << (i ? ", " : "") << num(c.lqr().K(i));
  o << "],\n  \"lqr_spectral_radius\": " << num(c.lqr().spectral_radius) << "\n}\n";
  return o.str();
}

}  // namespace pendulum::baseline
