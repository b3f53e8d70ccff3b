// The rig HAL (lli/hw/gpiod_io) against the kernel's GPIO character device, on a gpio-sim chip
// (drivers/gpio/gpio-sim.c): the "outside world" of each line is its sysfs `pull` attribute, and
// `value` shows what a requested output drives. scripts/gpio-sim/run.sh makes the chip in a
// small kernel under qemu and runs this program there with
//   PENDULUM_GPIO_SIM_CHIP   the chip's name (gpiochipN), PENDULUM_GPIO_SIM_SYSFS its sysfs
//   folder (/sys/devices/platform/gpio-sim.N/gpiochipN, holding sim_gpio<offset>/{pull,value}).
// Pins as in config/lli-rig.yaml: enable 23, direction 16, switches 17/18, cart encoder 20/21.
#include <catch2/catch.hpp>
#include <time.h>

#include <cstdlib>
#include <fstream>
#include <string>
#include <vector>

#include "pendulum/lli/hw/gpiod_io.hpp"
#include "pendulum/lli/hw/quadrature.hpp"

namespace hw = pendulum::lli::hw;

namespace {

std::string env(const char* name) {
  const char* v = std::getenv(name);
  if (!v) FAIL(name << " is not set: run this under scripts/gpio-sim/run.sh");
  return v;
}

std::string attr(unsigned offset, const std::string& name) {
  return env("PENDULUM_GPIO_SIM_SYSFS") + "/sim_gpio" + std::to_string(offset) + "/" + name;
}

std::string value_of(unsigned offset) {
  std::ifstream in(attr(offset, "value"));
  std::string v;
  in >> v;
  REQUIRE(in);
  return v;
}

// The level the world outside the chip puts on an input line.
void pull(unsigned offset, bool up) {
  std::ofstream out(attr(offset, "pull"));
  out << (up ? "pull-up" : "pull-down");
  out.close();
  REQUIRE(out);
}

std::int64_t monotonic_ns() {
  timespec ts{};
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return std::int64_t(ts.tv_sec) * 1'000'000'000 + ts.tv_nsec;
}

}  // namespace

TEST_CASE("rig: gpio-sim: direction and enable outputs read back through the chip's value") {
  hw::GpiodChip chip(env("PENDULUM_GPIO_SIM_CHIP"));
  hw::GpiodOutput enable(chip, 23, false, "pendulum-test");
  hw::GpiodOutput direction(chip, 16, true, "pendulum-test");
  CHECK(value_of(23) == "0");  // the request itself drives enable low
  CHECK(value_of(16) == "1");
  enable.write(true);
  direction.write(false);
  CHECK(value_of(23) == "1");
  CHECK(value_of(16) == "0");
  CHECK(enable.level());
  enable.force_low();  // the fatal-signal path
  CHECK(value_of(23) == "0");
}

TEST_CASE("rig: gpio-sim: limit switches (active low, to ground) follow the line's pull") {
  hw::GpiodChip chip(env("PENDULUM_GPIO_SIM_CHIP"));
  pull(17, true);
  pull(18, true);
  hw::GpiodInput left(chip, 17, true, hw::Bias::pull_up, "pendulum-test");
  hw::GpiodInput right(chip, 18, true, hw::Bias::pull_up, "pendulum-test");
  CHECK_FALSE(left.read());
  CHECK_FALSE(right.read());
  pull(17, false);  // the left switch closes to ground
  CHECK(left.read());
  CHECK_FALSE(right.read());
  pull(17, true);
  pull(18, false);
  CHECK_FALSE(left.read());
  CHECK(right.read());
  pull(18, true);
  CHECK_FALSE(right.read());
}

TEST_CASE("rig: gpio-sim: quadrature edges with kernel time stamps decode to the right count") {
  hw::GpiodChip chip(env("PENDULUM_GPIO_SIM_CHIP"));
  pull(20, false);
  pull(21, false);
  hw::GpiodEncoderSource source(chip, 20, 21, hw::Bias::as_is, "pendulum-test", 0);
  REQUIRE(source.levels() == 0);

  // Forward (A leads B) two full cycles, then back one and a half: +8 - 6 = +2 counts.
  struct Step { unsigned line; bool level; };
  std::vector<Step> steps;
  for (int cycle = 0; cycle < 2; ++cycle)
    for (auto s : {Step{20, true}, Step{21, true}, Step{20, false}, Step{21, false}}) steps.push_back(s);
  for (auto s : {Step{21, true}, Step{20, true}, Step{21, false}, Step{20, false}, Step{21, true},
                 Step{20, true}})
    steps.push_back(s);

  std::vector<std::int64_t> before, after;
  for (const auto& s : steps) {
    before.push_back(monotonic_ns());
    pull(s.line, s.level);
    after.push_back(monotonic_ns());
  }
  // Every edge is in the kernel's queue (16 per line) by now: read them all at once.
  std::vector<hw::EdgeEvent> events(64);
  std::size_t n = 0;
  for (int tries = 0; tries < 100 && n < steps.size(); ++tries) {
    n += source.read_edges(std::span(events).subspan(n));
    if (n < steps.size()) source.wait_edges(10'000'000);
  }
  REQUIRE(n == steps.size());
  for (std::size_t i = 0; i < n; ++i) {
    INFO("edge " << i);
    CHECK(events[i].line == (steps[i].line == 20 ? 0 : 1));
    CHECK(events[i].level == steps[i].level);
    // The kernel stamps the edge when the line changes: between our two clock reads around the
    // write (CLOCK_MONOTONIC, the same clock the daemon's loop uses).
    CHECK(events[i].t_ns >= before[i]);
    CHECK(events[i].t_ns <= after[i]);
    if (i > 0) CHECK(events[i].t_ns > events[i - 1].t_ns);
  }
  CHECK(source.dropped() == 0);

  // The same edges again, through the decoder (its own drain of the source).
  pull(20, false);
  pull(21, false);
  hw::EdgeEvent sink[64];
  while (source.read_edges(sink) > 0) {}
  hw::Encoder fresh(source);
  for (const auto& s : steps) pull(s.line, s.level);
  for (int tries = 0; tries < 100 && fresh.read().edges < steps.size(); ++tries) {
    source.wait_edges(10'000'000);
    fresh.poll();
  }
  const auto reading = fresh.read();
  CHECK(reading.edges == steps.size());
  CHECK(reading.count == 2);
  CHECK(reading.healthy());
}
