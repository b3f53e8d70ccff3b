#include "pendulum/lli/hw/rig_backend.hpp"

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <numbers>

#include <spdlog/spdlog.h>

#include "pendulum/lli/hw/safe_stop.hpp"

namespace pendulum::lli::hw {
namespace {

constexpr double kTwoPi = 2.0 * std::numbers::pi;

double wrap(double a) {
  a = std::remainder(a, kTwoPi);
  return a <= -std::numbers::pi ? a + kTwoPi : a;
}

// Static strings for Backend::reset_phase() (the service status and the daemon's log).
const char* homing_phase(Homing::Phase p) {
  switch (p) {
    case Homing::Phase::start: return "homing: start";
    case Homing::Phase::leave_switch: return "homing: leaving a pressed switch";
    case Homing::Phase::seek_left_fast: return "homing: seeking the left switch";
    case Homing::Phase::back_off_left: return "homing: backing off the left switch";
    case Homing::Phase::seek_left_slow: return "homing: approaching the left switch slowly";
    case Homing::Phase::seek_right_fast: return "homing: seeking the right switch";
    case Homing::Phase::back_off_right: return "homing: backing off the right switch";
    case Homing::Phase::seek_right_slow: return "homing: approaching the right switch slowly";
    case Homing::Phase::centre: return "homing: driving to the middle";
    case Homing::Phase::settle: return "homing: waiting for the pendulum to hang still";
    case Homing::Phase::done: return "homing: done";
    case Homing::Phase::failed: return "homing: failed";
  }
  return "homing";
}

void enable_low_hook(void* out) noexcept { static_cast<DigitalOut*>(out)->force_low(); }

}  // namespace

RigBackend::RigBackend(const RigConfig& config, RigHardware hardware)
    : config_(config),
      hw_(std::move(hardware)),
      motor_(*hw_.enable, *hw_.direction, *hw_.pwm, config.motor),
      reset_(config.reset) {
  // Whatever state the pins were in, the motor is off before anything else happens.
  motor_.disable();
  safe_stop_ = register_safe_stop(&enable_low_hook, hw_.enable);
  hw_.direction->write(false);
  if (!hw_.pwm->enabled()) hw_.pwm->set_enabled(true);  // running at duty 0; enable gates it

  cart_ = std::make_unique<Encoder>(*hw_.cart_encoder);
  pendulum_ = std::make_unique<Encoder>(*hw_.pendulum_encoder);
  if (config_.filter.enabled) {
    const double fs = 1.0 / config_.dt;
    for (auto* f : {&f_x_, &f_theta_, &f_xdot_, &f_thetadot_}) f->emplace(config_.filter.cutoff_hz, fs);
  }
  hard_limit_ = config_.homing.expected_half_length - config_.hard_margin;
  soft_limit_ = hard_limit_ - config_.soft_margin;

  info_.kind = "rig";
  char d[256];
  if (hw_.simulated)
    std::snprintf(d, sizeof d, "simulated rig (%s model, edges from %.0f us sub-steps, U = %.2f V)",
                  std::string(sim::to_string(config_.simulated.model.model)).c_str(),
                  config_.simulated.substep_s * 1e6, config_.amplitude);
  else
    std::snprintf(d, sizeof d, "Raspberry Pi rig (%s, PWM pwmchip%d/pwm%d at %.0f Hz, U = %.2f V)",
                  config_.pins.chip.c_str(), config_.pwm.chip, config_.pwm.channel,
                  config_.pwm.frequency_hz, config_.amplitude);
  info_.description = d;
  info_.dt = config_.dt;
  info_.amplitude = config_.amplitude;
  info_.max_voltage = config_.motor.max_voltage;
  info_.track_limit = hard_limit_;
  info_.lockstep = hw_.simulated != nullptr && config_.simulated_lockstep;
  info_.arbitrary_reset = false;
  if (config_.legacy.enabled) {
    legacy_context_ = std::make_unique<zmq::context_t>(1);
    try {
      legacy_ = std::make_unique<LegacyBridge>(*legacy_context_, config_.legacy, config_.motor);
    } catch (const zmq::error_t& e) {
      throw std::runtime_error("rig.legacy: cannot bind tcp://" + config_.legacy.host + ":" +
                               std::to_string(config_.legacy.state_port) + "/" +
                               std::to_string(config_.legacy.command_port) + ": " + e.what());
    }
    spdlog::info("rig: legacy pendule_pi ports: state {} (PUB), commands {} (SUB)",
                 legacy_->state_endpoint(), legacy_->command_endpoint());
    legacy_->start();
  }
}

RigBackend::~RigBackend() {
  deactivate();
  if (legacy_) legacy_->stop();
  unregister_safe_stop(safe_stop_);
}

std::string RigBackend::fault_reason() const {
  if (state_.load() != BackendState::fault) return {};
  if (loop_fault_) return fault_;
  char why[160];
  std::snprintf(why, sizeof why, "motor watchdog: no command for %.3f s while driving (control thread stalled)",
                static_cast<double>(watchdog_age_ns_.load()) * 1e-9);
  return why;
}

void RigBackend::latch_fault(const char* reason) noexcept {
  motor_.disable();
  applied_ = 0.0;
  driving_.store(false);
  procedure_ = Procedure::none;
  BackendState s = state_.load();
  while (s != BackendState::fault) {
    if (state_.compare_exchange_weak(s, BackendState::fault)) {
      std::snprintf(fault_, sizeof fault_, "%s", reason);
      loop_fault_ = true;
      ++stats_.faults;
      break;
    }
  }
}

RigBackend::Counts RigBackend::sample_pins() {
  if (!hw_.threaded_encoders) {
    cart_->poll();
    pendulum_->poll();
  }
  Counts c;
  c.cart = config_.encoders.cart_direction * cart_->read().count;
  c.pendulum = config_.encoders.pendulum_direction * pendulum_->read().count;
  c.left = hw_.left_switch->read();
  c.right = hw_.right_switch->read();
  return c;
}

void RigBackend::measure(std::int64_t t_ns, const Counts& c, bool first) {
  const double mpc = config_.encoders.metres_per_count;
  const double rad_per_count = kTwoPi / config_.encoders.pendulum_counts_per_rev;
  const double x = (static_cast<double>(c.cart) - homing_.cart_zero_count) * mpc;
  const double theta_u = static_cast<double>(c.pendulum - homing_.pendulum_zero_count) * rad_per_count;
  double xdot = 0.0, thetadot = 0.0;
  if (!first && t_ns > prev_t_ns_) {
    const double dt = static_cast<double>(t_ns - prev_t_ns_) * 1e-9;
    xdot = static_cast<double>(c.cart - prev_cart_) * mpc / dt;
    thetadot = static_cast<double>(c.pendulum - prev_pendulum_) * rad_per_count / dt;
  }
  raw_ = {x, xdot, wrap(theta_u), thetadot};
  if (f_x_) {
    if (first) {
      f_x_->reset(x);
      f_theta_->reset(theta_u);
      f_xdot_->reset(0.0);
      f_thetadot_->reset(0.0);
    }
    theta_unwrapped_filtered_ = f_theta_->filter(theta_u);
    filtered_ = {f_x_->filter(x), f_xdot_->filter(xdot), wrap(theta_unwrapped_filtered_),
                 f_thetadot_->filter(thetadot)};
  } else {
    filtered_ = raw_;
  }
  prev_t_ns_ = t_ns;
  prev_cart_ = c.cart;
  prev_pendulum_ = c.pendulum;
  have_previous_ = true;
}

Sample RigBackend::read(const Tick& tick) noexcept {
  const std::int64_t entered = wall_.now_ns();
  std::int64_t t_ns = entered;
  if (hw_.simulated) {
    // The simulated rig's physics follows the daemon's ticks, period by period.
    hw_.simulated->sleep_until(hw_.simulated->now_ns() +
                                  static_cast<std::int64_t>(tick.periods) * base::seconds_to_ns(config_.dt));
    t_ns = hw_.simulated->now_ns();
  } else {
    const std::int64_t late = entered - tick.now_ns;
    stats_.max_latency_ns = std::max(stats_.max_latency_ns, late);
    stats_.mean_latency_ns += (static_cast<double>(late) - stats_.mean_latency_ns) /
                              static_cast<double>(stats_.ticks + 1);
  }
  if (stats_.ticks > 0) {
    const std::int64_t expected = static_cast<std::int64_t>(tick.periods) * base::seconds_to_ns(config_.dt);
    stats_.max_jitter_ns = std::max<std::int64_t>(stats_.max_jitter_ns, std::llabs(tick.now_ns - last_tick_ns_ - expected));
  }
  if (tick.periods > 1) stats_.overruns += tick.periods - 1;
  ++stats_.ticks;
  last_tick_ns_ = tick.now_ns;

  if (state_.load() == BackendState::fault && !loop_fault_ && !watchdog_fault_counted_) {
    // The motor watchdog's thread latched it (and forced the enable line low): catch up.
    watchdog_fault_counted_ = true;
    ++stats_.faults;
    motor_.disable();
    applied_ = 0.0;
    procedure_ = Procedure::none;
  }
  Counts c;
  try {
    c = sample_pins();
  } catch (...) {
    latch_fault("reading the pins failed (GPIO error)");
    return {filtered_, true};
  }
  last_counts_ = c;
  measure(t_ns, c, !have_previous_);

  const double x = raw_.x;
  limit_engaged_ = c.left || c.right || (homed_ && std::fabs(x) > hard_limit_);
  if (state_.load() == BackendState::active && homed_ && procedure_ != Procedure::homing) {
    char why[160];
    if (c.left || c.right) {
      std::snprintf(why, sizeof why, "%s limit switch closed at x = %.4f m", c.left ? "left" : "right", x);
      latch_fault(why);
    } else if (std::fabs(x) > hard_limit_) {
      std::snprintf(why, sizeof why, "hard limit: |x| = %.4f m > %.4f m", std::fabs(x), hard_limit_);
      latch_fault(why);
    }
  }
  const EncoderReading rc = cart_->read(), rp = pendulum_->read();
  const std::uint64_t errors = rc.illegal + rc.redundant + rc.dropped + rp.illegal + rp.redundant + rp.dropped;
  if (errors != reported_encoder_errors_) {
    reported_encoder_errors_ = errors;
    if (config_.fault_on_encoder_error && state_.load() == BackendState::active)
      latch_fault("encoder error: lost or illegal edges (see statistics)");
  }
  stats_.max_read_ns = std::max(stats_.max_read_ns, wall_.now_ns() - entered);
  const bool use_filtered = config_.filter.enabled && config_.filter.publish_filtered;
  const sim::State& published = use_filtered ? filtered_ : raw_;
  if (legacy_) legacy_->post_state(static_cast<double>(t_ns) * 1e-9, published);
  return {published, limit_engaged_};
}

void RigBackend::write(double voltage) noexcept {
  last_write_ns_.store(hw_.clock->now_ns(), std::memory_order_relaxed);
  if (state_.load() != BackendState::active || !std::isfinite(voltage)) voltage = 0.0;
  if (state_.load() == BackendState::fault && motor_.enabled()) motor_.disable();
  // Homing drives to the switches on purpose, before x means anything: its own checks apply.
  if (procedure_ != Procedure::homing &&
      ((raw_.x > soft_limit_ && voltage > 0.0) || (raw_.x < -soft_limit_ && voltage < 0.0))) {
    voltage = 0.0;
    ++stats_.soft_limit_zeroed;
  }
  try {
    const DutyCommand cmd = motor_.apply(voltage);
    applied_ = cmd.applied_voltage;
    driving_.store(motor_.enabled() && cmd.duty != 0.0, std::memory_order_relaxed);
  } catch (...) {
    latch_fault("writing the motor pins failed (PWM or GPIO error)");
  }
}

void RigBackend::check_motor_watchdog(std::int64_t now_ns) noexcept {
  if (config_.motor_timeout_s <= 0.0 || state_.load() != BackendState::active) return;
  const std::int64_t age = now_ns - last_write_ns_.load(std::memory_order_relaxed);
  if (age <= base::seconds_to_ns(config_.motor_timeout_s)) return;
  if (!driving_.load(std::memory_order_relaxed)) return;  // nothing is driven: nothing to stop
  // The loop is stuck (or far too late): stop the motor from here, without touching its state.
  hw_.enable->force_low();
  watchdog_age_ns_.store(age);
  BackendState expected = BackendState::active;
  state_.compare_exchange_strong(expected, BackendState::fault);
}

void RigBackend::start_homing() {
  spdlog::info("rig: homing (find both switches, centre, wait for the pendulum to hang still)");
  homed_ = false;
  homing_ = {};
  homing_run_.emplace(config_.homing, config_.encoders.metres_per_count);
  procedure_ = Procedure::homing;
  have_previous_ = false;
}

void RigBackend::finish_homing() noexcept {
  procedure_ = Procedure::none;
  try {
    motor_.apply(0.0);
  } catch (...) {
  }
  applied_ = 0.0;
  driving_.store(false);
  if (!homing_run_->succeeded()) {
    try {
      spdlog::error("rig: {}", homing_run_->failure());
    } catch (...) {
    }
    latch_fault(homing_run_->failure().c_str());
    return;
  }
  homing_ = homing_run_->result();
  homed_ = true;
  ++stats_.homings;
  hard_limit_ = std::min(config_.homing.expected_half_length, homing_.half_length) - config_.hard_margin;
  soft_limit_ = hard_limit_ - config_.soft_margin;
  have_previous_ = false;
  try {
    spdlog::info("rig: homed: track {:.4f} m between switches, x = 0 at count {:.1f}, theta = 0 at count {}",
                 2.0 * homing_.half_length, homing_.cart_zero_count, homing_.pendulum_zero_count);
  } catch (...) {
  }
}

Status RigBackend::activate() {
  if (state_.load() == BackendState::fault) return Status::error(Status::Code::fault, fault_reason());
  if (state_.load() == BackendState::active) return Status::success();
  try {
    if (config_.homing.on_activate) {
      start_homing();
    } else if (!homed_) {
      // No homing: the power-on position is x = 0 and the current angle theta = 0 (bench use).
      const Counts c = sample_pins();
      homing_.cart_zero_count = static_cast<double>(c.cart);
      homing_.pendulum_zero_count = c.pendulum;
      homing_.half_length = config_.homing.expected_half_length;
      homed_ = true;
      spdlog::warn("rig: homing.on_activate is false: x = 0 and theta = 0 where the rig is now");
    }
    motor_.enable();
  } catch (const std::exception& e) {
    motor_.disable();
    procedure_ = Procedure::none;
    return Status::error(Status::Code::fault, std::string("the rig did not start: ") + e.what());
  }
  applied_ = 0.0;
  last_write_ns_.store(hw_.clock->now_ns());
  have_previous_ = false;
  state_.store(BackendState::active);
  start_threads();
  return Status::success();
}

void RigBackend::log_statistics() noexcept {
  if (stats_.ticks == logged_ticks_) return;
  logged_ticks_ = stats_.ticks;
  try {
    const RigStatistics s = statistics();
    spdlog::info("rig: {} ticks, {} overruns, latency max {:.3f} ms mean {:.3f} ms, jitter max {:.3f} ms, "
                 "read() max {:.3f} ms, encoder errors cart {}/{}/{} pendulum {}/{}/{} "
                 "(illegal/lost/dropped), soft-limit zeroed {}, faults {}, homings {}, resets {}",
                 s.ticks, s.overruns, s.max_latency_ns * 1e-6, s.mean_latency_ns * 1e-6,
                 s.max_jitter_ns * 1e-6, s.max_read_ns * 1e-6, s.cart.illegal, s.cart.redundant,
                 s.cart.dropped, s.pendulum.illegal, s.pendulum.redundant, s.pendulum.dropped,
                 s.soft_limit_zeroed, s.faults, s.homings, s.resets);
  } catch (...) {
  }
}

void RigBackend::deactivate() noexcept {
  stop_threads();
  motor_.disable();
  applied_ = 0.0;
  driving_.store(false);
  procedure_ = Procedure::none;
  if (state_.load() == BackendState::active) state_.store(BackendState::inactive);
  log_statistics();
}

Status RigBackend::clear_fault() {
  if (state_.load() != BackendState::fault) return Status::success();
  spdlog::warn("rig: clearing fault '{}': re-homing", fault_reason());
  try {
    start_homing();
    motor_.disable();
    motor_.enable();
  } catch (const std::exception& e) {
    motor_.disable();
    procedure_ = Procedure::none;
    return Status::error(Status::Code::fault, std::string("re-homing could not start: ") + e.what());
  }
  fault_[0] = '\0';
  loop_fault_ = false;
  watchdog_fault_counted_ = false;
  applied_ = 0.0;
  last_write_ns_.store(hw_.clock->now_ns());
  state_.store(BackendState::active);
  start_threads();
  return Status::success();
}

Status RigBackend::start_reset(const ResetRequest& request, ResetProgress& progress, Sample& reached) {
  if (request.kind == ResetRequest::Kind::state)
    return Status::error(Status::Code::unsupported,
                         "the rig can only reset from rest (hanging, cart at x = 0), not to a given state");
  reached = {raw_, limit_engaged_};
  // A reset is the explicit request that clears a latched fault (pendulum.v1 ResetRequest): the
  // rig re-homes, over the next periods; a cause that is still there fails the homing again.
  if (state_.load() == BackendState::fault) {
    const Status cleared = clear_fault();
    if (!cleared.ok()) return cleared;
    ++stats_.resets;
    progress = ResetProgress::in_progress;
    return Status::success();
  }
  if (state_.load() != BackendState::active)
    return Status::error(Status::Code::unavailable, "the rig is not active");
  if (procedure_ != Procedure::none)
    return Status::error(Status::Code::unavailable, std::string("the rig is busy: ") + reset_phase());
  reset_.start(prev_t_ns_);
  procedure_ = Procedure::reset;
  ++stats_.resets;
  progress = ResetProgress::in_progress;
  return Status::success();
}

ResetProgress RigBackend::reset_tick(const Sample& /*latest*/, double& voltage) noexcept {
  voltage = 0.0;
  if (state_.load() != BackendState::active) {
    procedure_ = Procedure::none;
    return ResetProgress::done;
  }
  if (procedure_ == Procedure::homing) {
    try {
      const Counts& c = last_counts_;
      voltage = homing_run_->step({prev_t_ns_, c.cart, c.pendulum, c.left, c.right});
    } catch (...) {
      latch_fault("homing aborted (out of memory)");
      return ResetProgress::done;
    }
    if (!homing_run_->finished()) return ResetProgress::in_progress;
    voltage = 0.0;
    finish_homing();
    return ResetProgress::done;
  }
  if (procedure_ != Procedure::reset) return ResetProgress::done;
  voltage = reset_.step(prev_t_ns_, raw_.x, raw_.xdot, raw_.theta, raw_.thetadot);
  if (!reset_.done()) return ResetProgress::in_progress;
  voltage = 0.0;
  procedure_ = Procedure::none;
  if (reset_.timed_out()) {
    ++stats_.reset_timeouts;
    try {
      spdlog::warn("rig: reset: not at rest after {:.0f} s (theta = {:.3f} rad, thetadot = {:.3f} rad/s); "
                   "ready anyway", reset_.waited_s(), raw_.theta, raw_.thetadot);
    } catch (...) {
    }
  }
  return ResetProgress::done;
}

const char* RigBackend::reset_phase() const noexcept {
  switch (procedure_) {
    case Procedure::homing: return homing_phase(homing_run_->phase());
    case Procedure::reset:
      return reset_.phase() == ResetSequencer::Phase::centre ? "reset: centring the cart"
                                                             : "reset: waiting for the pendulum to hang still";
    case Procedure::none: break;
  }
  return nullptr;
}

bool RigBackend::poll_external_command(ExternalCommand& out) noexcept {
  if (!legacy_) return false;
  int pwm = 0;
  const std::uint64_t serial = legacy_->newest_command(pwm);
  if (serial == 0) return false;
  out.serial = serial;
  out.voltage = legacy_pwm_to_voltage(config_.motor, pwm);
  return true;
}

RigStatistics RigBackend::statistics() const {
  RigStatistics s = stats_;
  s.cart = cart_->read();
  s.pendulum = pendulum_->read();
  if (legacy_) {
    s.legacy_commands = legacy_->received();
    s.legacy_malformed = legacy_->malformed();
  }
  return s;
}

void RigBackend::start_threads() {
  if (hw_.threaded_encoders) {
    cart_->start_thread(config_.encoder_priority);
    pendulum_->start_thread(config_.encoder_priority);
  }
  if (hw_.simulated || config_.motor_timeout_s <= 0.0 || watchdog_running_.exchange(true)) return;
  watchdog_ = std::thread([this] {
    base::MonotonicClock clock;
    std::int64_t next = clock.now_ns();
    while (watchdog_running_.load()) {
      next += 10'000'000;
      clock.sleep_until(next);
      check_motor_watchdog(hw_.clock->now_ns());
    }
  });
}

void RigBackend::stop_threads() noexcept {
  if (watchdog_running_.exchange(false) && watchdog_.joinable()) watchdog_.join();
  cart_->stop_thread();
  pendulum_->stop_thread();
}

}  // namespace pendulum::lli::hw
