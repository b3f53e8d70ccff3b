#pragma once
// The robustness report: a policy scored by the evaluation protocol on a grid of plants that are
// not the one it was trained on (docs/robustness.md). Each case changes one thing from the
// configured plant: one parameter by a factor, the action delay, the measurement noise, the start
// angles, or the cart's start position. Agent-independent: a policy is observation -> action.
#include <filesystem>
#include <functional>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "pendulum/base/config.hpp"
#include "pendulum/env/make_environment.hpp"
#include "pendulum/experiment/protocol.hpp"

namespace pendulum::experiment {

struct PlantCase {
  std::string group;  // nominal | parameter | delay | noise | start angle | cart start
  std::string name;   // "omega x0.8", "delay 10 ms", ...
  std::optional<std::pair<std::string, double>> factor;  // parameter, factor on its configured value
  std::optional<double> action_delay_s;                  // s
  std::optional<double> sigma_theta;                     // rad, task.measurement_noise_sigma_theta
  std::optional<std::pair<double, double>> theta0_deg;   // [first, last] of the linspace
  std::optional<double> start_x;                         // m
};

// The grid's description (a YAML file for `robustness --grid`; every key is optional and
// defaults to the grid below):
//   parameters: [M_cart, m_pole, omega, inv_tau, kU_over_tau, f_c, f_d, k_nu]
//   factors: [0.8, 1.2]
//   action_delay_s: [0.005, 0.01, 0.015, 0.02]
//   measurement_noise_sigma_theta: [0.0026, 0.00873, 0.0175]
//   theta0_deg: [[30, 10], [-10, -30]]
//   start_x: [-0.1, 0.1]
struct RobustnessGrid {
  std::vector<std::string> parameters;
  std::vector<double> factors, action_delay_s, sigma_theta, start_x;
  std::vector<std::pair<double, double>> theta0_deg;
  std::vector<PlantCase> cases() const;  // the nominal plant first, then one case per change
};
RobustnessGrid default_robustness_grid();
RobustnessGrid read_robustness_grid(base::ConfigSection section);

struct CaseResult {
  PlantCase plant;
  EvalResult result;
  double min_return = 0.0;
  int short_episodes = 0;  // ended before episode_steps (left the track or spun)
};

using Policy = std::function<int(const sim::Observation&)>;

// The plant and protocol of one case: `nominal` (an in-process twin, not randomised, seeded as the
// agents' evaluations are) and `protocol` changed as the case says; the parameters validated.
std::pair<env::EnvironmentSpec, EvalProtocol> case_plant(const PlantCase& c, const env::EnvironmentSpec& nominal,
                                                         const EvalProtocol& protocol);
// Builds every case's plant once: throws std::invalid_argument naming the case whose plant is
// invalid (e.g. a factor that makes a parameter non-physical, a delay the twin cannot hold).
void check_cases(const std::vector<PlantCase>& cases, const env::EnvironmentSpec& nominal,
                 const EvalProtocol& protocol);
// A case's result from its evaluation (min_return, short_episodes).
CaseResult case_result(const PlantCase& c, EvalResult result, int episode_steps);

// Every case with `policy`: the protocol's episodes, each case on a fresh twin (case_plant). Only
// in-process twins (a daemon's plant cannot be changed from here); throws base::ConfigError otherwise.
// `begin_episode` (if set) runs before every episode (a policy with memory resets it).
std::vector<CaseResult> evaluate_cases(const std::vector<PlantCase>& cases, const env::EnvironmentSpec& nominal,
                                       const EvalProtocol& protocol, const Policy& policy,
                                       const std::function<void()>& begin_episode = {});
inline std::vector<CaseResult> evaluate_grid(const RobustnessGrid& grid, const env::EnvironmentSpec& nominal,
                                             const EvalProtocol& protocol, const Policy& policy,
                                             const std::function<void()>& begin_episode = {}) {
  return evaluate_cases(grid.cases(), nominal, protocol, policy, begin_episode);
}

// A checkpoint's embedded configuration, for using its policy (eval, run, robustness): without the
// keys only training reads (model.randomize, eval.selection), so that a policy trained on drawn
// plants runs on one plant, a daemon's included.
void drop_training_only_keys(YAML::Node& root);

// robustness.csv (group,plant,score,min_return,short_episodes,episodes) and a Markdown table,
// followed by `note` (a paragraph, e.g. the policy's describe(RestCheck)) if given.
std::string robustness_csv(const std::vector<CaseResult>& results);
std::string robustness_markdown(const std::vector<CaseResult>& results, const std::string& title,
                                const std::string& note = "");
// `dir`/robustness.csv and `dir`/robustness.md (created if missing), written atomically; returns
// the Markdown (for the command's output).
std::string write_robustness_report(const std::filesystem::path& dir, const std::vector<CaseResult>& results,
                                    const std::string& title, const std::string& note = "");
// The grid of `--grid FILE` (read strictly, errors name the file), or the default one.
RobustnessGrid load_robustness_grid(const std::string& file);

}  // namespace pendulum::experiment
