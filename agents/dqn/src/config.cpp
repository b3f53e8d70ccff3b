#include "pendulum/dqn/config.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <thread>

#include "pendulum/base/model_config.hpp"
#include "pendulum/nn/shard_pool.hpp"

namespace pendulum::dqn {

using base::ConfigError;
using ConfigMap = base::ConfigSection;

double DqnConfig::epsilon(std::int64_t step) const {
  const double progress = double(step) / double(total_timesteps);
  if (progress > exploration_fraction || exploration_fraction <= 0.0) return exploration_final_eps;
  return exploration_initial_eps +
         (exploration_final_eps - exploration_initial_eps) * progress / exploration_fraction;
}

int DqnConfig::resolved_threads() const {
  if (threads > 0) return threads;
  const int hw = nn::usable_cpus();  // the affinity mask (a Slurm job's CPUs), not the machine's
  // Measured (agents/dqn/README.md): two shards pay at batch 1024 on free cores; at batch 64 the
  // measurements disagreed with each other, so small batches keep one thread.
  return batch_size >= 256 ? std::min(2, hw) : 1;
}

namespace {

template <class T>
T positive(ConfigMap& m, const std::string& key, T fallback) {
  const T v = m.get<T>(key, fallback);
  if (!(v > T(0))) m.fail(key, "must be positive");
  return v;
}

double probability(ConfigMap& m, const std::string& key, double fallback) {
  const double v = m.get<double>(key, fallback);
  if (!(v >= 0.0 && v <= 1.0)) m.fail(key, "must be in [0, 1]");
  return v;
}

DqnConfig read_dqn(ConfigMap m) {
  DqnConfig c;
  c.net_arch = m.get<std::vector<int>>("net_arch", c.net_arch);
  if (c.net_arch.empty()) m.fail("net_arch", "must list at least one hidden layer size");
  for (int s : c.net_arch)
    if (s <= 0 || s > 4096) m.fail("net_arch", "sizes must be in 1..4096");
  c.observation_history = m.get<int>("observation_history", c.observation_history);
  if (c.observation_history < 1 || c.observation_history > 64) m.fail("observation_history", "must be in 1..64");
  c.observe_last_action = m.get<bool>("observe_last_action", c.observe_last_action);
  try {
    c.init = nn::parse_init(m.get<std::string>("init", "pytorch"));
  } catch (const std::invalid_argument& e) {
    m.fail("init", e.what());
  }
  c.learning_rate = positive(m, "learning_rate", c.learning_rate);
  c.gamma = probability(m, "gamma", c.gamma);
  c.buffer_size = positive(m, "buffer_size", c.buffer_size);
  c.batch_size = positive(m, "batch_size", c.batch_size);
  if (c.batch_size > 65536) m.fail("batch_size", "must be at most 65536");
  c.learning_starts = m.get<std::int64_t>("learning_starts", c.learning_starts);
  if (c.learning_starts < 0) m.fail("learning_starts", "must be >= 0");
  if (m.has("train_freq")) {
    // SB3 spelling: an integer (steps) or [n, "episode" | "step"].
    const YAML::Node n = m.get<YAML::Node>("train_freq", YAML::Node());
    if (n.IsScalar()) {
      c.train_freq = m.get<int>("train_freq", 1);
      c.train_freq_unit = TrainFrequencyUnit::step;
    } else if (n.IsSequence() && n.size() == 2) {
      try {
        c.train_freq = n[0].as<int>();
        const auto unit = n[1].as<std::string>();
        if (unit == "episode")
          c.train_freq_unit = TrainFrequencyUnit::episode;
        else if (unit == "step")
          c.train_freq_unit = TrainFrequencyUnit::step;
        else
          m.fail("train_freq", "unit must be 'episode' or 'step', not '" + unit + "'");
      } catch (const YAML::Exception&) {
        m.fail("train_freq", "must be an integer or [n, episode|step]");
      }
    } else {
      m.fail("train_freq", "must be an integer or [n, episode|step]");
    }
    if (c.train_freq <= 0) m.fail("train_freq", "must be positive");
  }
  c.gradient_steps = m.get<int>("gradient_steps", c.gradient_steps);
  if (c.gradient_steps == 0 || c.gradient_steps < -1)
    m.fail("gradient_steps", "must be positive or -1 (as many as the steps collected)");
  c.target_update_interval = positive(m, "target_update_interval", c.target_update_interval);
  c.tau = m.get<double>("tau", c.tau);
  if (!(c.tau > 0.0 && c.tau <= 1.0)) m.fail("tau", "must be in (0, 1]");
  c.exploration_initial_eps = probability(m, "exploration_initial_eps", c.exploration_initial_eps);
  c.exploration_final_eps = probability(m, "exploration_final_eps", c.exploration_final_eps);
  c.exploration_fraction = probability(m, "exploration_fraction", c.exploration_fraction);
  c.max_grad_norm = positive(m, "max_grad_norm", c.max_grad_norm);
  c.double_dqn = m.get<bool>("double_dqn", c.double_dqn);
  c.time_limit_as_terminal = m.get<bool>("time_limit_as_terminal", c.time_limit_as_terminal);
  c.total_timesteps = positive(m, "total_timesteps", c.total_timesteps);
  c.threads = m.get<int>("threads", c.threads);
  if (c.threads < 0 || c.threads > 64) m.fail("threads", "must be 0 (auto) or 1..64");
  c.target_cache = m.get<bool>("target_cache", c.target_cache);
  c.checkpoint_every_steps = positive(m, "checkpoint_every_steps", c.checkpoint_every_steps);
  m.finish();
  return c;
}

}  // namespace

RunConfig read_run_config(const YAML::Node& root, const std::string& source) {
  RunConfig rc;
  ConfigMap top(root, source);
  const auto seed = top.get<std::int64_t>("seed", 1);
  if (seed < 0) top.fail("seed", "must be >= 0");
  rc.seed = std::uint64_t(seed);
  rc.model = env::read_randomized_model(top.child("model"), rc.env.randomize);
  rc.task = base::read_task(top.child("task"));
  rc.env.parameters = rc.model;
  rc.env.task = rc.task;
  rc.env.seed = rc.seed;
  env::read_environment(top.child("env"), rc.env);
  base::ConfigSection eval = top.child("eval");
  if (eval.has("selection")) {
    if (!rc.env.in_process())
      eval.fail("selection", "changes the plant, so it needs the in-process twin (env.endpoint: local), not '" +
                                 rc.env.endpoint + "'");
    if (const YAML::Node node = eval.raw("selection"); node.IsScalar()) {
      // A grid file (a `robustness --grid` YAML; relative to the current folder). The configuration
      // as used holds its plants, so that the run folder says what best.pb was chosen on.
      const auto file = node.as<std::string>();
      if (file.empty()) eval.fail("selection", "is a grid (a mapping) or a grid file's path, not ''");
      rc.selection = experiment::load_robustness_grid(file);
      YAML::Node shared = root;  // a handle on the same document (rc.yaml is dumped from it below)
      shared["eval"]["selection"] = base::load_config(file);
    } else {
      rc.selection = experiment::read_robustness_grid(eval.child("selection"));
    }
    if (rc.selection->cases().size() < 2)
      eval.fail("selection", "lists no plant besides the configured one (every group is [])");
  }
  rc.eval = experiment::read_eval_protocol(eval, {.per_decade = false, .target = true});
  if (rc.selection) try {
      experiment::check_cases(rc.selection->cases(), rc.env, rc.eval);
    } catch (const std::invalid_argument& e) {
      eval.fail("selection", e.what());
    }
  rc.dqn = read_dqn(top.child("dqn"));
  top.finish();
  rc.yaml = YAML::Dump(root);
  return rc;
}

}  // namespace pendulum::dqn
