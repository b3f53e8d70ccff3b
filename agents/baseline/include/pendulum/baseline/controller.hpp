#pragma once
// The model-based baseline of the original rig's examples: energy-based swing-up, then a
// discrete-time LQR about the upright position (theta = pi). The LQR is computed here from the
// linearised sim/ model (never hard-coded), and acts through the same three actions as the RL
// agents (0 = -U, 1 = 0 V, 2 = +U), so that both are scored by the same protocol.
#include <Eigen/Core>

#include "pendulum/sim/model.hpp"
#include "pendulum/sim/state.hpp"

namespace pendulum::baseline {

using Matrix4 = Eigen::Matrix<double, 4, 4>;
using Vector4 = Eigen::Matrix<double, 4, 1>;
using Gain = Eigen::Matrix<double, 1, 4>;

// d(error state)/dt = A e + B V about the upright equilibrium, e = (x, xdot, theta - pi, thetadot),
// V the motor voltage. Dry friction is left out: tanh(1000 xdot) has slope 1.2e3 1/s at xdot = 0,
// which would linearise the cart as stuck; it acts on the loop as a bounded disturbance instead.
struct Linearisation {
  Matrix4 A;
  Vector4 B;
};
// Central differences of sim::rate (through sim::cart_force) at the upright equilibrium.
Linearisation linearise_upright(const sim::Parameters& p);

// Zero-order hold over dt (the agent period): exact, through the augmented matrix exponential.
struct DiscreteModel {
  Matrix4 A;
  Vector4 B;
};
DiscreteModel discretise(const Linearisation& lin, double dt);

// Infinite-horizon discrete LQR: cost sum e'Qe + R V^2. P solves the discrete algebraic Riccati
// equation (by fixed-point iteration); K = (R + B'PB)^-1 B'PA, so V = -K e.
struct Lqr {
  Gain K;
  Matrix4 P;
  int iterations = 0;
  double riccati_residual = 0.0;   // max |P - (Q + A'PA - A'PB (R + B'PB)^-1 B'PA)|
  double spectral_radius = 0.0;    // of A - BK: < 1 means the closed loop is stable
};
// Throws std::runtime_error if the iteration does not converge (an uncontrollable model).
Lqr solve_discrete_lqr(const DiscreteModel& m, const Matrix4& Q, double R);

// The controller's tuning; the LQR gains are derived from q and r, the rest shapes the swing-up.
struct Settings {
  Vector4 q = (Vector4() << 20.0, 1.0, 100.0, 1.0).finished();  // on (x, xdot, theta-pi, thetadot)
  double r = 0.01;                  // 1/V^2
  double swing_gain = 30.0;         // V per unit sin(theta): cart-velocity command of the pump
  double energy_band = 0.1;         // fraction of E_up over which the pump fades out
  double centre_x = 15.0;           // V/m, keeps the cart near x = 0 while swinging
  double centre_xdot = 2.0;         // V/(m/s)
  double kick_energy = 0.02;        // below this fraction of E_up the pump has nothing to work on
  double catch_angle = 0.5;         // rad from upright: hand over to the LQR inside this
  double catch_rate = 6.0;          // rad/s: ... and below this angular rate
  double release_angle = 1.0;       // rad from upright: back to swinging beyond this
  int lookahead = 1;                // steps searched over the three voltages when balancing
};

enum class Mode { swing_up, balance };

class Controller {
 public:
  Controller(const sim::Parameters& p, const Settings& s);
  // The action for an observation (x, xdot, cos theta, sin theta, thetadot). No allocation.
  int act(const sim::Observation& obs);
  void reset() { mode_ = Mode::swing_up; }
  Mode mode() const { return mode_; }
  const Lqr& lqr() const { return lqr_; }
  const DiscreteModel& model() const { return model_; }
  double amplitude() const { return U_; }

 private:
  int balance_action(const Vector4& e) const;
  double plan_cost(const Vector4& e, int depth) const;
  int swing_action(double x, double xdot, double theta, double thetadot) const;
  Settings s_;
  double U_;
  double omega2_;
  DiscreteModel model_;
  Matrix4 Q_;
  Lqr lqr_;
  Mode mode_ = Mode::swing_up;
};

}  // namespace pendulum::baseline
