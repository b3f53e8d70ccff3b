#pragma once
// `pendulum-dqn train`: the DQN of algorithm.hpp in episodes, with the evaluation
// protocol of docs/evaluation.md, writing a run folder
// (agents/experiment: config.yaml, plant.yaml, learning.csv, inference.csv, best.pb, last.pb,
// train.log, summary.json).
#include <atomic>
#include <cstdint>
#include <filesystem>
#include <functional>
#include <optional>

#include "pendulum/dqn/config.hpp"
#include "pendulum/experiment/protocol.hpp"
#include "pendulum/nn/mlp.hpp"

namespace pendulum::dqn {

struct TrainOptions {
  RunConfig config;
  std::filesystem::path run_dir;
  bool resume = false;                 // continue run_dir from its last.pb
  // Stop (as if interrupted) at the first episode end at or after this many steps; < 0 = never.
  std::int64_t stop_after_steps = -1;
  bool echo_log = true;                // train.log lines also on stderr (plus a progress line on a terminal)
  const std::atomic<bool>* interrupt = nullptr;  // set by a signal handler: stop at episode end
  // Observers for tests: called right after each target update, with the env step and the
  // online and target parameter vectors.
  std::function<void(std::int64_t step, const nn::Vector& online, const nn::Vector& target)> on_target_update;
};

struct TrainResult {
  bool complete = false;               // summary.json written
  double best_score = 0.0;
  std::int64_t best_step = -1;
  std::int64_t total_steps = 0;
  std::int64_t episodes = 0;
  double wall_s = 0.0;
  // best.pb's experiment::check_rest_start (also in summary.json); none without best.pb (no
  // evaluation ran).
  std::optional<experiment::RestCheck> best_rest;
};

// Throws base::ConfigError / std::runtime_error with a message naming the file at fault.
TrainResult train(const TrainOptions& options);

}  // namespace pendulum::dqn
