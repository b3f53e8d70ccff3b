#pragma once
// The agent's configuration file (the layout every agent shares: seed, model, task, env, eval,
// plus the `qlearning:` section). Every error names the file and the key.
#include <yaml-cpp/yaml.h>

#include <array>
#include <cstdint>
#include <string>

#include "pendulum/env/make_environment.hpp"
#include "pendulum/experiment/protocol.hpp"
#include "pendulum/qlearn/grid.hpp"
#include "pendulum/sim/parameters.hpp"
#include "pendulum/sim/task.hpp"

namespace pendulum::qlearn {

// `qlearning:` — names as in the paper (Israilov et al. 2023, §4).
struct QLearningSettings {
  std::array<int, kDims> bins{10, 10, 10, 10, 10};         // n edges per dimension (n+1 cells)
  std::array<double, kDims> limits{0.36, 1.0, 1.0, 1.0, 12.0};  // x defaults to task.x_max
  double alpha = 0.1;
  double gamma = 0.99;
  std::uint64_t episodes = 1000;        // planned episodes; sets the epsilon schedule's d
  std::uint64_t total_steps = 0;          // stop at the first episode end past this (0: no cap)
  double epsilon_min = 0.1;
  double epsilon_decay_fraction = 0.1;  // d = episodes * this (the paper: episodes / 10)
  bool bootstrap_terminal = true;       // the authors' code bootstrapped terminal transitions too
  double memory_limit_mb = 4096;        // refuse a Q-table larger than this
  std::uint64_t checkpoint_every_steps = 0;  // 0: only at the end (and on interruption)
  std::uint64_t log_every_episodes = 1;  // learning.csv: one row per block of this many episodes
  bool save_best = true;                 // keep qtable_best.bin, the best-scoring table

  double epsilon_d() const { return double(episodes) * epsilon_decay_fraction; }
};

struct RunConfig {
  std::uint64_t seed = 1;
  sim::Parameters model{};
  sim::TaskConfig task{};
  env::EnvironmentSpec env{};  // parameters, task and seed filled from the sections above
  experiment::EvalProtocol eval{};  // `eval:` with per_decade
  QLearningSettings q{};
};

// Reads and validates a whole configuration (throws base::ConfigError naming file and key).
RunConfig read_run_config(const YAML::Node& root, const std::string& source);

// The Q-table the settings describe; throws ConfigError if the grid is bad or over the limit.
Grid make_grid(const RunConfig& c, const std::string& source);

}  // namespace pendulum::qlearn
