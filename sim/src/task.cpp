#include "pendulum/sim/task.hpp"

#include <stdexcept>
#include <string>

namespace pendulum::sim {
namespace {
constexpr double kPi = 3.14159265358979323846;

void refuse(const char* field, double value, const char* why) {
  throw std::invalid_argument("task setting '" + std::string(field) + "' = " + std::to_string(value) +
                              ": " + why);
}
}  // namespace

ResetMode parse_reset_mode(std::string_view name) {
  if (name == "experimental") return ResetMode::experimental;
  if (name == "goal") return ResetMode::goal;
  if (name == "random") return ResetMode::random;
  if (name == "random_theta_thetadot" || name == "random_theta_thetaDot")
    return ResetMode::random_theta_thetadot;
  if (name == "explicit" || name == "explicit_state") return ResetMode::explicit_state;
  throw std::invalid_argument("reset mode '" + std::string(name) +
                              "': expected experimental, goal, random, random_theta_thetadot or explicit");
}

std::string_view to_string(ResetMode mode) {
  switch (mode) {
    case ResetMode::experimental: return "experimental";
    case ResetMode::goal: return "goal";
    case ResetMode::random: return "random";
    case ResetMode::random_theta_thetadot: return "random_theta_thetadot";
    case ResetMode::explicit_state: return "explicit";
  }
  return "?";
}

void validate(const TaskConfig& c) {
  if (c.episode_steps <= 0) refuse("episode_steps", c.episode_steps, "must be > 0");
  if (!(c.x_max > 0.0) || !std::isfinite(c.x_max)) refuse("x_max", c.x_max, "must be a finite number > 0");
  if (!(c.x0 > 0.0) || !std::isfinite(c.x0)) refuse("x0", c.x0, "must be a finite number > 0");
  if (!std::isfinite(c.out_of_track_penalty))
    refuse("out_of_track_penalty", c.out_of_track_penalty, "must be finite");
  if (!(c.thetadot_limit > 0.0)) refuse("thetadot_limit", c.thetadot_limit, "must be > 0 (or off)");
  if (!(c.measurement_noise_sigma_theta >= 0.0) || !std::isfinite(c.measurement_noise_sigma_theta))
    refuse("measurement_noise_sigma_theta", c.measurement_noise_sigma_theta, "must be finite and >= 0");
  const State& s = c.start_state;
  for (double v : {s.x, s.xdot, s.theta, s.thetadot})
    if (!std::isfinite(v)) refuse("start_state", v, "must be finite");
}

StepOutcome evaluate(const TaskConfig& c, const State& next, int step_index) {
  const bool off_track = std::fabs(next.x) > c.x_max;
  const bool spinning = std::fabs(next.thetadot) > c.thetadot_limit;
  double r = reward(c, next.x, std::cos(next.theta));
  if (off_track) r += c.out_of_track_penalty;
  const bool terminated = off_track || spinning;
  return {r, terminated, !terminated && step_index >= c.episode_steps};
}

Observation observe_exact(const State& s) {
  return {s.x, s.xdot, std::cos(s.theta), std::sin(s.theta), s.thetadot};
}

State TaskRandom::initial_state(const TaskConfig& c) {
  std::uniform_real_distribution<double> unit(-1.0, 1.0);
  switch (c.reset_mode) {
    case ResetMode::experimental: return State{};
    case ResetMode::goal: return State{0.0, 0.0, kPi, 0.0};
    case ResetMode::random: {
      const double x = 0.5 * c.x_max * unit(rng_);
      const double xdot = 0.5 * unit(rng_);
      const double theta = kPi * unit(rng_);
      return State{x, xdot, theta, kPi * unit(rng_)};
    }
    case ResetMode::random_theta_thetadot: {
      const double theta = kPi * unit(rng_);
      return State{0.0, 0.0, theta, kPi * unit(rng_)};
    }
    case ResetMode::explicit_state: return c.start_state;
  }
  return State{};
}

// docs/task.md: noise on the observation only (the reward used the exact state), scaled from the
// encoder's angular resolution sigma_theta: velocities as one count per dt, the cart's counts
// 6e-3 m/rad.
Observation TaskRandom::observe(const TaskConfig& c, const State& s, double dt) {
  const double st = c.measurement_noise_sigma_theta;
  if (st == 0.0) return observe_exact(s);
  const double x = s.x + 6e-3 * st * normal_(rng_);
  const double xdot = s.xdot + 6e-3 * st / dt * normal_(rng_);
  const double theta = s.theta + st * normal_(rng_);
  const double thetadot = s.thetadot + st / dt * normal_(rng_);
  return {x, xdot, std::cos(theta), std::sin(theta), thetadot};
}

}  // namespace pendulum::sim
