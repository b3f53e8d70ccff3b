// The Pi's pins for the rig backend (only built where libgpiod is found).
#include <memory>

#include "pendulum/lli/hw/gpiod_io.hpp"
#include "pendulum/lli/hw/rig_backend.hpp"

namespace pendulum::lli::hw {

RigHardware open_gpio_hardware(const RigConfig& c) {
  const std::string consumer = "pendulum-lli";
  RigHardware hw;
  auto chip = std::make_shared<GpiodChip>(c.pins.chip);
  hw.owned.push_back(chip);
  // First: the enable line, requested as an output that is low from the request on.
  auto enable = std::make_shared<GpiodOutput>(*chip, c.pins.enable, false, consumer);
  hw.owned.push_back(enable);
  hw.enable = enable.get();
  auto pwm = std::make_shared<SysfsPwm>(c.pwm);  // duty 0, disabled
  hw.owned.push_back(pwm);
  hw.pwm = pwm.get();
  auto dir = std::make_shared<GpiodOutput>(*chip, c.pins.direction, false, consumer);
  hw.owned.push_back(dir);
  hw.direction = dir.get();
  auto left = std::make_shared<GpiodInput>(*chip, c.pins.left_switch, c.pins.switch_active_low,
                                           parse_bias(c.pins.switch_bias), consumer);
  auto right = std::make_shared<GpiodInput>(*chip, c.pins.right_switch, c.pins.switch_active_low,
                                            parse_bias(c.pins.switch_bias), consumer);
  hw.owned.push_back(left);
  hw.owned.push_back(right);
  hw.left_switch = left.get();
  hw.right_switch = right.get();
  const auto holdback = static_cast<std::int64_t>(c.encoders.holdback_us * 1e3);
  auto cart = std::make_shared<GpiodEncoderSource>(*chip, c.pins.cart_a, c.pins.cart_b,
                                                   parse_bias(c.pins.encoder_bias), consumer, holdback);
  auto pend = std::make_shared<GpiodEncoderSource>(*chip, c.pins.pendulum_a, c.pins.pendulum_b,
                                                   parse_bias(c.pins.encoder_bias), consumer, holdback);
  hw.owned.push_back(cart);
  hw.owned.push_back(pend);
  hw.cart_encoder = cart.get();
  hw.pendulum_encoder = pend.get();
  auto clock = std::make_shared<base::MonotonicClock>();
  hw.owned.push_back(clock);
  hw.clock = clock.get();
  hw.threaded_encoders = true;
  // Destruction runs in reverse: encoders and inputs go first, the enable line last but one.
  return hw;
}

std::unique_ptr<RigBackend> make_rig(const RigConfig& c) {
  return std::make_unique<RigBackend>(c, c.hardware == "simulated" ? make_simulated_hardware(c)
                                                                    : open_gpio_hardware(c));
}

}  // namespace pendulum::lli::hw

namespace pendulum::lli {

std::unique_ptr<Backend> make_rig_backend(const YAML::Node& section, const BackendContext& ctx) {
  const hw::RigConfig c = hw::read_rig_config(ConfigSection(section, ctx.config_file, ctx.section));
  if (!ctx.real_time && !(c.hardware == "simulated" && c.simulated_lockstep))
    throw ConfigError(ctx.config_file + ": lockstep mode needs " + ctx.section +
                      ".hardware: simulated (with simulated.lockstep: true); the real rig runs in real time");
  if (!ctx.real_time && c.legacy.enabled)
    throw ConfigError(ctx.config_file + ": " + ctx.section +
                      ".legacy.enabled needs mode: real_time (legacy clients drive the motor between "
                      "the daemon's ticks)");
  return hw::make_rig(c);
}

}  // namespace pendulum::lli
