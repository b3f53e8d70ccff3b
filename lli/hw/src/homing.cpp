#include "pendulum/lli/hw/homing.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <stdexcept>

namespace pendulum::lli::hw {
namespace {

void need(bool ok, const char* section, const char* key, const char* why) {
  if (!ok) throw std::invalid_argument(std::string(section) + "." + key + " " + why);
}

std::string fmt(const char* f, double a, double b = 0.0, double c = 0.0) {
  char buf[320];
  std::snprintf(buf, sizeof buf, f, a, b, c);
  return buf;
}

double seconds(std::int64_t ns) { return static_cast<double>(ns) * 1e-9; }

}  // namespace

void validate(const HomingConfig& c) {
  const char* s = "homing";
  need(c.fast_voltage > 0 && c.fast_voltage <= 12, s, "fast_voltage", "must be in (0, 12] V");
  need(c.slow_voltage > 0 && c.slow_voltage <= c.fast_voltage, s, "slow_voltage",
       "must be in (0, fast_voltage]");
  need(c.backoff > 0 && c.backoff < 0.2, s, "backoff", "must be in (0, 0.2) m");
  need(c.seek_timeout_s > 0, s, "seek_timeout_s", "must be > 0");
  need(c.centre_gain > 0, s, "centre_gain", "must be > 0");
  need(c.centre_min_voltage >= 0 && c.centre_min_voltage <= c.centre_max_voltage, s,
       "centre_min_voltage", "must be in [0, centre_max_voltage]");
  need(c.centre_max_voltage > 0 && c.centre_max_voltage <= 12, s, "centre_max_voltage",
       "must be in (0, 12] V");
  need(c.centre_tolerance > 0, s, "centre_tolerance", "must be > 0");
  need(c.still_counts >= 0, s, "still_counts", "must be >= 0");
  need(c.hold_s > 0, s, "hold_s", "must be > 0");
  need(c.max_wait_s >= c.hold_s, s, "max_wait_s", "must be >= hold_s");
  need(c.expected_half_length > 0.05, s, "expected_half_length", "must be > 0.05 m");
  need(c.length_tolerance > 0, s, "length_tolerance", "must be > 0");
}

void validate(const ResetConfig& c) {
  const char* s = "reset";
  need(c.centre_gain > 0, s, "centre_gain", "must be > 0");
  need(c.centre_min_voltage >= 0 && c.centre_min_voltage <= c.centre_max_voltage, s,
       "centre_min_voltage", "must be in [0, centre_max_voltage]");
  need(c.centre_max_voltage > 0 && c.centre_max_voltage <= 12, s, "centre_max_voltage",
       "must be in (0, 12] V");
  need(c.x_tolerance > 0, s, "x_tolerance", "must be > 0");
  need(c.theta_tolerance > 0, s, "theta_tolerance", "must be > 0");
  need(c.thetadot_tolerance > 0, s, "thetadot_tolerance", "must be > 0");
  need(c.hold_s > 0, s, "hold_s", "must be > 0");
  need(c.max_wait_s >= c.hold_s, s, "max_wait_s", "must be >= hold_s");
}

double centring_voltage(double x, double gain, double min_v, double max_v, double tolerance) {
  if (std::fabs(x) <= tolerance) return 0.0;
  const double v = std::clamp(gain * std::fabs(x), min_v, max_v);
  return x > 0 ? -v : v;
}

Homing::Homing(const HomingConfig& c, double metres_per_count) : c_(c), mpc_(metres_per_count) {
  validate(c_);
  if (!(mpc_ > 0)) throw std::invalid_argument("encoders.metres_per_count must be > 0");
}

const char* Homing::name(Phase p) {
  switch (p) {
    case Phase::start: return "start";
    case Phase::leave_switch: return "leave_switch";
    case Phase::seek_left_fast: return "seek_left_fast";
    case Phase::back_off_left: return "back_off_left";
    case Phase::seek_left_slow: return "seek_left_slow";
    case Phase::seek_right_fast: return "seek_right_fast";
    case Phase::back_off_right: return "back_off_right";
    case Phase::seek_right_slow: return "seek_right_slow";
    case Phase::centre: return "centre";
    case Phase::settle: return "settle";
    case Phase::done: return "done";
    case Phase::failed: return "failed";
  }
  return "?";
}

void Homing::enter(Phase p, const HomingInput& in) {
  phase_ = p;
  phase_start_ns_ = in.t_ns;
  phase_start_count_ = in.cart_count;
  window_start_ns_ = in.t_ns;
  window_min_ = window_max_ = in.pendulum_count;
}

double Homing::fail(std::string why) {
  phase_ = Phase::failed;
  failure_ = "homing failed: " + why;
  return 0.0;
}

double Homing::step(const HomingInput& in) {
  if (finished()) return 0.0;
  if (in.left && in.right)
    return fail("both limit switches read pressed (wiring, or pins.switch_active_low is wrong)");
  const double elapsed = seconds(in.t_ns - phase_start_ns_);
  const double moved = (in.cart_count - phase_start_count_) * mpc_;
  const bool seeking = phase_ != Phase::start && phase_ != Phase::centre && phase_ != Phase::settle;
  if (seeking && elapsed > c_.seek_timeout_s)
    return fail(std::string("phase ") + name(phase_) +
                fmt(" did not finish within %.0f s (the cart moved %.3f m): check the motor "
                    "supply, the enable line and the switches",
                    c_.seek_timeout_s, moved));
  // A motor or encoder wired the other way shows as counts moving against the drive.
  auto against = [&](double sign) { return sign * moved < -0.01; };

  switch (phase_) {
    case Phase::start:
      enter(in.left || in.right ? Phase::leave_switch : Phase::seek_left_fast, in);
      return step(in);
    case Phase::leave_switch:
      if (!in.left && !in.right && std::fabs(moved) > c_.backoff) {
        enter(Phase::seek_left_fast, in);
        return step(in);
      }
      return in.left ? c_.slow_voltage : (in.right ? -c_.slow_voltage : (moved >= 0 ? c_.slow_voltage : -c_.slow_voltage));
    case Phase::seek_left_fast:
    case Phase::seek_left_slow: {
      if (in.right)
        return fail("the right switch closed while driving left: the motor polarity or the two "
                    "switch pins are swapped");
      if (against(-1.0))
        return fail("the cart count grows while the cart is driven left: set "
                    "encoders.cart_direction to the opposite sign (or swap the encoder's A/B)");
      if (in.left) {
        if (phase_ == Phase::seek_left_fast) {
          enter(Phase::back_off_left, in);
          return c_.slow_voltage;
        }
        result_.left_count = in.cart_count;
        enter(Phase::seek_right_fast, in);
        return c_.fast_voltage;
      }
      return phase_ == Phase::seek_left_fast ? -c_.fast_voltage : -c_.slow_voltage;
    }
    case Phase::back_off_left:
      if (!in.left && moved > c_.backoff) {
        enter(Phase::seek_left_slow, in);
        return -c_.slow_voltage;
      }
      return c_.slow_voltage;
    case Phase::seek_right_fast:
    case Phase::seek_right_slow: {
      if (in.left && moved > c_.backoff)
        return fail("the left switch closed while driving right: the switch pins are swapped");
      if (against(+1.0))
        return fail("the cart count falls while the cart is driven right: set "
                    "encoders.cart_direction to the opposite sign (or swap the encoder's A/B)");
      if (in.right) {
        if (phase_ == Phase::seek_right_fast) {
          enter(Phase::back_off_right, in);
          return -c_.slow_voltage;
        }
        result_.right_count = in.cart_count;
        const double half = 0.5 * (result_.right_count - result_.left_count) * mpc_;
        if (std::fabs(half - c_.expected_half_length) > c_.length_tolerance)
          return fail(fmt("measured half track length %.4f m, expected %.4f +- %.4f m: check "
                          "encoders.metres_per_count and homing.expected_half_length",
                          half, c_.expected_half_length, c_.length_tolerance));
        result_.half_length = half;
        result_.cart_zero_count = 0.5 * static_cast<double>(result_.left_count + result_.right_count);
        enter(Phase::centre, in);
        return step(in);
      }
      return phase_ == Phase::seek_right_fast ? c_.fast_voltage : c_.slow_voltage;
    }
    case Phase::back_off_right:
      if (!in.right && moved < -c_.backoff) {
        enter(Phase::seek_right_slow, in);
        return c_.slow_voltage;
      }
      return -c_.slow_voltage;
    case Phase::centre: {
      // It starts on the right switch, so that one only counts once the cart has left it.
      if (in.left || (in.right && std::fabs(moved) > c_.backoff))
        return fail("a limit switch closed while driving to the middle");
      const double x = x_of(in.cart_count);
      if (elapsed > c_.seek_timeout_s)
        return fail(fmt("the cart did not reach the middle within %.0f s (x = %.4f m)",
                        c_.seek_timeout_s, x));
      const double v = centring_voltage(x, c_.centre_gain, c_.centre_min_voltage,
                                        c_.centre_max_voltage, c_.centre_tolerance);
      if (v == 0.0) enter(Phase::settle, in);
      return v;
    }
    case Phase::settle: {
      window_min_ = std::min(window_min_, in.pendulum_count);
      window_max_ = std::max(window_max_, in.pendulum_count);
      if (window_max_ - window_min_ > c_.still_counts) {
        const double swing = static_cast<double>(window_max_ - window_min_);
        if (elapsed > c_.max_wait_s)
          return fail(fmt("the pendulum is still moving after %.0f s (it swept %.0f counts within "
                          "%.1f s); stop it by hand and request homing again",
                          c_.max_wait_s, swing, c_.hold_s));
        window_start_ns_ = in.t_ns;
        window_min_ = window_max_ = in.pendulum_count;
      } else if (seconds(in.t_ns - window_start_ns_) >= c_.hold_s) {
        result_.pendulum_zero_count = in.pendulum_count;
        phase_ = Phase::done;
      } else if (elapsed > c_.max_wait_s) {
        return fail(fmt("the pendulum did not stay still for %.1f s within %.0f s", c_.hold_s,
                        c_.max_wait_s));
      }
      return 0.0;
    }
    case Phase::done:
    case Phase::failed:
      break;
  }
  return 0.0;
}

void ResetSequencer::start(std::int64_t t_ns) {
  phase_ = Phase::centre;
  start_ns_ = t_ns;
  still_since_ns_ = -1;
  timed_out_ = false;
  waited_s_ = 0.0;
}

double ResetSequencer::step(std::int64_t t_ns, double x, double xdot, double theta, double thetadot) {
  if (phase_ == Phase::done) return 0.0;
  waited_s_ = seconds(t_ns - start_ns_);
  if (waited_s_ > c_.max_wait_s) {
    timed_out_ = true;
    phase_ = Phase::done;
    return 0.0;
  }
  if (phase_ == Phase::centre) {
    const double v = centring_voltage(x, c_.centre_gain, c_.centre_min_voltage,
                                      c_.centre_max_voltage, 0.5 * c_.x_tolerance);
    if (v != 0.0 || std::fabs(xdot) > 0.01) return v;
    phase_ = Phase::settle;
  }
  const bool still = std::fabs(theta) < c_.theta_tolerance &&
                     std::fabs(thetadot) < c_.thetadot_tolerance && std::fabs(x) < c_.x_tolerance;
  if (!still) {
    still_since_ns_ = -1;
    // The cart may have been pushed off centre by the swinging pendulum.
    if (std::fabs(x) >= c_.x_tolerance) phase_ = Phase::centre;
    return 0.0;
  }
  if (still_since_ns_ < 0) still_since_ns_ = t_ns;
  if (seconds(t_ns - still_since_ns_) >= c_.hold_s) phase_ = Phase::done;
  return 0.0;
}

}  // namespace pendulum::lli::hw
