// One 50 ms step of the full model (the default switched integrator and, for comparison in the same run, the
// previous default with RODAS4 where the cart is held, the former switched one with Dormand-Prince 5(4)
// outside the band, and Dormand-Prince everywhere) and of the basic model.
// Run: <build>/bin/bench_sim --benchmark_repetitions=5 --benchmark_report_aggregates_only=true
#include <benchmark/benchmark.h>

#include <cmath>
#include <string>

#include "pendulum/sim/model.hpp"

namespace sim = pendulum::sim;

// A swing-up-like action pattern so that the cart crosses xdot = 0 (the stiff, expensive case)
// about as often as in training; the state is recycled to stay on the track. Counters: right-hand
// sides per step, overall and per kind of step (rhs_<kind>; share_<kind> is its share of steps).
static void BM_Step(benchmark::State& bench, sim::ModelKind kind, sim::IntegratorTolerance tol) {
  sim::Parameters p = kind == sim::ModelKind::full ? sim::Parameters{} : sim::basic_model_parameters();
  const sim::Simulator simulator(p, tol);
  sim::State s{};
  long k = 0, evaluations = 0;
  long kind_steps[sim::kCartStepKinds] = {}, kind_evaluations[sim::kCartStepKinds] = {};
  for (auto _ : bench) {
    const int a = int((k / 4) % 3) - 1;  // hold each action 4 steps: -1, 0, +1, ...
    sim::StepStats stats;
    const double xdot0 = s.xdot;
    s = simulator.step(s, a * p.U, 0.0, &stats);
    evaluations += stats.rhs_evaluations;
    const int c = int(sim::cart_step(p, xdot0, s.xdot));
    ++kind_steps[c];
    kind_evaluations[c] += stats.rhs_evaluations;
    if (std::fabs(s.x) > 0.36 || !std::isfinite(s.x)) s = {};
    benchmark::DoNotOptimize(s);
    ++k;
  }
  bench.counters["rhs_per_step"] = benchmark::Counter(double(evaluations) / double(k));
  if (kind != sim::ModelKind::full) return;
  for (int c = 0; c < sim::kCartStepKinds; ++c) {
    if (kind_steps[c] == 0) continue;
    const std::string name = sim::cart_step_name(sim::CartStep(c));
    bench.counters["rhs_" + name] = double(kind_evaluations[c]) / double(kind_steps[c]);
    bench.counters["share_" + name] = double(kind_steps[c]) / double(k);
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
