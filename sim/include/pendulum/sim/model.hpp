#pragma once
// The right-hand side of paper.md §1 and its integrators. No I/O, no allocation.
#include "pendulum/sim/parameters.hpp"
#include "pendulum/sim/state.hpp"

namespace pendulum::sim {

// Cart force [N] before action noise. `voltage` is the applied motor voltage (a*U for the
// discrete actions); the f_d asymmetry acts only while voltage != 0, as in the authors' code.
double cart_force(const Parameters& p, double xdot, double voltage);

// State derivative for a given total cart force [N].
StateRate rate(const Parameters& p, const State& s, double force);

// Error allowed per adaptive sub-step of the full model: |err_i| <= abs + rel * |y_i|.
// The default keeps one 50 ms step within 1.4e-8 of the authors' LSODA solution (tests/sim
// require 1e-7) at ~85 right-hand-side evaluations; tighter costs ~+10 evaluations per decade.
struct IntegratorTolerance {
  double abs = 5e-9;
  double rel = 0.0;
};

struct StepStats {
  int rhs_evaluations = 0;
  int accepted_substeps = 0;
  int rejected_substeps = 0;
};

// Advances one dt with the voltage held (zero-order hold). `force_noise` multiplies |F| and is
// added to F (action noise, paper.md §2: pass sigma/100 * N(0,1), constant over the step).
// The full model uses adaptive Dormand-Prince 5(4); the basic model one semi-implicit Euler step.
class Simulator {
 public:
  explicit Simulator(const Parameters& p, IntegratorTolerance tol = {});
  const Parameters& parameters() const { return p_; }
  State step(const State& s, double voltage, double force_noise = 0.0,
             StepStats* stats = nullptr) const;

 private:
  State step_full(const State& s, double voltage, double force_noise, StepStats* stats) const;
  State step_basic(const State& s, double voltage, double force_noise) const;
  Parameters p_;
  IntegratorTolerance tol_;
};

// Mechanical energy [J] of the pendulum and cart (zero hanging at rest).
double energy(const Parameters& p, const State& s);

}  // namespace pendulum::sim
