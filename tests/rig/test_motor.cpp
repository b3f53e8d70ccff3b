#include <catch2/catch.hpp>

#include "pendulum/lli/hw/fake_io.hpp"
#include "pendulum/lli/hw/motor.hpp"

using namespace pendulum::lli::hw;

TEST_CASE("rig: voltage to duty: dead zone added, applied voltage reported", "[motor]") {
  DutyMapConfig c;  // 12 V, 255, dead zone 13 (negative) / 17 (positive)
  const DutyCommand zero = voltage_to_duty(c, 0.0);
  CHECK(zero.duty == 0.0);  // no dead-zone offset on a zero command
  CHECK(zero.applied_voltage == 0.0);

  const DutyCommand pos = voltage_to_duty(c, 6.0);
  CHECK(pos.positive);
  CHECK(pos.duty * 255.0 == Approx(127.5 + 17.0));
  CHECK(pos.applied_voltage == Approx(6.0));

  const DutyCommand neg = voltage_to_duty(c, -6.0);
  CHECK_FALSE(neg.positive);
  CHECK(neg.duty * 255.0 == Approx(127.5 + 13.0));
  CHECK(neg.applied_voltage == Approx(-6.0));
}

TEST_CASE("rig: voltage to duty: saturation is visible in the applied voltage", "[motor]") {
  DutyMapConfig c;
  const DutyCommand full = voltage_to_duty(c, 12.0);
  CHECK(full.duty == 1.0);
  CHECK(full.applied_voltage == Approx((255.0 - 17.0) / 255.0 * 12.0));
  c.max_voltage = 7.1;
  CHECK(voltage_to_duty(c, -50.0).applied_voltage == Approx(-7.1));
  CHECK(voltage_to_duty(c, std::nan("")).duty == 0.0);
}

TEST_CASE("rig: motor driver: enable low first on disable - 0 V while disabled", "[motor]") {
  IoJournal j;
  FakeDigitalOut enable("enable", true, &j), dir("dir", false, &j);
  FakePwm pwm(&j);
  MotorDriver m(enable, dir, pwm, DutyMapConfig{});
  m.disable();
  REQUIRE(j.entries.size() >= 2);
  CHECK(j.entries[0] == "enable=0");  // before anything touches the PWM
  CHECK(pwm.duty() == 0.0);
  CHECK(m.apply(5.0).applied_voltage == 0.0);
  CHECK(pwm.duty() == 0.0);

  m.enable();
  CHECK(enable.level());
  CHECK(m.apply(-3.0).applied_voltage == Approx(-3.0));
  CHECK_FALSE(dir.level());
  CHECK(pwm.duty() > 0.0);
  m.disable();
  CHECK_FALSE(enable.level());
  CHECK(pwm.duty() == 0.0);
}

TEST_CASE("rig: duty map: bad configuration names the key", "[motor]") {
  DutyMapConfig c;
  c.deadzone_positive = 300;
  CHECK_THROWS_WITH(validate(c), Catch::Contains("motor.deadzone_positive"));
  c = {};
  c.max_voltage = 13;
  CHECK_THROWS_WITH(validate(c), Catch::Contains("motor.max_voltage"));
}
