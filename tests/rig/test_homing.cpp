#include <catch2/catch.hpp>

#include <cmath>

#include "pendulum/lli/hw/homing.hpp"
#include "rig_fixture.hpp"

using namespace pendulum::lli::hw;
using pendulum::lli::BackendState;

// Homing is stepped once per control period (50 ms): each switch is found up to one period's
// travel of the slow approach late (~1.3 mm), outwards at both ends alike.
TEST_CASE("rig: homing on the simulated rig finds both ends and centres within a period's travel", "[homing]") {
  for (double start_x : {0.1, -0.3, 0.43 /* on the right switch */, -0.425 /* on the left */}) {
    RigConfig c = rigtest::quick_config();
    c.simulated.start = {start_x, 0.0, 0.0, 0.0};
    auto rig = rigtest::make(c);
    SimRig& sim = *rig->simulated_rig();
    // The last two start on a switch: homing must leave it first.
    CHECK((sim.left_switch().read() || sim.right_switch().read()) ==
          (std::fabs(start_x) >= c.simulated.switch_position));
    REQUIRE(rigtest::activate(*rig));
    CHECK(rig->state() == BackendState::active);
    const double mpc = c.encoders.metres_per_count;
    const HomingResult& h = rig->homing_result();
    // The switches are at +-switch_position physically; the counts found span that, plus at most
    // a period's travel at each end.
    const double period_travel = 0.0015;
    CHECK(2.0 * h.half_length >= 2.0 * c.simulated.switch_position - 2.0 * mpc);
    CHECK(2.0 * h.half_length <= 2.0 * c.simulated.switch_position + 2.0 * period_travel);
    // x = 0 is the physical middle, to the difference of the two ends' errors.
    const double true_x_of_zero = (h.cart_zero_count - 0.0) * mpc + c.simulated.start.x;
    CHECK(std::fabs(true_x_of_zero) <= period_travel);
    // The measured x agrees with the truth as well, and the pendulum was zeroed hanging.
    pendulum::lli::Tick tick{0, 0, 1};
    const auto sample = rig->read(tick);
    CHECK(std::fabs(sample.state.x - sim.true_state().x) <= period_travel + 1.5 * mpc);
    CHECK(std::fabs(sim.true_state().x) < c.homing.centre_tolerance + period_travel);
    CHECK(std::fabs(sample.state.theta - sim.true_state().theta) <= 2.0 * 2 * M_PI / 2400);
    CHECK(sim.end_stop_hits() == 0);
  }
}

TEST_CASE("rig: homing refuses, with the reason, when the pendulum keeps swinging", "[homing]") {
  RigConfig c = rigtest::quick_config();
  c.simulated.model.k_nu = 0.0;          // an undamped pendulum never comes to rest
  c.simulated.start = {0.0, 0.0, 0.4, 0.0};
  c.homing.max_wait_s = 3.0;
  auto rig = rigtest::make(c);
  REQUIRE(rig->activate().ok());  // starts homing; the ticks tell
  CHECK_FALSE(rigtest::drive_procedure(*rig));
  CHECK(rig->state() == BackendState::fault);
  CHECK_THAT(rig->fault_reason(), Catch::Contains("pendulum is still moving"));
  CHECK_FALSE(rig->simulated_rig()->enable().level());  // motor left disabled
}

TEST_CASE("rig: homing detects a reversed cart encoder and a wrong track length", "[homing]") {
  RigConfig c = rigtest::quick_config();
  c.simulated.cart_direction = -1;
  auto rig = rigtest::make(c);
  CHECK_FALSE(rigtest::activate(*rig));
  CHECK_THAT(rig->fault_reason(), Catch::Contains("cart_direction"));
  CHECK_FALSE(rig->simulated_rig()->enable().level());

  RigConfig d = rigtest::quick_config();
  d.simulated.switch_position = 0.35;
  d.simulated.end_stop = 0.37;
  auto rig2 = rigtest::make(d);
  CHECK_FALSE(rigtest::activate(*rig2));
  CHECK_THAT(rig2->fault_reason(), Catch::Contains("half track length"));
}

TEST_CASE("rig: homing state machine: both switches pressed is a wiring error", "[homing]") {
  Homing h(HomingConfig{}, 4e-5);
  CHECK(h.step({0, 0, 0, true, true}) == 0.0);
  CHECK(h.phase() == Homing::Phase::failed);
  CHECK_THAT(h.failure(), Catch::Contains("both limit switches"));
}

TEST_CASE("rig: homing state machine: a seek that never ends times out", "[homing]") {
  HomingConfig k;
  k.seek_timeout_s = 2.0;
  Homing h(k, 4e-5);
  double v = 0;
  std::int64_t count = 0;
  for (int i = 0; i < 3000 && !h.finished(); ++i) {
    v = h.step({i * 1'000'000LL, count, 0, false, false});
    count -= 1;  // the cart moves left but no switch ever closes
  }
  CHECK(v == 0.0);
  CHECK(h.phase() == Homing::Phase::failed);
  CHECK_THAT(h.failure(), Catch::Contains("seek_left_fast"));
}

TEST_CASE("rig: reset sequencer: centres, waits for rest, and gives up after max_wait", "[homing]") {
  ResetConfig k;
  k.hold_s = 1.0;
  k.max_wait_s = 10.0;
  ResetSequencer r(k);
  r.start(0);
  CHECK(r.step(0, 0.1, 0.0, 0.0, 0.0) < 0.0);  // drive back towards 0
  CHECK(r.step(1, -0.1, 0.0, 0.0, 0.0) > 0.0);
  CHECK(r.step(2, 0.0, 0.0, 0.3, 0.0) == 0.0);  // centred; pendulum swinging
  CHECK(r.phase() == ResetSequencer::Phase::settle);
  std::int64_t t = 3;
  for (; t < 900'000'000; t += 50'000'000) r.step(t, 0.0, 0.0, 0.0, 0.0);
  CHECK_FALSE(r.done());  // 0.9 s < hold_s
  for (; t < 1'100'000'000; t += 50'000'000) r.step(t, 0.0, 0.0, 0.0, 0.0);
  CHECK(r.done());
  CHECK_FALSE(r.timed_out());

  r.start(0);
  for (std::int64_t u = 0; u <= 11'000'000'000LL && !r.done(); u += 50'000'000) r.step(u, 0.0, 0.0, 1.0, 2.0);
  CHECK(r.done());
  CHECK(r.timed_out());
}
