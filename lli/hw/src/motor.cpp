#include "pendulum/lli/hw/motor.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

namespace pendulum::lli::hw {

void validate(const DutyMapConfig& c) {
  auto bad = [](const char* k, double v, const char* why) {
    throw std::invalid_argument(std::string("motor.") + k + " = " + std::to_string(v) + ": " + why);
  };
  if (!(c.supply_voltage > 0.0)) bad("supply_voltage", c.supply_voltage, "must be > 0");
  if (!(c.pwm_range > 0.0)) bad("pwm_range", c.pwm_range, "must be > 0");
  if (!(c.deadzone_negative >= 0.0 && c.deadzone_negative < c.pwm_range))
    bad("deadzone_negative", c.deadzone_negative, "must be in [0, pwm_range)");
  if (!(c.deadzone_positive >= 0.0 && c.deadzone_positive < c.pwm_range))
    bad("deadzone_positive", c.deadzone_positive, "must be in [0, pwm_range)");
  if (!(c.max_voltage > 0.0 && c.max_voltage <= c.supply_voltage))
    bad("max_voltage", c.max_voltage, "must be in (0, supply_voltage]");
}

DutyCommand voltage_to_duty(const DutyMapConfig& c, double volts) {
  DutyCommand out;
  if (!std::isfinite(volts) || volts == 0.0) return out;
  out.positive = volts > 0.0;
  const double v = std::min(std::fabs(volts), c.max_voltage);
  const double dz = out.positive ? c.deadzone_positive : c.deadzone_negative;
  const double counts = std::min(v / c.supply_voltage * c.pwm_range + dz, c.pwm_range);
  out.duty = counts / c.pwm_range;
  const double effective = (counts - dz) / c.pwm_range * c.supply_voltage;
  out.applied_voltage = out.positive ? effective : -effective;
  return out;
}

double legacy_pwm_to_voltage(const DutyMapConfig& c, double pwm_counts) {
  return pwm_counts / c.pwm_range * c.supply_voltage;
}

MotorDriver::MotorDriver(DigitalOut& enable, DigitalOut& direction, PwmOut& pwm,
                         const DutyMapConfig& map)
    : enable_(enable), direction_(direction), pwm_(pwm), map_(map) {
  validate(map_);
}

void MotorDriver::disable() noexcept {
  enabled_ = false;
  try {
    enable_.write(false);
  } catch (...) {
  }
  try {
    pwm_.set_duty(0.0);
  } catch (...) {
  }
}

void MotorDriver::enable() {
  pwm_.set_duty(0.0);
  if (!pwm_.enabled()) pwm_.set_enabled(true);
  enable_.write(true);
  enabled_ = true;
}

DutyCommand MotorDriver::apply(double volts) {
  if (!enabled_) {
    if (pwm_.duty() != 0.0) pwm_.set_duty(0.0);
    return {};
  }
  const DutyCommand cmd = voltage_to_duty(map_, volts);
  if (direction_.level() != cmd.positive) direction_.write(cmd.positive);
  pwm_.set_duty(cmd.duty);
  return cmd;
}

}  // namespace pendulum::lli::hw
