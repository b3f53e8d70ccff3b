// One 50 ms step of the full model (the default switched integrator and, for comparison in the same run, the
// previous default with RODAS4 where the cart is held, the former switched one with Dormand-Prince 5(4)
// outside the band, and Dormand-Prince everywhere) and of the basic model.
// Run: <build>/bin/bench_sim --benchmark_repetitions=5 --benchmark_report_aggregates_only=true
#include <benchmark/benchmark.h>

#include <cmath>
#include <string>

#include "pendulum/sim/model.hpp"

namespace sim = pendulum::sim;

// What a step of the full model does with the cart, from its velocity before and after (in units
// of the tanh's width, 1/dry_sharpness): the kinds sim/README.md breaks the cost down by.
enum Kind { kOutside, kReversal, kBreakaway, kStop, kHeld, kKinds };
static Kind kind_of(double u0, double u1) {
  const bool stuck0 = std::fabs(u0) < 2.0, stuck1 = std::fabs(u1) < 2.0;
  if (stuck0 && stuck1) return kHeld;
  if (stuck0) return kBreakaway;
  if (stuck1) return kStop;
  return u0 * u1 < 0.0 ? kReversal : kOutside;  // no sign change: the band was not crossed
}

// A swing-up-like action pattern so that the cart crosses xdot = 0 (the stiff, expensive case)
// about as often as in training; the state is recycled to stay on the track. Counters: right-hand
// sides per step, overall and per kind of step (rhs_<kind>; share_<kind> is its share of steps).
static void BM_Step(benchmark::State& bench, sim::ModelKind kind, sim::IntegratorTolerance tol) {
  sim::Parameters p = kind == sim::ModelKind::full ? sim::Parameters{} : sim::basic_model_parameters();
  const sim::Simulator simulator(p, tol);
  sim::State s{};
  long k = 0, evaluations = 0;
  long kind_steps[kKinds] = {}, kind_evaluations[kKinds] = {};
  for (auto _ : bench) {
    const int a = int((k / 4) % 3) - 1;  // hold each action 4 steps: -1, 0, +1, ...
    sim::StepStats stats;
    const double u0 = s.xdot * p.dry_sharpness;
    s = simulator.step(s, a * p.U, 0.0, &stats);
    evaluations += stats.rhs_evaluations;
    const Kind c = kind_of(u0, s.xdot * p.dry_sharpness);
    ++kind_steps[c];
    kind_evaluations[c] += stats.rhs_evaluations;
    if (std::fabs(s.x) > 0.36 || !std::isfinite(s.x)) s = {};
    benchmark::DoNotOptimize(s);
    ++k;
  }
  bench.counters["rhs_per_step"] = benchmark::Counter(double(evaluations) / double(k));
  if (kind != sim::ModelKind::full) return;
  static const char* names[kKinds] = {"outside", "reversal", "breakaway", "stop", "held"};
  for (int c = 0; c < kKinds; ++c) {
    if (kind_steps[c] == 0) continue;
    bench.counters[std::string("rhs_") + names[c]] = double(kind_evaluations[c]) / double(kind_steps[c]);
    bench.counters[std::string("share_") + names[c]] = double(kind_steps[c]) / double(k);
  }
}
BENCHMARK_CAPTURE(BM_Step, switched, sim::ModelKind::full, sim::IntegratorTolerance{})
    ->Name("full_model_step");
BENCHMARK_CAPTURE(BM_Step, switched_rodas4, sim::ModelKind::full, sim::switched_rodas4_tolerance())
    ->Name("full_model_step_switched_rodas4");
BENCHMARK_CAPTURE(BM_Step, switched_dopri5, sim::ModelKind::full, sim::switched_dopri5_tolerance())
    ->Name("full_model_step_switched_dopri5");
BENCHMARK_CAPTURE(BM_Step, dopri, sim::ModelKind::full, sim::dormand_prince_tolerance())
    ->Name("full_model_step_dormand_prince");
BENCHMARK_CAPTURE(BM_Step, basic, sim::ModelKind::basic, sim::IntegratorTolerance{})
    ->Name("basic_model_step");

// The hard case: cart held by dry friction (a = 0) while the pendulum swings.
static void BM_StepHeld(benchmark::State& bench, sim::IntegratorTolerance tol) {
  const sim::Simulator simulator(sim::Parameters{}, tol);
  sim::State s{0, 0, 0.5, 0};
  long k = 0, evaluations = 0;
  for (auto _ : bench) {
    sim::StepStats stats;
    s = simulator.step(s, 0.0, 0.0, &stats);
    evaluations += stats.rhs_evaluations;
    if (std::fabs(s.theta) < 0.05) s = {0, 0, 0.5, 0};
    benchmark::DoNotOptimize(s);
    ++k;
  }
  bench.counters["rhs_per_step"] = benchmark::Counter(double(evaluations) / double(k));
}
BENCHMARK_CAPTURE(BM_StepHeld, switched, sim::IntegratorTolerance{})->Name("full_model_step_cart_held");
BENCHMARK_CAPTURE(BM_StepHeld, switched_rodas4, sim::switched_rodas4_tolerance())
    ->Name("full_model_step_cart_held_switched_rodas4");
BENCHMARK_CAPTURE(BM_StepHeld, switched_dopri5, sim::switched_dopri5_tolerance())
    ->Name("full_model_step_cart_held_switched_dopri5");
BENCHMARK_CAPTURE(BM_StepHeld, dopri, sim::dormand_prince_tolerance())
    ->Name("full_model_step_cart_held_dormand_prince");

BENCHMARK_MAIN();
