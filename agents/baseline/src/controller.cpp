#include "pendulum/baseline/controller.hpp"

#include <Eigen/Dense>
#include <unsupported/Eigen/MatrixFunctions>

#include <algorithm>
#include <cmath>
#include <numbers>
#include <stdexcept>
#include <string>

namespace pendulum::baseline {
namespace {

Vector4 derivative(const sim::Parameters& p, const Vector4& e, double voltage) {
  const sim::State s{e(0), e(1), e(2) + std::numbers::pi, e(3)};
  const sim::StateRate r = sim::rate(p, s, sim::cart_force(p, s.xdot, voltage));
  return Vector4(r.xdot, r.xddot, r.thetadot, r.thetaddot);
}

}  // namespace

Linearisation linearise_upright(const sim::Parameters& p) {
  sim::Parameters smooth = p;
  smooth.f_c = 0.0;  // see the header: dry friction is a disturbance to this loop, not a slope
  smooth.f_d = 0.0;  // (its voltage switch would make dF/dV discontinuous at V = 0)
  constexpr double h = 1e-6;
  Linearisation lin;
  for (int j = 0; j < 4; ++j) {
    Vector4 dp = Vector4::Zero(), dm = Vector4::Zero();
    dp(j) = h;
    dm(j) = -h;
    lin.A.col(j) = (derivative(smooth, dp, 0.0) - derivative(smooth, dm, 0.0)) / (2 * h);
  }
  lin.B = (derivative(smooth, Vector4::Zero(), h) - derivative(smooth, Vector4::Zero(), -h)) / (2 * h);
  return lin;
}

DiscreteModel discretise(const Linearisation& lin, double dt) {
  Eigen::Matrix<double, 5, 5> M = Eigen::Matrix<double, 5, 5>::Zero();
  M.topLeftCorner<4, 4>() = lin.A * dt;
  M.topRightCorner<4, 1>() = lin.B * dt;
  const Eigen::Matrix<double, 5, 5> E = M.exp();
  return {E.topLeftCorner<4, 4>(), E.topRightCorner<4, 1>()};
}

Lqr solve_discrete_lqr(const DiscreteModel& m, const Matrix4& Q, double R) {
  if (!(R > 0)) throw std::invalid_argument("LQR: r must be > 0");
  const auto& A = m.A;
  const auto& B = m.B;
  auto riccati = [&](const Matrix4& P) -> Matrix4 {
    const double s = R + B.dot(P * B);
    const Eigen::Matrix<double, 1, 4> BtPA = B.transpose() * P * A;
    return Q + A.transpose() * P * A - BtPA.transpose() * BtPA / s;
  };
  Lqr out;
  Matrix4 P = Q;
  for (out.iterations = 1; out.iterations <= 100000; ++out.iterations) {
    Matrix4 next = riccati(P);
    next = 0.5 * (next + next.transpose());  // keep it symmetric against rounding
    const double change = (next - P).cwiseAbs().maxCoeff();
    P = next;
    if (!std::isfinite(change)) break;
    if (change <= 1e-12 * std::max(1.0, P.cwiseAbs().maxCoeff())) {
      out.P = P;
      out.K = (B.transpose() * P * A) / (R + B.dot(P * B));
      out.riccati_residual = (riccati(P) - P).cwiseAbs().maxCoeff();
      const Matrix4 closed = A - B * out.K;
      out.spectral_radius = closed.eigenvalues().cwiseAbs().maxCoeff();
      return out;
    }
  }
  throw std::runtime_error("LQR: the Riccati iteration did not converge after " +
                           std::to_string(out.iterations - 1) +
                           " iterations (is the linearised model controllable?)");
}

Controller::Controller(const sim::Parameters& p, const Settings& s)
    : s_(s), U_(p.U), omega2_(p.omega * p.omega),
      model_(discretise(linearise_upright(p), p.dt)), Q_(s.q.asDiagonal().toDenseMatrix()),
      lqr_(solve_discrete_lqr(model_, Q_, s.r)) {
  if (s.lookahead < 1 || s.lookahead > 8)
    throw std::invalid_argument("baseline lookahead must be 1..8 steps");
}

int Controller::act(const sim::Observation& obs) {
  const double x = obs[0], xdot = obs[1], theta = std::atan2(obs[3], obs[2]), thetadot = obs[4];
  const double from_upright = sim::wrap_angle(theta - std::numbers::pi);
  if (mode_ == Mode::swing_up && std::fabs(from_upright) < s_.catch_angle &&
      std::fabs(thetadot) < s_.catch_rate)
    mode_ = Mode::balance;
  else if (mode_ == Mode::balance && std::fabs(from_upright) > s_.release_angle)
    mode_ = Mode::swing_up;
  if (mode_ == Mode::balance) return balance_action(Vector4(x, xdot, from_upright, thetadot));
  return swing_action(x, xdot, theta, thetadot);
}

// The LQR's continuous V = -Ke is not available: the three voltages are searched instead, over
// `lookahead` steps of the linear model (3^lookahead sequences) with the LQR's cost-to-go P at the
// end. With one step this is the greedy choice; a few steps see the cart's speed limit coming.
double Controller::plan_cost(const Vector4& e, int depth) const {
  double best = INFINITY;
  for (int a = 0; a < sim::kActionCount; ++a) {
    const double v = sim::action_sign(a) * U_;
    const Vector4 next = model_.A * e + model_.B * v;
    const double stage = s_.r * v * v;
    const double cost = depth <= 1 ? stage + next.dot(lqr_.P * next)
                                   : stage + next.dot(Q_ * next) + plan_cost(next, depth - 1);
    best = std::min(best, cost);
  }
  return best;
}

int Controller::balance_action(const Vector4& e) const {
  int best = 1;
  double best_cost = INFINITY;
  for (int a = 0; a < sim::kActionCount; ++a) {
    const double v = sim::action_sign(a) * U_;
    const Vector4 next = model_.A * e + model_.B * v;
    const double cost = s_.r * v * v + (s_.lookahead <= 1 ? next.dot(lqr_.P * next)
                                                          : next.dot(Q_ * next) +
                                                                plan_cost(next, s_.lookahead - 1));
    if (cost < best_cost) {
      best_cost = cost;
      best = a;
    }
  }
  return best;
}

// Energy pumping (Astrom & Furuta) for a cart whose voltage sets its velocity (tau = 48 ms):
// the pendulum's energy grows with -xddot thetadot cos(theta), and a velocity command
// proportional to -sin(theta) gives exactly that acceleration. The pump fades out near the
// upright energy E_up = 2 omega^2 (per m l^2) and reverses above it.
int Controller::swing_action(double x, double xdot, double theta, double thetadot) const {
  const double E_up = 2.0 * omega2_;
  const double E = 0.5 * thetadot * thetadot + omega2_ * (1.0 - std::cos(theta));
  double v;
  if (E < s_.kick_energy * E_up) {
    v = x > 0 ? -U_ : U_;  // at rest hanging there is nothing to pump: push towards the centre
  } else {
    const double deficit = std::clamp((E_up - E) / (s_.energy_band * E_up), -1.0, 1.0);
    v = -s_.swing_gain * std::sin(theta) * deficit - s_.centre_x * x - s_.centre_xdot * xdot;
  }
  if (v > 0.5 * U_) return 2;
  if (v < -0.5 * U_) return 0;
  return 1;
}

}  // namespace pendulum::baseline
