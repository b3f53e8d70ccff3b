#pragma once
// The right-hand side of docs/model.md and its integrators. No I/O, no allocation.
#include "pendulum/sim/parameters.hpp"
#include "pendulum/sim/state.hpp"

#include <cmath>
#include <string_view>

namespace pendulum::sim {

// sin and cos of one angle, within about 1 ulp of std::sin/std::cos (not always the same bits), at
// lower latency: every right-hand side of the integrator and every step of the basic model takes one
// (the agents' fast twin too, so that it agrees with sim to the bit). The task's observation and
// reward keep std::sin/std::cos, which clients in other languages reproduce exactly.
// Range reduction by the nearest multiple of pi/2 (exact for the angles the model sees, |theta| up
// to a few turns), then the Taylor series to x^15 / x^16 on [-pi/4, pi/4] (truncation < 5e-17).
struct SinCos {
  double sin, cos;
};
inline SinCos sin_cos(double theta) {
  if (!(std::fabs(theta) < 64.0)) return {std::sin(theta), std::cos(theta)};
  constexpr double kTwoOverPi = 0.63661977236758134308, kPiOver2Hi = 1.5707963267948966192,
                   kPiOver2Lo = 6.123233995736766036e-17;
  const double k = std::nearbyint(theta * kTwoOverPi);
  const double r = std::fma(-k, kPiOver2Lo, std::fma(-k, kPiOver2Hi, theta));
  // Both series in powers of z = r^2, evaluated in a tree (Estrin) rather than a chain (Horner):
  // the latency of this function is on the critical path of every step.
  const double z = r * r, z2 = z * z, z4 = z2 * z2;
  constexpr double s1 = -1.0 / 6, s2 = 1.0 / 120, s3 = -1.0 / 5040, s4 = 1.0 / 362880,
                   s5 = -1.0 / 39916800, s6 = 1.0 / 6227020800, s7 = -1.0 / 1307674368000;
  constexpr double c2 = 1.0 / 24, c3 = -1.0 / 720, c4 = 1.0 / 40320, c5 = -1.0 / 3628800,
                   c6 = 1.0 / 479001600, c7 = -1.0 / 87178291200, c8 = 1.0 / 20922789888000;
  const double sp = r + r * z * ((s1 + z * s2) + z2 * (s3 + z * s4) + z4 * ((s5 + z * s6) + z2 * s7));
  const double cp = (1.0 - 0.5 * z) + z2 * ((c2 + z * c3) + z2 * (c4 + z * c5) + z4 * ((c6 + z * c7) + z2 * c8));
  const long q = static_cast<long>(k);
  const double sn = (q & 1) ? cp : sp, cs = (q & 1) ? sp : cp;
  return {(q & 2) ? -sn : sn, ((q + 1) & 2) ? -cs : cs};
}

namespace detail {
// tanh rounds to exactly ±1 in double for |u| > 19.1, so skipping the call there is exact (most
// of the time the cart is moving). Inside, expm1 gives tanh to a few ulp at half the cost of
// std::tanh, which matters: the integrator evaluates this ~80 times per step.
inline double dry_tanh(double u) {
  if (std::fabs(u) > 19.5) return std::copysign(1.0, u);
  const double e = std::expm1(2.0 * u);
  return e / (e + 2.0);
}

inline double force_of(const Parameters& p, double xdot, double voltage, double force_noise) {
  // Without dry friction (the basic model) skip the tanh: the same number (up to the sign of a
  // zero), at a third of the basic model's step cost.
  const double dry = p.f_c != 0.0 ? p.f_c * dry_tanh(p.dry_sharpness * xdot) : 0.0;
  double f = p.M_cart * (-xdot * p.inv_tau - dry);
  if (voltage != 0.0) f += p.M_cart * (-p.f_d + p.kU_over_tau * voltage);
  return f + force_noise * std::fabs(f);
}
}  // namespace detail

// Cart force [N] before action noise. `voltage` is the applied motor voltage (a*U for the
// discrete actions); the f_d asymmetry acts only while voltage != 0, as in the authors' code.
double cart_force(const Parameters& p, double xdot, double voltage);

// State derivative for a given total cart force [N].
StateRate rate(const Parameters& p, const State& s, double force);

// The integrator of the full model (sim/README.md says why the default is what it is).
enum class Integrator {
  switched,          // Dormand-Prince 8(5,3) outside the dry friction's tanh band and where the cart
                     // may come to rest in it, Verner 6(5) through transits (reversals, breakaways),
                     // each explicit sub-step within reach of the tanh's curvature; Rodas5 (linearly
                     // implicit, order 5(4), exact Jacobian, L-stable) where the friction holds the
                     // cart; the band edge located as an event
  switched_rodas4,   // the previous default: dop853 in the band wherever stable (transits too),
                     // RODAS4 (order 4(3)) where the cart is held
  switched_dopri5,   // an earlier default: Dormand-Prince 5(4) outside the band, RODAS4 all through it
  dormand_prince,    // explicit Dormand-Prince 5(4) everywhere: the first integrator
};
std::string_view to_string(Integrator method);
// "switched" | "switched-rodas4" | "switched-dopri5" | "dormand-prince"; throws std::invalid_argument
Integrator parse_integrator(std::string_view name);

// Error allowed per adaptive sub-step of the full model, |err_i| <= abs + rel * |y_i|, and the
// method. The defaults keep every one-step case of tests/data (stick-slip stress set and reference
// solutions) within 1e-7 of LSODA; see sim/README.md for the figures.
struct IntegratorTolerance {
  double abs = 5e-9;
  double rel = 0.0;
  Integrator method = Integrator::switched;
};
// The earlier integrators at their tolerance, for before/after comparisons: Dormand-Prince 5(4)
// everywhere (fails the stick-slip stress set), and the former switched one.
inline IntegratorTolerance dormand_prince_tolerance() { return {5e-9, 0.0, Integrator::dormand_prince}; }
inline IntegratorTolerance switched_dopri5_tolerance() { return {5e-9, 0.0, Integrator::switched_dopri5}; }
inline IntegratorTolerance switched_rodas4_tolerance() { return {5e-9, 0.0, Integrator::switched_rodas4}; }

struct StepStats {
  int rhs_evaluations = 0;
  int accepted_substeps = 0;
  int rejected_substeps = 0;
};

// What a step of the full model does with the cart, from its velocity before and after in units
// of the dry friction's tanh width (u = dry_sharpness * xdot, |u| < 2 counting as stuck): the kinds
// sim/README.md breaks the integrator's cost down by (bench_sim, pendulum-qlearn bench).
enum class CartStep { outside, reversal, breakaway, stop, held };
inline constexpr int kCartStepKinds = 5;
inline const char* cart_step_name(CartStep k) {
  static const char* const names[kCartStepKinds] = {"outside", "reversal", "breakaway", "stop", "held"};
  return names[int(k)];
}
inline CartStep cart_step(const Parameters& p, double xdot_before, double xdot_after) {
  const double u0 = xdot_before * p.dry_sharpness, u1 = xdot_after * p.dry_sharpness;
  const bool stuck0 = std::fabs(u0) < 2.0, stuck1 = std::fabs(u1) < 2.0;
  if (stuck0 && stuck1) return CartStep::held;
  if (stuck0) return CartStep::breakaway;
  if (stuck1) return CartStep::stop;
  return u0 * u1 < 0.0 ? CartStep::reversal : CartStep::outside;  // no sign change: the band was not crossed
}

// One semi-implicit Euler step of the basic model (docs/model.md) from the state, sin_cos of its
// angle and the cart force: the one implementation behind Simulator's basic model and the
// agents' fast twin (which keeps the sine and cosine of the observation for the next step).
struct BasicModelStep {
  double dt, ml, mg, M, m, omega2, inv_l, k_nu;
  explicit BasicModelStep(const Parameters& p)
      : dt(p.dt), ml(p.m_pole * p.length()), mg(p.m_pole * p.g), M(p.M_cart), m(p.m_pole),
        omega2(p.omega * p.omega), inv_l(1.0 / p.length()), k_nu(p.k_nu) {}
  State operator()(const State& s, SinCos t, double force) const {
    const double xddot = (force + ml * s.thetadot * s.thetadot * t.sin + mg * t.sin * t.cos) /
                         (M + m * t.sin * t.sin);
    const double thetaddot = -omega2 * t.sin - xddot * inv_l * t.cos - k_nu * s.thetadot;
    State n = s;
    n.xdot += dt * xddot;
    n.x += dt * n.xdot;
    n.thetadot += dt * thetaddot;
    n.theta += dt * n.thetadot;
    return n;
  }
};

// Advances one dt with the voltage held (zero-order hold). `force_noise` multiplies |F| and is
// added to F (action noise, docs/task.md: pass sigma/100 * N(0,1), constant over the step).
// The full model is integrated adaptively (IntegratorTolerance); the basic model takes one
// semi-implicit Euler step.
class Simulator {
 public:
  explicit Simulator(const Parameters& p, IntegratorTolerance tol = {});
  const Parameters& parameters() const { return p_; }
  const IntegratorTolerance& tolerance() const { return tol_; }
  State step(const State& s, double voltage, double force_noise = 0.0,
             StepStats* stats = nullptr) const {
    // One test for all six: a NaN or an infinity makes the sum non-finite (so does a sum that
    // overflows, which only a state far outside any physical range can reach: refused as well).
    if (!std::isfinite(s.x + s.xdot + s.theta + s.thetadot + voltage + force_noise)) refuse_non_finite();
    if (p_.model != ModelKind::basic) return step_full(s, voltage, force_noise, stats);
    // The idealised model of Fig. 4a/b, exactly as the authors integrated it: one semi-implicit
    // Euler step per dt. Inline, because a call would pass the state through memory, which took a
    // quarter of this step's time.
    State next = basic_(s, sin_cos(s.theta), detail::force_of(p_, s.xdot, voltage, force_noise));
    constexpr double kPi = 3.14159265358979323846;
    if (!(next.theta > -kPi && next.theta <= kPi)) next.theta = wrap_angle(next.theta);
    return next;
  }

 private:
  [[noreturn]] static void refuse_non_finite();
  State step_full(const State& s, double voltage, double force_noise, StepStats* stats) const;
  State step_switched(const State& s, double voltage, double force_noise, StepStats* stats) const;
  State step_dormand_prince(const State& s, double voltage, double force_noise, StepStats* stats) const;
  Parameters p_;
  IntegratorTolerance tol_;
  BasicModelStep basic_;
};

// Mechanical energy [J] of the pendulum and cart (zero hanging at rest).
double energy(const Parameters& p, const State& s);

}  // namespace pendulum::sim
