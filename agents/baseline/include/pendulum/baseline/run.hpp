#pragma once
// The baseline as a program: its configuration file, the paper's evaluation protocol, and the
// run-folder files shared with the RL agents (inference.csv, summary.json, trajectories), all
// from agents/experiment.
#include <atomic>
#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

#include "pendulum/baseline/controller.hpp"
#include "pendulum/env/make_environment.hpp"
#include "pendulum/experiment/protocol.hpp"
#include "pendulum/experiment/run_folder.hpp"

namespace pendulum::baseline {

using EvalProtocol = experiment::EvalProtocol;

struct RunConfig {
  std::uint64_t seed = 1;
  env::EnvironmentSpec env;  // parameters, task, endpoint, action noise, timeout
  EvalProtocol eval;
  Settings settings;
};

// Reads the agent YAML layout (seed, model, task, env, eval, baseline) strictly; every error is
// a base::ConfigError naming the file and the key.
RunConfig read_run_config(const std::filesystem::path& file, const std::vector<std::string>& overrides);

struct EvalResult : experiment::EvalResult {
  std::vector<int> balance_steps;  // per episode: steps spent under the LQR
};

// Runs the protocol (docs/evaluation.md); rows of every step go to `trajectory` when given. Stops
// early (interrupted) when `stop` becomes true. Ends with env.stop(): a real rig is left at 0 V.
EvalResult evaluate(Controller& controller, env::Environment& env, const EvalProtocol& protocol,
                    std::vector<experiment::TrajectoryRow>* trajectory = nullptr,
                    const std::atomic<bool>* stop = nullptr);

experiment::Json summary_json(const EvalResult& r, const Controller& c, double amplitude_V, double wall_s);

}  // namespace pendulum::baseline
