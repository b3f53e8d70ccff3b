// One 50 ms step of the full and of the basic model. Run: <build>/bin/bench_sim
#include <benchmark/benchmark.h>

#include <cmath>

#include "pendulum/sim/model.hpp"

namespace sim = pendulum::sim;

// A swing-up-like action pattern so that the cart crosses xdot = 0 (the stiff, expensive case)
// about as often as in training; the state is recycled to stay on the track.
template <sim::ModelKind kind>
static void BM_Step(benchmark::State& bench) {
  sim::Parameters p = kind == sim::ModelKind::full ? sim::Parameters{} : sim::basic_model_parameters();
  const sim::Simulator simulator(p);
  sim::State s{};
  long k = 0, evaluations = 0;
  for (auto _ : bench) {
    const int a = int((k / 4) % 3) - 1;  // hold each action 4 steps: -1, 0, +1, ...
    sim::StepStats stats;
    s = simulator.step(s, a * p.U, 0.0, &stats);
    evaluations += stats.rhs_evaluations;
    if (std::fabs(s.x) > 0.36 || !std::isfinite(s.x)) s = {};
    benchmark::DoNotOptimize(s);
    ++k;
  }
  bench.counters["rhs_per_step"] = benchmark::Counter(double(evaluations) / double(k));
}
BENCHMARK(BM_Step<sim::ModelKind::full>)->Name("full_model_step");
BENCHMARK(BM_Step<sim::ModelKind::basic>)->Name("basic_model_step");

// The hard case: cart held by dry friction (a = 0) while the pendulum swings.
static void BM_StepHeld(benchmark::State& bench) {
  const sim::Simulator simulator(sim::Parameters{});
  sim::State s{0, 0, 0.5, 0};
  for (auto _ : bench) {
    s = simulator.step(s, 0.0);
    if (std::fabs(s.theta) < 0.05) s = {0, 0, 0.5, 0};
    benchmark::DoNotOptimize(s);
  }
}
BENCHMARK(BM_StepHeld)->Name("full_model_step_cart_held");

BENCHMARK_MAIN();
