#pragma once
// The right-hand side of docs/model.md and its integrators. No I/O, no allocation.
#include "pendulum/sim/parameters.hpp"
#include "pendulum/sim/state.hpp"

#include <string_view>

namespace pendulum::sim {

// Cart force [N] before action noise. `voltage` is the applied motor voltage (a*U for the
// discrete actions); the f_d asymmetry acts only while voltage != 0, as in the authors' code.
double cart_force(const Parameters& p, double xdot, double voltage);

// State derivative for a given total cart force [N].
StateRate rate(const Parameters& p, const State& s, double force);

// The integrator of the full model (sim/README.md says why the default is what it is).
enum class Integrator {
  switched,        // Dormand-Prince 5(4) where the dry friction is saturated (smooth, non-stiff),
                   // RODAS4 (linearly implicit, exact Jacobian, L-stable) inside its tanh band,
                   // the band edge located as an event
  dormand_prince,  // explicit Dormand-Prince 5(4) everywhere: the former default, for comparisons
};
std::string_view to_string(Integrator method);
Integrator parse_integrator(std::string_view name);  // "switched" | "dormand-prince"; throws

// Error allowed per adaptive sub-step of the full model, |err_i| <= abs + rel * |y_i|, and the
// method. The defaults keep every one-step case of tests/data (stick-slip stress set and reference
// solutions) within 1e-7 of LSODA; see sim/README.md for the figures.
struct IntegratorTolerance {
  double abs = 5e-9;
  double rel = 0.0;
  Integrator method = Integrator::switched;
};
// The former default: Dormand-Prince at absolute 5e-9 (for before/after comparisons).
inline IntegratorTolerance dormand_prince_tolerance() { return {5e-9, 0.0, Integrator::dormand_prince}; }

struct StepStats {
  int rhs_evaluations = 0;
  int accepted_substeps = 0;
  int rejected_substeps = 0;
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
             StepStats* stats = nullptr) const;

 private:
  State step_switched(const State& s, double voltage, double force_noise, StepStats* stats) const;
  State step_dormand_prince(const State& s, double voltage, double force_noise, StepStats* stats) const;
  State step_basic(const State& s, double voltage, double force_noise) const;
  Parameters p_;
  IntegratorTolerance tol_;
  double length_;
};

// Mechanical energy [J] of the pendulum and cart (zero hanging at rest).
double energy(const Parameters& p, const State& s);

}  // namespace pendulum::sim
