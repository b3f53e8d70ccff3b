#pragma once
// The motor driver: a PWM magnitude, a direction pin and an enable line. The model's voltage U
// maps to PWM as U = PWM/255 * supply (docs/pendule_pi.md); the original rig adds a dead-zone offset to
// every non-zero command so the motor starts moving at small commands. Safety order, always:
// enable low first, then the PWM to zero.
#include "pendulum/lli/hw/io.hpp"

namespace pendulum::lli::hw {

struct DutyMapConfig {
  double supply_voltage = 12.0;   // V at 100 % duty
  double pwm_range = 255.0;       // the legacy command scale
  double deadzone_negative = 13;  // PWM counts added to non-zero negative commands ("low")
  double deadzone_positive = 17;  // ... to positive commands ("high")
  double max_voltage = 12.0;      // saturation of the model voltage, V
};
void validate(const DutyMapConfig& c);  // throws std::invalid_argument naming the field

struct DutyCommand {
  double duty = 0.0;             // [0, 1] on the PWM pin
  bool positive = true;          // direction pin level
  double applied_voltage = 0.0;  // model voltage that duty produces after the dead zone
};

// Voltage -> duty: counts = |V|/supply * range (+ dead zone if non-zero), saturated at range. The
// reported voltage is what the motor actually gets beyond its dead zone, so a saturated or clipped
// command is visible to the agent.
DutyCommand voltage_to_duty(const DutyMapConfig& c, double volts);
// Legacy clients send PWM counts (±range, dead zone not included): the same map in their units.
double legacy_pwm_to_voltage(const DutyMapConfig& c, double pwm_counts);

class MotorDriver {
 public:
  MotorDriver(DigitalOut& enable, DigitalOut& direction, PwmOut& pwm, const DutyMapConfig& map);
  // Enable low, then duty 0. Never throws: it is called from every error path.
  void disable() noexcept;
  // Duty 0, PWM running, then enable high.
  void enable();
  bool enabled() const { return enabled_; }
  // Applies a voltage (0 while disabled) and returns what was applied.
  DutyCommand apply(double volts);
  const DutyMapConfig& map() const { return map_; }

 private:
  DigitalOut& enable_;
  DigitalOut& direction_;
  PwmOut& pwm_;
  DutyMapConfig map_;
  bool enabled_ = false;
};

}  // namespace pendulum::lli::hw
