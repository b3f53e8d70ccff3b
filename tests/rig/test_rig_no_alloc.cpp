// RigBackend's real-time calls allocate nothing: read(), write() and reset_tick() with a count of
// operator new (this executable replaces it), in normal ticks, during homing, with the legacy
// bridge on, and through a fault.
#include <catch2/catch.hpp>

#include <unistd.h>

#include <atomic>
#include <cstdlib>
#include <new>

#include "rig_fixture.hpp"

namespace {
// Only the calling thread counts: the legacy bridge's own thread may allocate, the loop may not.
thread_local bool t_counting = false;
std::atomic<long> g_news{0};
}  // namespace

void* operator new(std::size_t n) {
  if (t_counting) ++g_news;
  if (void* p = std::malloc(n ? n : 1)) return p;
  throw std::bad_alloc();
}
void operator delete(void* p) noexcept { std::free(p); }
void operator delete(void* p, std::size_t) noexcept { std::free(p); }

using namespace pendulum::lli;
using namespace pendulum::lli::hw;

namespace {
long count_news(RigBackend& rig, int ticks, double volts, bool drive_procedure) {
  static std::uint64_t seq = 0;
  g_news = 0;
  t_counting = true;
  for (int k = 0; k < ticks; ++k) {
    const Sample s = rig.read(Tick{static_cast<std::int64_t>(seq) * 50'000'000, seq, 1});
    ++seq;
    double v = volts * (k % 10 < 5 ? 1.0 : -1.0);
    if (drive_procedure && rig.reset_tick(s, v) == ResetProgress::done) v = 0.0;
    rig.write(v);
  }
  t_counting = false;
  return g_news.load();
}
}  // namespace

TEST_CASE("rig: read(), write() and reset_tick() do not allocate", "[rig][realtime]") {
  RigConfig c = rigtest::quick_config();
  c.legacy.enabled = true;  // its publishing rides on every read()
  c.legacy.state_port = 30000 + static_cast<int>(::getpid() % 15000) * 2;
  c.legacy.command_port = c.legacy.state_port + 1;
  auto rig = rigtest::make(c);
  REQUIRE(rig->activate().ok());
  REQUIRE(rig->homing());
  CHECK(count_news(*rig, 200, 0.0, true) == 0);  // homing, stepped by the ticks
  REQUIRE(rigtest::drive_procedure(*rig));
  CHECK(count_news(*rig, 400, 5.0, false) == 0);  // serving: commands, soft limit
  ResetProgress progress;
  Sample reached;
  REQUIRE(rig->start_reset(ResetRequest{}, progress, reached).ok());
  CHECK(count_news(*rig, 100, 0.0, true) == 0);  // the between-episode reset
  rig->simulated_rig()->set_state({0.43, 0.0, 0.0, 0.0});
  CHECK(count_news(*rig, 20, 5.0, false) == 0);  // a switch: FAULT latched, text formatted in place
  CHECK(rig->state() == BackendState::fault);
}
