#pragma once
// The swing-up task of docs/task.md: reward, termination, resets, measurement noise. It is separate
// from the physics because the real rig poses the same task.
#include <cmath>
#include <cstdint>
#include <limits>
#include <optional>
#include <random>
#include <string_view>

#include "pendulum/sim/state.hpp"

namespace pendulum::sim {

enum class ResetMode {
  experimental,           // at rest, hanging, x = 0 (the paper's training reset)
  goal,                   // at rest, upright, x = 0
  random,                 // x ~ U(±x_max/2), xdot ~ U(±0.5), theta ~ U(-pi, pi], thetadot ~ U(±pi)
  random_theta_thetadot,  // x = xdot = 0, theta ~ U(-pi, pi], thetadot ~ U(±pi)
  explicit_state,         // TaskConfig::start_state
};
ResetMode parse_reset_mode(std::string_view name);  // throws std::invalid_argument
std::string_view to_string(ResetMode mode);

struct TaskConfig {
  int episode_steps = 800;
  double x_max = 0.36;                        // m, track limit (the code's value)
  double x0 = 0.6324555320336759;             // m, reward position scale sqrt(2/5)
  double out_of_track_penalty = -400.0;       // added to the step reward when |x| > x_max
  // rad/s. The authors' simulations effectively used 100 (their text says 14, their rig used 13):
  // the default, as in the code that made the paper's figures. `off` in YAML disables it.
  double thetadot_limit = 100.0;
  ResetMode reset_mode = ResetMode::experimental;
  State start_state{};                        // for ResetMode::explicit_state
  double measurement_noise_sigma_theta = 0.0; // rad; docs/task.md scaling for the other components
};
void validate(const TaskConfig& c);  // throws std::invalid_argument naming the field

// r = (1 - cos theta)/2 - (x/x0)^2, with x clipped to ±x_max.
inline double reward(const TaskConfig& c, double x, double cos_theta) {
  const double xc = std::fmax(-c.x_max, std::fmin(c.x_max, x));
  const double xs = xc / c.x0;
  return 0.5 * (1.0 - cos_theta) - xs * xs;
}

struct StepOutcome {
  double reward;
  bool terminated;  // left the track or exceeded the thetadot limit: no bootstrap
  bool truncated;   // reached episode_steps
};

// Scores a new state; `step_index` counts from 1 for the first step of an episode.
StepOutcome evaluate(const TaskConfig& c, const State& next, int step_index);

Observation observe_exact(const State& s);

// Everything random in the task, seeded: reset draws and measurement noise.
class TaskRandom {
 public:
  explicit TaskRandom(std::uint64_t seed) : rng_(seed) {}
  State initial_state(const TaskConfig& c);
  Observation observe(const TaskConfig& c, const State& s, double dt);
  std::mt19937_64& engine() { return rng_; }

 private:
  std::mt19937_64 rng_;
  std::normal_distribution<double> normal_{0.0, 1.0};
};

}  // namespace pendulum::sim
