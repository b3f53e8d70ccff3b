#include <cmath>
#include <stdexcept>

#include <spdlog/spdlog.h>

#include "pendulum/lli/hw/rig_backend.hpp"
#include "pendulum/lli/twin.hpp"

namespace pendulum::lli::hw {
namespace {

double positive(ConfigSection& s, const std::string& key, double def) {
  const double v = s.get<double>(key, def);
  if (!(v > 0.0) || !std::isfinite(v)) s.fail(key, "must be finite and > 0");
  return v;
}

void check_sign(ConfigSection& s, const std::string& key, int v) {
  if (v != 1 && v != -1) s.fail(key, "must be 1 or -1");
}

// validate() functions throw std::invalid_argument("<section>.<key> ..."): add the file.
template <class F>
void validated(const ConfigSection& s, F&& f) {
  try {
    f();
  } catch (const std::invalid_argument& e) {
    throw ConfigError(s.file() + ": " + s.path() + "." + e.what());
  }
}

}  // namespace

RigConfig read_rig_config(ConfigSection s) {
  RigConfig c;
  c.hardware = s.get<std::string>("hardware", c.hardware);
  if (c.hardware != "gpio" && c.hardware != "simulated")
    s.fail("hardware", "must be 'gpio' (the Raspberry Pi's pins) or 'simulated', got '" + c.hardware + "'");
  c.dt = positive(s, "dt", c.dt);
  if (c.dt > 1.0) s.fail("dt", "must be <= 1 s");
  c.amplitude = positive(s, "amplitude", c.amplitude);
  c.hard_margin = positive(s, "hard_margin", c.hard_margin);
  c.soft_margin = s.get<double>("soft_margin", c.soft_margin);
  if (!(c.soft_margin >= 0.0)) s.fail("soft_margin", "must be >= 0");
  c.fault_on_encoder_error = s.get<bool>("fault_on_encoder_error", c.fault_on_encoder_error);
  c.motor_timeout_s = s.get<double>("motor_timeout_s", c.motor_timeout_s);
  if (!(c.motor_timeout_s >= 0.0)) s.fail("motor_timeout_s", "must be >= 0 (0 disables)");

  {
    auto p = s.child("pins");
    c.pins.chip = p.get<std::string>("chip", c.pins.chip);
    for (auto [key, field] : {std::pair{"enable", &c.pins.enable}, {"direction", &c.pins.direction},
                              {"left_switch", &c.pins.left_switch}, {"right_switch", &c.pins.right_switch},
                              {"cart_a", &c.pins.cart_a}, {"cart_b", &c.pins.cart_b},
                              {"pendulum_a", &c.pins.pendulum_a}, {"pendulum_b", &c.pins.pendulum_b}}) {
      const int v = p.get<int>(key, static_cast<int>(*field));
      if (v < 0 || v > 511) p.fail(key, "must be a line offset in [0, 511]");
      *field = static_cast<unsigned>(v);
    }
    c.pins.switch_active_low = p.get<bool>("switch_active_low", c.pins.switch_active_low);
    for (auto [key, field] : {std::pair{"switch_bias", &c.pins.switch_bias},
                              {"encoder_bias", &c.pins.encoder_bias}}) {
      *field = p.get<std::string>(key, *field);
      if (*field != "as-is" && *field != "disabled" && *field != "pull-up" && *field != "pull-down")
        p.fail(key, "must be one of as-is, disabled, pull-up, pull-down");
    }
    p.finish();
  }
  {
    auto p = s.child("pwm");
    c.pwm.root = p.get<std::string>("sysfs_root", c.pwm.root.string());
    c.pwm.chip = p.get<int>("chip", c.pwm.chip);
    c.pwm.channel = p.get<int>("channel", c.pwm.channel);
    if (c.pwm.chip < 0) p.fail("chip", "must be >= 0");
    if (c.pwm.channel < 0) p.fail("channel", "must be >= 0");
    c.pwm.frequency_hz = positive(p, "frequency_hz", c.pwm.frequency_hz);
    c.pwm.export_wait_ms = p.get<int>("export_wait_ms", c.pwm.export_wait_ms);
    p.finish();
  }
  {
    auto e = s.child("encoders");
    c.encoders.metres_per_count = positive(e, "metres_per_count", c.encoders.metres_per_count);
    c.encoders.pendulum_counts_per_rev = e.get<int>("pendulum_counts_per_rev", c.encoders.pendulum_counts_per_rev);
    if (c.encoders.pendulum_counts_per_rev < 4) e.fail("pendulum_counts_per_rev", "must be >= 4");
    c.encoders.cart_direction = e.get<int>("cart_direction", c.encoders.cart_direction);
    check_sign(e, "cart_direction", c.encoders.cart_direction);
    c.encoders.pendulum_direction = e.get<int>("pendulum_direction", c.encoders.pendulum_direction);
    check_sign(e, "pendulum_direction", c.encoders.pendulum_direction);
    c.encoders.holdback_us = e.get<double>("holdback_us", c.encoders.holdback_us);
    if (!(c.encoders.holdback_us >= 0.0)) e.fail("holdback_us", "must be >= 0");
    e.finish();
  }
  {
    auto m = s.child("motor");
    c.motor.supply_voltage = m.get<double>("supply_voltage", c.motor.supply_voltage);
    c.motor.pwm_range = m.get<double>("pwm_range", c.motor.pwm_range);
    c.motor.deadzone_negative = m.get<double>("deadzone_negative", c.motor.deadzone_negative);
    c.motor.deadzone_positive = m.get<double>("deadzone_positive", c.motor.deadzone_positive);
    c.motor.max_voltage = m.get<double>("max_voltage", c.motor.max_voltage);
    m.finish();
    validated(s, [&] { validate(c.motor); });
  }
  if (c.amplitude > c.motor.max_voltage) s.fail("amplitude", "must be <= motor.max_voltage");
  {
    auto f = s.child("filter");
    c.filter.enabled = f.get<bool>("enabled", c.filter.enabled);
    c.filter.cutoff_hz = positive(f, "cutoff_hz", c.filter.cutoff_hz);
    c.filter.publish_filtered = f.get<bool>("publish_filtered", c.filter.publish_filtered);
    if (c.filter.enabled && !(c.filter.cutoff_hz < 0.5 / c.dt))
      f.fail("cutoff_hz", "must be below half the loop rate, " + std::to_string(0.5 / c.dt) +
                              " Hz at dt = " + std::to_string(c.dt) + " s");
    f.finish();
  }
  {
    auto h = s.child("homing");
    HomingConfig& k = c.homing;
    k.on_activate = h.get<bool>("on_activate", k.on_activate);
    if (h.has("period_s")) {
      // Homing used to run its own 1 kHz loop; it is now stepped by the control loop's ticks.
      (void)h.get<double>("period_s", 0.0);
      spdlog::warn("{}: {}.homing.period_s is ignored (homing advances once per {}.dt); remove it",
                   s.file(), s.path(), s.path());
    }
    for (auto [key, field] :
         {std::pair{"fast_voltage", &k.fast_voltage},
          {"slow_voltage", &k.slow_voltage}, {"backoff", &k.backoff},
          {"seek_timeout_s", &k.seek_timeout_s}, {"centre_gain", &k.centre_gain},
          {"centre_min_voltage", &k.centre_min_voltage}, {"centre_max_voltage", &k.centre_max_voltage},
          {"centre_tolerance", &k.centre_tolerance}, {"hold_s", &k.hold_s},
          {"max_wait_s", &k.max_wait_s}, {"expected_half_length", &k.expected_half_length},
          {"length_tolerance", &k.length_tolerance}})
      *field = h.get<double>(key, *field);
    k.still_counts = h.get<int>("still_counts", k.still_counts);
    h.finish();
    validated(s, [&] { validate(k); });
  }
  {
    auto r = s.child("reset");
    ResetConfig& k = c.reset;
    for (auto [key, field] :
         {std::pair{"centre_gain", &k.centre_gain}, {"centre_min_voltage", &k.centre_min_voltage},
          {"centre_max_voltage", &k.centre_max_voltage}, {"x_tolerance", &k.x_tolerance},
          {"theta_tolerance", &k.theta_tolerance}, {"thetadot_tolerance", &k.thetadot_tolerance},
          {"hold_s", &k.hold_s}, {"max_wait_s", &k.max_wait_s}})
      *field = r.get<double>(key, *field);
    r.finish();
    validated(s, [&] { validate(k); });
  }
  c.encoder_priority = s.get<int>("encoder_priority", c.encoder_priority);
  if (c.encoder_priority < 0 || c.encoder_priority > 99)
    s.fail("encoder_priority", "must be in [0, 99] (0: normal scheduling)");
  {
    auto l = s.child("legacy");
    c.legacy.enabled = l.get<bool>("enabled", c.legacy.enabled);
    c.legacy.host = l.get<std::string>("host", c.legacy.host);
    for (auto [key, field] : {std::pair{"state_port", &c.legacy.state_port},
                              {"command_port", &c.legacy.command_port}}) {
      *field = l.get<int>(key, *field);
      if (*field < 1 || *field > 65535) l.fail(key, "must be a TCP port in 1 .. 65535");
    }
    if (c.legacy.state_port == c.legacy.command_port) l.fail("command_port", "must differ from state_port");
    c.legacy.max_idle_s = positive(l, "max_idle_s", c.legacy.max_idle_s);
    l.finish();
  }
  {
    auto m = s.child("simulated");
    SimRigConfig& k = c.simulated;
    if (m.has("model")) k.model = read_model(m.child("model"));
    k.model.dt = c.dt;  // unused by the rig (it sub-steps); keeps validate() meaningful
    k.substep_s = m.get<double>("substep_s", k.substep_s);
    k.switch_position = m.get<double>("switch_position", c.homing.expected_half_length);
    k.end_stop = m.get<double>("end_stop", k.switch_position + 0.017);
    k.metres_per_count = c.encoders.metres_per_count;
    k.pendulum_counts_per_rev = c.encoders.pendulum_counts_per_rev;
    k.cart_direction = m.get<int>("cart_direction", k.cart_direction);
    check_sign(m, "cart_direction", k.cart_direction);
    if (m.has("start")) {
      const auto v = m.get<std::vector<double>>("start", {});
      if (v.size() != 4) m.fail("start", "must be [x, xdot, theta, thetadot]");
      k.start = {v[0], v[1], v[2], v[3]};
    }
    // The simulated motor has the dead zone the offsets compensate, unless told otherwise.
    k.motor = c.motor;
    k.motor.deadzone_negative = m.get<double>("motor_deadzone_negative", c.motor.deadzone_negative);
    k.motor.deadzone_positive = m.get<double>("motor_deadzone_positive", c.motor.deadzone_positive);
    k.pace_wall_clock = m.get<bool>("pace_wall_clock", k.pace_wall_clock);
    if (m.has("hand")) {
      auto h = m.child("hand");
      k.hand.angle = h.get<double>("angle", k.hand.angle);
      k.hand.rest_s = h.get<double>("rest_s", k.hand.rest_s);
      k.hand.lift_s = h.get<double>("lift_s", k.hand.lift_s);
      k.hand.hold_s = h.get<double>("hold_s", k.hand.hold_s);
      k.hand.times = h.get<int>("times", k.hand.times);
      h.finish();
    }
    c.simulated_lockstep = m.get<bool>("lockstep", c.simulated_lockstep);
    m.finish();
    try {
      validate(k);
    } catch (const std::invalid_argument& e) {
      throw ConfigError(s.file() + ": " + s.path() + ".simulated: " + e.what());
    }
  }
  s.finish();
  return c;
}

}  // namespace pendulum::lli::hw
