#include "pendulum/qlearn/config.hpp"

#include <fmt/format.h>

#include <cmath>

#include "pendulum/base/model_config.hpp"

namespace pendulum::qlearn {
namespace {

using base::ConfigError;
using ConfigMap = base::ConfigSection;

std::uint64_t read_count(ConfigMap& m, const std::string& key, std::uint64_t def, bool allow_zero) {
  // Read as double so that 1e9 and 1_000_000_000-free spellings both work; refuse fractions.
  const double v = m.get<double>(key, double(def));
  if (!std::isfinite(v) || v < (allow_zero ? 0.0 : 1.0) || v != std::floor(v) || v > 9.0e18)
    m.fail(key, fmt::format("= {}: must be a whole number {}", v, allow_zero ? ">= 0" : ">= 1"));
  return std::uint64_t(v);
}

double read_positive(ConfigMap& m, const std::string& key, double def) {
  const double v = m.get<double>(key, def);
  if (!(v > 0.0) || !std::isfinite(v)) m.fail(key, fmt::format("= {}: must be a finite number > 0", v));
  return v;
}

}  // namespace

RunConfig read_run_config(const YAML::Node& root, const std::string& source) {
  RunConfig c;
  ConfigMap top(root, source);
  const double seed = top.get<double>("seed", 1.0);
  if (!(seed >= 0.0) || seed != std::floor(seed) || seed > 9.0e18)
    top.fail("seed", "must be a whole number >= 0");
  c.seed = std::uint64_t(seed);
  try {
    c.model = env::read_randomized_model(top.child("model"), c.env.randomize);
    c.task = base::read_task(top.child("task"));
  } catch (const ConfigError& e) {
    // Range errors from sim's validation do not know the file; add it.
    const std::string m = e.what();
    if (m.rfind(source, 0) == 0) throw;
    throw ConfigError(source + ": " + m);
  }

  c.env.parameters = c.model;
  c.env.task = c.task;
  c.env.seed = c.seed;
  env::read_environment(top.child("env"), c.env);
  c.eval = experiment::read_eval_protocol(top.child("eval"), {.per_decade = true, .target = false});
  {
    ConfigMap q = top.child("qlearning");
    auto& s = c.q;
    s.limits[0] = c.task.x_max;  // the paper (§4): x digitised over ±x_max
    if (q.has("bins") && root["qlearning"]["bins"].IsSequence()) {
      // The paper's spelling: a list in its order (sin theta, cos theta, thetadot, x, xdot).
      const auto v = q.get<std::vector<int>>("bins", {});
      if (v.size() != 5) q.fail("bins", "as a list must give 5 edge counts in the paper's order (sin, cos, thetadot, x, xdot)");
      s.bins = {v[3], v[4], v[1], v[0], v[2]};
      for (int d = 0; d < kDims; ++d)
        if (s.bins[d] < 1 || s.bins[d] > 100000) q.fail("bins", fmt::format("= {}: every count must be 1..100000 edges", s.bins[d]));
    } else {
      ConfigMap b = q.child("bins");
      for (int d = 0; d < kDims; ++d) {
        const int n = b.get<int>(kDimNames[d], s.bins[d]);
        if (n < 1 || n > 100000) b.fail(kDimNames[d], fmt::format("= {}: must be 1..100000 edges", n));
        s.bins[d] = n;
      }
      b.finish();
    }
    {
      ConfigMap l = q.child("limits");
      for (int d = 0; d < kDims; ++d) s.limits[d] = read_positive(l, kDimNames[d], s.limits[d]);
      l.finish();
    }
    s.alpha = q.get<double>("alpha", s.alpha);
    if (!(s.alpha > 0.0 && s.alpha <= 1.0)) q.fail("alpha", fmt::format("= {}: must be in (0, 1]", s.alpha));
    s.gamma = q.get<double>("gamma", s.gamma);
    if (!(s.gamma >= 0.0 && s.gamma <= 1.0)) q.fail("gamma", fmt::format("= {}: must be in [0, 1]", s.gamma));
    s.episodes = read_count(q, "episodes", s.episodes, false);
    s.total_steps = read_count(q, "total_steps", s.total_steps, true);
    s.epsilon_min = q.get<double>("epsilon_min", s.epsilon_min);
    if (!(s.epsilon_min >= 0.0 && s.epsilon_min <= 1.0))
      q.fail("epsilon_min", fmt::format("= {}: must be in [0, 1]", s.epsilon_min));
    s.epsilon_decay_fraction = read_positive(q, "epsilon_decay_fraction", s.epsilon_decay_fraction);
    s.bootstrap_terminal = q.get<bool>("bootstrap_terminal", s.bootstrap_terminal);
    s.memory_limit_mb = read_positive(q, "memory_limit_mb", s.memory_limit_mb);
    s.checkpoint_every_steps = read_count(q, "checkpoint_every_steps", s.checkpoint_every_steps, true);
    s.log_every_episodes = read_count(q, "log_every_episodes", s.log_every_episodes, false);
    s.save_best = q.get<bool>("save_best", s.save_best);
    q.finish();
  }
  top.finish();

  make_grid(c, source);  // refuse an impossible grid now, before anything is written
  return c;
}

Grid make_grid(const RunConfig& c, const std::string& source) {
  try {
    Grid g(c.q.bins, c.q.limits);
    const double mb = double(g.bytes()) / (1024.0 * 1024.0);
    if (mb > c.q.memory_limit_mb)
      throw ConfigError(fmt::format(
          "{}: the Q-table of this grid needs {:.1f} MB ({} entries of float32), over "
          "qlearning.memory_limit_mb = {}; use fewer qlearning.bins or raise the limit",
          source, mb, g.entries(), c.q.memory_limit_mb));
    return g;
  } catch (const std::invalid_argument& e) {
    throw ConfigError(source + ": qlearning." + e.what());
  }
}

}  // namespace pendulum::qlearn
