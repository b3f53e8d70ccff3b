#include "pendulum/sim/model.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <stdexcept>

namespace pendulum::sim {
namespace {

using Vec = std::array<double, 4>;  // x, xdot, theta, thetadot

// tanh rounds to exactly ±1 in double for |u| > 19.1, so skipping the call there is exact (most
// of the time the cart is moving). Inside, expm1 gives tanh to a few ulp at half the cost of
// std::tanh, which matters: the integrator evaluates this ~80 times per step.
inline double dry_tanh(double u) {
  if (std::fabs(u) > 19.5) return std::copysign(1.0, u);
  const double e = std::expm1(2.0 * u);
  return e / (e + 2.0);
}

inline double force_of(const Parameters& p, double xdot, double voltage, double force_noise) {
  double f = p.M_cart * (-xdot * p.inv_tau - p.f_c * dry_tanh(p.dry_sharpness * xdot));
  if (voltage != 0.0) f += p.M_cart * (-p.f_d + p.kU_over_tau * voltage);
  return f + force_noise * std::fabs(f);
}

// The right-hand side with everything that is constant over one dt folded in (the voltage is
// held), since the adaptive integrator calls it ~80 times per step.
struct HeldRhs {
  double inv_tau, dry, sharp, drive, noise, M, ml, mg, m, omega2, inv_l, k_nu;
  HeldRhs(const Parameters& p, double voltage, double force_noise)
      : inv_tau(p.inv_tau), dry(p.f_c), sharp(p.dry_sharpness),
        drive(voltage != 0.0 ? -p.f_d + p.kU_over_tau * voltage : 0.0), noise(force_noise),
        M(p.M_cart), ml(p.m_pole * p.length()), mg(p.m_pole * p.g), m(p.m_pole),
        omega2(p.omega * p.omega), inv_l(1.0 / p.length()), k_nu(p.k_nu) {}
  Vec operator()(const Vec& y) const {
    double f = M * (-y[1] * inv_tau - dry * dry_tanh(sharp * y[1]) + drive);
    if (noise != 0.0) f += noise * std::fabs(f);
    const double sn = std::sin(y[2]), cs = std::cos(y[2]);
    const double xddot = (f + ml * y[3] * y[3] * sn + mg * sn * cs) / (M + m * sn * sn);
    return {y[1], xddot, y[3], -omega2 * sn - xddot * inv_l * cs - k_nu * y[3]};
  }
};

// Dormand-Prince 5(4) tableau (Dormand & Prince 1980), FSAL.
constexpr double a21 = 1.0 / 5;
constexpr double a31 = 3.0 / 40, a32 = 9.0 / 40;
constexpr double a41 = 44.0 / 45, a42 = -56.0 / 15, a43 = 32.0 / 9;
constexpr double a51 = 19372.0 / 6561, a52 = -25360.0 / 2187, a53 = 64448.0 / 6561,
                 a54 = -212.0 / 729;
constexpr double a61 = 9017.0 / 3168, a62 = -355.0 / 33, a63 = 46732.0 / 5247, a64 = 49.0 / 176,
                 a65 = -5103.0 / 18656;
constexpr double b1 = 35.0 / 384, b3 = 500.0 / 1113, b4 = 125.0 / 192, b5 = -2187.0 / 6784,
                 b6 = 11.0 / 84;
constexpr double e1 = 71.0 / 57600, e3 = -71.0 / 16695, e4 = 71.0 / 1920, e5 = -17253.0 / 339200,
                 e6 = 22.0 / 525, e7 = -1.0 / 40;

}  // namespace

double cart_force(const Parameters& p, double xdot, double voltage) {
  return force_of(p, xdot, voltage, 0.0);
}

StateRate rate(const Parameters& p, const State& s, double force) {
  const double sn = std::sin(s.theta), cs = std::cos(s.theta);
  const double l = p.length();
  const double xddot = (force + p.m_pole * l * s.thetadot * s.thetadot * sn + p.m_pole * p.g * sn * cs) /
                       (p.M_cart + p.m_pole * sn * sn);
  const double thetaddot = -p.omega * p.omega * sn - (xddot / l) * cs - p.k_nu * s.thetadot;
  return {s.xdot, xddot, s.thetadot, thetaddot};
}

Simulator::Simulator(const Parameters& p, IntegratorTolerance tol) : p_(p), tol_(tol) {
  validate(p_);
  if (!(tol_.abs > 0.0) || !(tol_.rel >= 0.0) || !std::isfinite(tol_.abs + tol_.rel))
    throw std::invalid_argument("integrator tolerance must be positive");
}

State Simulator::step(const State& s, double voltage, double force_noise, StepStats* stats) const {
  // One test for all six: a NaN or an infinity makes the sum non-finite (so does a sum that
  // overflows, which only a state far outside any physical range can reach: refused as well).
  if (!std::isfinite(s.x + s.xdot + s.theta + s.thetadot + voltage + force_noise))
    throw std::invalid_argument("Simulator::step: state, voltage and noise must be finite");
  State next = p_.model == ModelKind::full ? step_full(s, voltage, force_noise, stats)
                                           : step_basic(s, voltage, force_noise);
  next.theta = wrap_angle(next.theta);
  return next;
}

// The idealised model of Fig. 4a/b, exactly as the authors integrated it: one semi-implicit
// Euler step per dt, both accelerations from the state at the start of the step.
State Simulator::step_basic(const State& s, double voltage, double force_noise) const {
  const double dt = p_.dt;
  const StateRate r = rate(p_, s, force_of(p_, s.xdot, voltage, force_noise));
  State n = s;
  n.xdot += dt * r.xddot;
  n.x += dt * n.xdot;
  n.thetadot += dt * r.thetaddot;
  n.theta += dt * n.thetadot;
  return n;
}

// Why an adaptive explicit Dormand-Prince 5(4) rather than fixed-step RK4 or an implicit method:
// the tanh(1000 xdot) dry friction is stiff (|J| ~ 1.2e3 1/s) only while |xdot| < ~20 mm/s and
// switches sharply when xdot crosses zero. Error control puts small sub-steps exactly there and
// takes the whole 50 ms in a few sub-steps elsewhere; fixed-step RK4 must use the worst-case step
// everywhere and still errs by 3e-5 at 0.25 ms. The tolerances are set so that one 50 ms step
// matches the authors' LSODA solution to < 1e-7 in every component (tests/sim).
State Simulator::step_full(const State& s, double voltage, double force_noise, StepStats* stats) const {
  Vec y{s.x, s.xdot, s.theta, s.thetadot};
  const double T = p_.dt;
  const HeldRhs rhs(p_, voltage, force_noise);
  Vec k1 = rhs(y);
  int evaluations = 1, accepted = 0, rejected = 0;

  // First sub-step from the local stiffness: the dry friction's slope plus the relaxation.
  const double th = std::tanh(p_.dry_sharpness * s.xdot);
  const double stiffness = p_.inv_tau + p_.dry_sharpness * p_.f_c * (1.0 - th * th) + p_.omega +
                           std::fabs(s.thetadot);
  double h = std::min(T, 2.5 / stiffness);
  constexpr double kLogErrFloor = -9.210340371976184;  // log(1e-4), Hairer's floor
  double t = 0.0, log_err_previous = kLogErrFloor;
  bool rejected_last = false;
  constexpr int kMaxSubsteps = 100000;
  constexpr double kBeta = 0.04, kAlpha = 0.2 - 0.75 * kBeta;

  while (t < T) {
    const bool last = t + h >= T * (1.0 - 1e-12);
    if (last) h = T - t;
    Vec y2, y3, y4, y5, y6, y7;
    for (int i = 0; i < 4; ++i) y2[i] = y[i] + h * a21 * k1[i];
    const Vec k2 = rhs(y2);
    for (int i = 0; i < 4; ++i) y3[i] = y[i] + h * (a31 * k1[i] + a32 * k2[i]);
    const Vec k3 = rhs(y3);
    for (int i = 0; i < 4; ++i) y4[i] = y[i] + h * (a41 * k1[i] + a42 * k2[i] + a43 * k3[i]);
    const Vec k4 = rhs(y4);
    for (int i = 0; i < 4; ++i)
      y5[i] = y[i] + h * (a51 * k1[i] + a52 * k2[i] + a53 * k3[i] + a54 * k4[i]);
    const Vec k5 = rhs(y5);
    for (int i = 0; i < 4; ++i)
      y6[i] = y[i] + h * (a61 * k1[i] + a62 * k2[i] + a63 * k3[i] + a64 * k4[i] + a65 * k5[i]);
    const Vec k6 = rhs(y6);
    for (int i = 0; i < 4; ++i)
      y7[i] = y[i] + h * (b1 * k1[i] + b3 * k3[i] + b4 * k4[i] + b5 * k5[i] + b6 * k6[i]);
    const Vec k7 = rhs(y7);
    evaluations += 6;

    double err = 0.0;
    for (int i = 0; i < 4; ++i) {
      const double e = h * (e1 * k1[i] + e3 * k3[i] + e4 * k4[i] + e5 * k5[i] + e6 * k6[i] + e7 * k7[i]);
      const double scale = tol_.abs + tol_.rel * std::max(std::fabs(y[i]), std::fabs(y7[i]));
      err = std::max(err, std::fabs(e) / scale);
    }
    const bool give_up = accepted + rejected >= kMaxSubsteps;  // never hang a control loop
    if (err <= 1.0 || give_up) {
      t = last ? T : t + h;
      y = y7;
      k1 = k7;
      ++accepted;
      if (give_up) break;
      // PI step-size control (Hairer & Wanner's DOPRI5): the integral term damps the
      // accept/reject oscillation where the step is limited by stability, not accuracy.
      const double log_err = std::log(std::max(err, 1e-10));
      const double grow = std::clamp(0.9 * std::exp(kBeta * log_err_previous - kAlpha * log_err), 0.2, 5.0);
      log_err_previous = std::max(log_err, kLogErrFloor);
      h *= rejected_last ? std::min(1.0, grow) : grow;
      rejected_last = false;
    } else {
      ++rejected;
      rejected_last = true;
      h *= std::isfinite(err) ? std::max(0.2, 0.9 * std::pow(err, -kAlpha)) : 0.1;
    }
  }
  if (stats) *stats = {evaluations, accepted, rejected};
  return {y[0], y[1], y[2], y[3]};
}

double energy(const Parameters& p, const State& s) {
  const double l = p.length();
  const double c = std::cos(s.theta);
  const double kinetic = 0.5 * p.M_cart * s.xdot * s.xdot +
                         0.5 * p.m_pole *
                             (s.xdot * s.xdot + 2.0 * l * s.xdot * s.thetadot * c +
                              l * l * s.thetadot * s.thetadot);
  return kinetic + p.m_pole * p.g * l * (1.0 - c);
}

double wrap_angle(double theta) {
  constexpr double kPi = 3.14159265358979323846, kTwoPi = 2.0 * kPi;
  if (theta > -kPi && theta <= kPi) return theta;
  return theta - kTwoPi * std::ceil((theta - kPi) / kTwoPi);
}

}  // namespace pendulum::sim
