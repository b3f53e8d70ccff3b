// Costs on the rig's real-time path: decoding edges, filtering, the duty map, and one control
// period of the rig backend on the simulated rig (including the physics that stands in for the
// hardware, so an upper bound of what read()+write() cost on the Pi).
#include <benchmark/benchmark.h>

#include "pendulum/lli/hw/butterworth.hpp"
#include "pendulum/lli/hw/motor.hpp"
#include "pendulum/lli/hw/quadrature.hpp"
#include "pendulum/lli/hw/rig_backend.hpp"

using namespace pendulum::lli::hw;

static void BM_DecodeEdge(benchmark::State& st) {
  QuadratureDecoder d(0);
  std::int64_t c = 0;
  for (auto _ : st) {
    const std::uint8_t before = QuadratureDecoder::gray(c), after = QuadratureDecoder::gray(++c);
    const std::uint8_t changed = before ^ after;
    d.on_edge(changed == 1 ? 0 : 1, (after & changed) != 0);
    benchmark::DoNotOptimize(d.count());
  }
  st.SetItemsProcessed(st.iterations());
}
BENCHMARK(BM_DecodeEdge);

static void BM_Butterworth4(benchmark::State& st) {
  Butterworth4 f(12.5, 50.0);
  double x = 0.0;
  for (auto _ : st) benchmark::DoNotOptimize(x = f.filter(x + 1e-3));
}
BENCHMARK(BM_Butterworth4);

static void BM_VoltageToDuty(benchmark::State& st) {
  DutyMapConfig c;
  double v = -12.0;
  for (auto _ : st) {
    benchmark::DoNotOptimize(voltage_to_duty(c, v));
    v = v > 12.0 ? -12.0 : v + 0.01;
  }
}
BENCHMARK(BM_VoltageToDuty);

// One 50 ms period: read() (50 physics sub-steps of 1 ms, edges, decoding) + write().
static void BM_RigPeriodSimulated(benchmark::State& st) {
  RigConfig c;
  c.hardware = "simulated";
  c.homing.on_activate = false;
  RigBackend rig(c, make_simulated_hardware(c));
  rig.activate();
  std::uint64_t seq = 0;
  for (auto _ : st) {
    const auto s = rig.read(pendulum::lli::Tick{0, seq++, 1});
    rig.write(s.state.x > 0 ? -3.0 : 3.0);
    benchmark::DoNotOptimize(s);
  }
}
BENCHMARK(BM_RigPeriodSimulated)->Unit(benchmark::kMicrosecond);

BENCHMARK_MAIN();
