#pragma once
#include <array>

namespace pendulum::sim {

// theta = 0 hanging down, theta = pi upright; wrapped to (-pi, pi] after every step.
struct State {
  double x = 0.0;         // m
  double xdot = 0.0;      // m/s
  double theta = 0.0;     // rad
  double thetadot = 0.0;  // rad/s
  friend bool operator==(const State&, const State&) = default;
};

// Time derivative of State.
struct StateRate {
  double xdot, xddot, thetadot, thetaddot;
};

// What agents see (docs/task.md): (x, xdot, cos theta, sin theta, thetadot).
using Observation = std::array<double, 5>;
inline constexpr int kObservationSize = 5;
inline constexpr int kActionCount = 3;  // index 0 = -U, 1 = 0 V, 2 = +U (as the authors' code)

inline constexpr double action_sign(int action_index) { return double(action_index - 1); }

double wrap_angle(double theta);  // to (-pi, pi]

}  // namespace pendulum::sim
