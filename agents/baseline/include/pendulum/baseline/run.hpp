#pragma once
// The baseline as a program: its configuration file, the paper's evaluation protocol, and the
// run-folder files shared with the RL agents (inference.csv, summary.json, trajectories).
#include <atomic>
#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

#include "pendulum/baseline/controller.hpp"
#include "pendulum/env/make_environment.hpp"

namespace pendulum::baseline {

// paper.md §3: greedy episodes from theta0 = linspace(first, last, episodes), at rest, x = 0.
struct EvalProtocol {
  int every_steps = 5000;  // read for the shared layout; nothing is trained here
  double theta0_first_deg = 10.0;
  double theta0_last_deg = -10.0;
  int episodes = 10;
  std::vector<double> start_angles() const;  // rad
};

struct RunConfig {
  std::uint64_t seed = 1;
  env::EnvironmentSpec env;  // parameters, task, endpoint, action noise, timeout
  EvalProtocol eval;
  Settings settings;
};

// Reads the agent YAML layout (seed, model, task, env, eval, baseline) strictly; every error is
// an agents::ConfigError naming the file and the key.
RunConfig read_run_config(const std::filesystem::path& file, const std::vector<std::string>& overrides);

struct TrajectoryRow {
  int episode_index;
  double theta0;
  int step;  // 0 = the start state (action -1), k = after the k-th action
  double t, x, xdot, theta, thetadot;
  int action;
  double voltage, reward;
};

struct EpisodeResult {
  int episode_index;
  double theta0;
  double normalised_return;  // return / task.episode_steps
  int length;
  int balance_steps;         // steps spent under the LQR
};

struct EvalResult {
  std::vector<EpisodeResult> episodes;
  double score = 0;          // mean normalised return
  bool interrupted = false;
};

// Runs the protocol; rows of every step go to `trajectory` when given. Stops early (interrupted)
// when `stop` becomes true. Ends with a 0 V command so that a real rig is left at rest.
EvalResult evaluate(Controller& controller, sim::Environment& env, const EvalProtocol& protocol,
                    std::vector<TrajectoryRow>* trajectory = nullptr,
                    const std::atomic<bool>* stop = nullptr);

void write_inference_csv(const std::filesystem::path& path, const EvalResult& r);
void write_trajectory_csv(const std::filesystem::path& path, const std::vector<TrajectoryRow>& rows);
std::string summary_json(const EvalResult& r, const Controller& c, double wall_s);

}  // namespace pendulum::baseline
