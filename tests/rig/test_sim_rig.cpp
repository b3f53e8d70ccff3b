#include <catch2/catch.hpp>

#include <cmath>
#include <numbers>

#include "pendulum/lli/hw/motor.hpp"
#include "pendulum/lli/hw/quadrature.hpp"
#include "pendulum/lli/hw/sim_rig.hpp"

using namespace pendulum::lli::hw;
using pendulum::sim::State;

TEST_CASE("rig: simulated rig: pins start in an unknown (unsafe) state", "[simrig]") {
  SimRig rig(SimRigConfig{});
  // A driver that forgets to set enable low at start-up would be caught by these.
  CHECK(rig.enable().level());
  CHECK(rig.pwm().duty() > 0.0);
}

TEST_CASE("rig: simulated rig: the motor obeys enable, direction and PWM minus its dead zone", "[simrig]") {
  SimRigConfig c;
  SimRig rig(c);
  MotorDriver motor(rig.enable(), rig.direction(), rig.pwm(), c.motor);
  motor.disable();
  CHECK(rig.motor_voltage() == 0.0);
  motor.enable();
  for (double v : {-7.1, -2.0, 0.0, 1.0, 4.7, 12.0}) {
    const DutyCommand cmd = motor.apply(v);
    CHECK(rig.motor_voltage() == Approx(cmd.applied_voltage).margin(1e-12));
  }
  motor.apply(5.0);
  rig.enable().write(false);  // the enable line alone stops it
  CHECK(rig.motor_voltage() == 0.0);
}

TEST_CASE("rig: simulated rig: decoded encoder counts follow the physics", "[simrig]") {
  SimRigConfig c;
  c.start = State{0.0, 0.0, 0.0, 0.0};
  SimRig rig(c);
  Encoder cart(rig.cart_encoder()), pend(rig.pendulum_encoder());
  MotorDriver motor(rig.enable(), rig.direction(), rig.pwm(), c.motor);
  motor.enable();
  motor.apply(6.0);
  for (int k = 1; k <= 100; ++k) {  // 2 s of pushing the cart right, 20 ms per "tick"
    rig.sleep_until(k * 20'000'000LL);
    cart.poll();
    pend.poll();
  }
  const EncoderReading rc = cart.read(), rp = pend.read();
  CHECK(rc.count == rig.cart_count());
  CHECK(rp.count == rig.pendulum_count());
  CHECK(rc.healthy());
  CHECK(rp.healthy());
  const State& s = rig.true_state();
  CHECK(rc.count * c.metres_per_count == Approx(s.x).margin(c.metres_per_count));
  CHECK(s.x > 0.1);      // it moved right
  CHECK(rc.edges > 1000);
  const double theta_from_counts = 2.0 * std::numbers::pi * rp.count / c.pendulum_counts_per_rev;
  CHECK(std::remainder(theta_from_counts - s.theta, 2 * std::numbers::pi) ==
        Approx(0.0).margin(2.0 * std::numbers::pi / c.pendulum_counts_per_rev));
}

TEST_CASE("rig: simulated rig: a pendulum spun at 50 rad/s (20 edges per ms) decodes exactly", "[simrig]") {
  SimRigConfig c;
  c.model.k_nu = 0.0;
  c.start = State{0.0, 0.0, 0.0, 50.0};
  SimRig rig(c);
  Encoder pend(rig.pendulum_encoder());
  for (int k = 1; k <= 50; ++k) {
    rig.sleep_until(k * 20'000'000LL);
    pend.poll();
  }
  const EncoderReading r = pend.read();
  CHECK(r.healthy());
  CHECK(r.count == rig.pendulum_count());
  CHECK(r.edges > 10000);  // it slows down: the cart's friction takes energy
}

TEST_CASE("rig: simulated rig: lost edges are noticed by the decoder", "[simrig]") {
  SimRigConfig c;
  c.model.k_nu = 0.0;
  c.start = State{0.0, 0.0, 0.0, 5.0};
  SimRig rig(c);
  Encoder pend(rig.pendulum_encoder());
  rig.drop_next_edges(true, 1);
  rig.sleep_until(100'000'000LL);
  pend.poll();
  CHECK(pend.read().redundant >= 1);
  CHECK_FALSE(pend.read().healthy());
}

TEST_CASE("rig: simulated rig: switches close at their positions - the end stop halts the cart", "[simrig]") {
  SimRigConfig c;
  c.start = State{0.40, 0.0, 0.0, 0.0};
  SimRig rig(c);
  MotorDriver motor(rig.enable(), rig.direction(), rig.pwm(), c.motor);
  CHECK_FALSE(rig.right_switch().read());
  motor.enable();
  motor.apply(12.0);
  rig.sleep_until(2'000'000'000LL);
  CHECK(rig.right_switch().read());
  CHECK_FALSE(rig.left_switch().read());
  CHECK(rig.true_state().x == Approx(c.end_stop));
  CHECK(rig.end_stop_hits() > 0);
}

TEST_CASE("rig: simulated rig: the hand lifts a still pendulum once, holds it and lets go", "[simrig]") {
  SimRigConfig c;
  c.start = State{0.0, 0.0, 0.0, 0.0};
  c.hand.angle = 0.6;  // rest 3 s, lift 1 s, hold 1 s, once (the defaults)
  SimRig rig(c);
  MotorDriver motor(rig.enable(), rig.direction(), rig.pwm(), c.motor);
  Encoder pend(rig.pendulum_encoder());
  auto at = [&](double s) {
    rig.sleep_until(std::llround(s * 1e9));
    pend.poll();
    return rig.true_state();
  };
  // With the motor pushing, nothing is still: no lift.
  motor.enable();
  motor.apply(3.0);
  CHECK(std::fabs(at(4.0).theta) < 0.3);
  motor.disable();
  const double pushed_until = 4.0;
  // Still again (the cart coasts to rest, the pendulum settles) then 3 s of rest and a 1 s lift.
  double lifted_at = -1.0;
  for (double t = pushed_until; t < 300.0 && lifted_at < 0.0; t += 0.05)
    if (std::fabs(at(t).theta - 0.6) < 1e-9) lifted_at = t;
  REQUIRE(lifted_at > pushed_until + 4.0);  // at least 3 s still + 1 s of lifting
  // Held: the angle does not move for the hold.
  CHECK(at(lifted_at + 0.9).theta == Approx(0.6).margin(1e-12));
  CHECK(at(lifted_at + 0.9).thetadot == 0.0);
  // Let go: it swings back through the bottom, and the encoder saw it all.
  double lowest = 1.0;
  for (double t = lifted_at + 1.0; t < lifted_at + 3.0; t += 0.01) lowest = std::min(lowest, at(t).theta);
  CHECK(lowest < -0.4);
  const double theta_from_counts = 2.0 * std::numbers::pi * pend.read().count / c.pendulum_counts_per_rev;
  CHECK(theta_from_counts == Approx(rig.true_state().theta).margin(2.0 * std::numbers::pi / c.pendulum_counts_per_rev));
  // Once only: after it has hung still for a long while, no second lift.
  double highest_later = 0.0;
  for (double t = lifted_at + 3.0; t < lifted_at + 400.0; t += 0.5)
    highest_later = std::max(highest_later, at(t).theta > 0.0 && at(t).thetadot == 0.0 ? at(t).theta : 0.0);
  CHECK(highest_later < 0.55);
}

TEST_CASE("rig: simulated rig: a bad hand is refused naming the key", "[simrig]") {
  SimRigConfig c;
  c.hand.angle = 4.0;
  CHECK_THROWS_WITH(validate(c), Catch::Contains("hand.angle"));
  c.hand.angle = 0.6;
  c.hand.lift_s = 0.0;
  CHECK_THROWS_WITH(validate(c), Catch::Contains("lift_s"));
}
