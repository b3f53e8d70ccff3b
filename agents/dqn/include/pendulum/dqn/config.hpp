#pragma once
// The agent YAML of pendulum-dqn: seed, model, task, env, eval (the layout every agent shares) and
// the `dqn:` section, whose keys are named as in the paper (§4) / Stable-Baselines3 so that the
// paper's hyperparameters can be copied across unchanged.
#include <yaml-cpp/yaml.h>

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "pendulum/env/make_environment.hpp"
#include "pendulum/experiment/protocol.hpp"
#include "pendulum/experiment/robustness.hpp"
#include "pendulum/nn/mlp.hpp"
#include "pendulum/sim/parameters.hpp"
#include "pendulum/sim/task.hpp"

namespace pendulum::dqn {

// The network's input: the last `history` observations, newest first (dqn.observation_history,
// the checkpoint's observation.history), each optionally followed by the action taken just before
// it (dqn.observe_last_action, observation.last_action), as -1, 0 or +1, the voltage's sign. A
// policy cannot see from one observation what it is applying while an action delay holds the
// previous voltage, nor tell its own drive from the plant's response; the action says both.
struct InputLayout {
  int history = 1;
  bool last_action = false;
  int slot() const { return sim::kObservationSize + (last_action ? 1 : 0); }
  int size() const { return history * slot(); }
  bool operator==(const InputLayout&) const = default;
};

enum class TrainFrequencyUnit { step, episode };

struct DqnConfig {
  std::vector<int> net_arch{256, 256};      // hidden layers; input InputLayout::size(), output 3
  // The network's input: the last k observations, newest first (k = 1: the current one only, the
  // paper's); at an episode's start the first observation fills all k. Recorded in checkpoints.
  int observation_history = 1;
  // Each observation of the input followed by the action taken just before it (InputLayout).
  bool observe_last_action = false;
  InputLayout input_layout() const { return {observation_history, observe_last_action}; }
  nn::Init init = nn::Init::pytorch;
  double learning_rate = 3e-4;
  double gamma = 0.995;
  int buffer_size = 50000;
  int batch_size = 1024;
  std::int64_t learning_starts = 0;
  int train_freq = 1;                       // train every `train_freq` units ...
  TrainFrequencyUnit train_freq_unit = TrainFrequencyUnit::episode;  // ... of episodes or steps
  int gradient_steps = -1;                  // per training; -1 = as many as env steps since the last
  int target_update_interval = 1000;        // env steps between target updates
  double tau = 1.0;                         // 1 = hard copy, < 1 = Polyak averaging
  double exploration_initial_eps = 0.17787752200089602;
  double exploration_final_eps = 0.17787752200089602;
  double exploration_fraction = 0.1;        // of total_timesteps, linear decay initial -> final
  double max_grad_norm = 10.0;
  bool double_dqn = false;
  // The paper's SB3 version stored episodes ended by the 800-step limit as terminal (no bootstrap).
  bool time_limit_as_terminal = true;
  std::int64_t total_timesteps = 150000;
  int threads = 0;                          // 0 = auto (2 shards for batches >= 256, else 1)
  // Cache the target network's Q(s') per replay slot between target copies (exact; tau = 1 only).
  bool target_cache = true;
  // last.pb is rewritten at the first episode end after every this many steps (and at the end).
  int checkpoint_every_steps = 5000;

  double epsilon(std::int64_t step) const;  // SB3's linear schedule
  int resolved_threads() const;
};

using EvalConfig = experiment::EvalProtocol;  // `eval:` with target_score and stop_at_target

struct RunConfig {
  std::uint64_t seed = 1;
  sim::Parameters model{};
  sim::TaskConfig task{};
  env::EnvironmentSpec env{};  // endpoint, action_noise_percent, timeout_ms (+ model, task, seed)
  EvalConfig eval{};
  // eval.selection (keys as in a `robustness --grid` file, or that file's path, whose plants the
  // configuration as used then holds): at every evaluation the network is also
  // scored on these plants, and best.pb is the network with the best worst score over them (the
  // configured plant included) instead of the best score on the configured plant. Unset: off.
  std::optional<experiment::RobustnessGrid> selection;
  DqnConfig dqn{};
  std::string yaml;            // the whole configuration as used (after --set), for the run folder
};

// Reads and validates every section; throws base::ConfigError naming the key and `source`.
RunConfig read_run_config(const YAML::Node& root, const std::string& source);

}  // namespace pendulum::dqn
