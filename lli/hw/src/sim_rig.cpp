#include "pendulum/lli/hw/sim_rig.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <stdexcept>
#include <string>

#include "pendulum/lli/hw/quadrature.hpp"

namespace pendulum::lli::hw {

void validate(const SimRigConfig& c) {
  auto bad = [](const std::string& k, const std::string& why) {
    throw std::invalid_argument("simulated rig: " + k + " " + why);
  };
  sim::validate(c.model);
  if (!(c.substep_s > 0.0 && c.substep_s <= 0.005)) bad("substep_s", "must be in (0, 0.005] s");
  if (!(c.switch_position > 0.05)) bad("switch_position", "must be > 0.05 m");
  if (!(c.end_stop > c.switch_position)) bad("end_stop", "must be beyond switch_position");
  if (!(c.metres_per_count > 0.0)) bad("metres_per_count", "must be > 0");
  if (c.pendulum_counts_per_rev < 4) bad("pendulum_counts_per_rev", "must be >= 4");
  if (c.cart_direction != 1 && c.cart_direction != -1) bad("cart_direction", "must be 1 or -1");
  if (!(std::fabs(c.start.x) < c.end_stop)) bad("start.x", "must be inside the end stops");
  if (c.edge_buffer < 16) bad("edge_buffer", "must be >= 16");
  if (!(std::fabs(c.hand.angle) <= 3.0)) bad("hand.angle", "must be within [-3, 3] rad");
  if (!(c.hand.rest_s >= 0.0 && c.hand.lift_s > 0.0 && c.hand.hold_s >= 0.0))
    bad("hand", "rest_s and hold_s must be >= 0 s, lift_s > 0 s");
  if (c.hand.times < 0) bad("hand.times", "must be >= 0");
  validate(c.motor);
}

namespace {
sim::Parameters with_dt(sim::Parameters p, double dt) {
  p.dt = dt;
  return p;
}
}  // namespace

SimRig::SimRig(const SimRigConfig& c, std::int64_t start_ns)
    : config_(c),
      simulator_(with_dt(c.model, c.substep_s), sim::IntegratorTolerance{1e-9, 1e-9}),
      now_ns_(start_ns),
      physics_ns_(start_ns),
      substep_ns_(base::seconds_to_ns(c.substep_s)),
      state_(c.start),
      theta_unwrapped_(c.start.theta),
      x_origin_(c.start.x),
      theta_origin_(c.start.theta) {
  validate(c);
  for (Encoder* e : {&cart_, &pendulum_}) e->ring.resize(c.edge_buffer);
  if (c.pace_wall_clock) wall_origin_ns_ = wall_.now_ns() - start_ns;
}

std::int64_t SimRig::cart_count_of(double x) const {
  return config_.cart_direction *
         static_cast<std::int64_t>(std::floor((x - x_origin_) / config_.metres_per_count + 0.5));
}

std::int64_t SimRig::pendulum_count_of(double theta_unwrapped) const {
  const double counts_per_rad = config_.pendulum_counts_per_rev / (2.0 * std::numbers::pi);
  return static_cast<std::int64_t>(std::floor((theta_unwrapped - theta_origin_) * counts_per_rad + 0.5));
}

double SimRig::motor_voltage() const {
  if (!enable_.level_ || !pwm_.enabled_) return 0.0;
  const DutyMapConfig& m = config_.motor;
  const bool positive = direction_.level_;
  const double dz = positive ? m.deadzone_positive : m.deadzone_negative;
  const double counts = pwm_.duty_ * m.pwm_range - dz;
  if (counts <= 0.0) return 0.0;
  const double v = counts / m.pwm_range * m.supply_voltage;
  return positive ? v : -v;
}

bool SimRig::Switch::read() {
  return sign_ * rig_.state_.x >= rig_.config_.switch_position;
}

std::uint8_t SimRig::Encoder::levels() { return QuadratureDecoder::gray(count); }

std::size_t SimRig::Encoder::read_edges(std::span<EdgeEvent> out) {
  std::size_t n = 0;
  while (n < out.size() && tail != head) {
    out[n++] = ring[tail];
    tail = (tail + 1) % ring.size();
  }
  return n;
}

// One edge per count crossed, time-stamped by linear interpolation over the sub-step, so a fast
// pendulum produces the same dense, ordered edge stream as the real encoder.
void SimRig::Encoder::move_to(std::int64_t new_count, std::int64_t t0, std::int64_t t1) {
  const std::int64_t steps = new_count - count;
  if (steps == 0) return;
  const std::int64_t dir = steps > 0 ? 1 : -1;
  const std::int64_t n = steps * dir;
  for (std::int64_t i = 1; i <= n; ++i) {
    const std::uint8_t before = QuadratureDecoder::gray(count);
    count += dir;
    const std::uint8_t after = QuadratureDecoder::gray(count);
    const std::uint8_t changed = before ^ after;  // exactly one bit
    EdgeEvent e;
    e.t_ns = t0 + (t1 - t0) * i / (n + 1);
    e.line = changed == 1 ? 0 : 1;
    e.level = (after & changed) != 0;
    if (drop_next > 0) {
      --drop_next;  // a lost edge: the decoder must notice later
      continue;
    }
    const std::size_t next = (head + 1) % ring.size();
    if (next == tail) {
      ++dropped_;
      continue;
    }
    ring[head] = e;
    head = next;
  }
}

void SimRig::substep() {
  const double v = motor_voltage();
  sim::State s = simulator_.step(state_, v);
  if (std::fabs(s.x) > config_.end_stop) {
    s.x = std::copysign(config_.end_stop, s.x);
    s.xdot = 0.0;
    ++end_stop_hits_;
  }
  if (config_.hand.angle != 0.0 && hand_phase_ != HandPhase::done) apply_hand(s);
  double d = s.theta - state_.theta;
  d = std::remainder(d, 2.0 * std::numbers::pi);
  theta_unwrapped_ += d;
  state_ = s;
  const std::int64_t t0 = physics_ns_;
  physics_ns_ += substep_ns_;
  cart_.move_to(cart_count_of(s.x), t0, physics_ns_);
  pendulum_.move_to(pendulum_count_of(theta_unwrapped_), t0, physics_ns_);
}

void SimRig::apply_hand(sim::State& s) {
  const SimRigConfig::Hand& h = config_.hand;
  const double dt = config_.substep_s;
  switch (hand_phase_) {
    case HandPhase::waiting: {
      // Still means what a person would wait for: no visible swing, the cart at rest, 0 V.
      const bool still = std::fabs(s.thetadot) < 0.01 && std::fabs(std::remainder(s.theta, 2 * std::numbers::pi)) < 0.01 &&
                         std::fabs(s.xdot) < 1e-3 && motor_voltage() == 0.0;
      hand_t_ = still ? hand_t_ + dt : 0.0;
      if (hand_t_ >= h.rest_s) {
        hand_phase_ = HandPhase::lifting;
        hand_t_ = 0.0;
        hand_from_ = s.theta;
      }
      return;
    }
    case HandPhase::lifting: {
      // A smooth lift (smoothstep in time): the angle and its rate, the cart left to the physics.
      hand_t_ += dt;
      const double u = std::min(1.0, hand_t_ / h.lift_s);
      s.theta = hand_from_ + (h.angle - hand_from_) * u * u * (3.0 - 2.0 * u);
      s.thetadot = (h.angle - hand_from_) * 6.0 * u * (1.0 - u) / h.lift_s;
      if (u >= 1.0) {
        hand_phase_ = HandPhase::holding;
        hand_t_ = 0.0;
      }
      return;
    }
    case HandPhase::holding:
      hand_t_ += dt;
      s.theta = h.angle;
      s.thetadot = 0.0;
      if (hand_t_ >= h.hold_s) {  // let go
        hand_phase_ = ++hand_lifts_ >= h.times ? HandPhase::done : HandPhase::waiting;
        hand_t_ = 0.0;
      }
      return;
    case HandPhase::done:
      return;
  }
}

bool SimRig::sleep_until(std::int64_t t_ns) {
  while (physics_ns_ + substep_ns_ <= t_ns) substep();
  if (t_ns > now_ns_) now_ns_ = t_ns;
  if (config_.pace_wall_clock)
    while (!wall_.sleep_until(wall_origin_ns_ + now_ns_)) {
    }  // a signal: the physics has advanced already, so finish the pacing
  return true;
}

void SimRig::set_state(const sim::State& s) {
  double d = std::remainder(s.theta - state_.theta, 2.0 * std::numbers::pi);
  theta_unwrapped_ += d;
  state_ = s;
  cart_.move_to(cart_count_of(s.x), physics_ns_, physics_ns_ + 1);
  pendulum_.move_to(pendulum_count_of(theta_unwrapped_), physics_ns_, physics_ns_ + 1);
}

void SimRig::drop_next_edges(bool pendulum, int n) { (pendulum ? pendulum_ : cart_).drop_next += n; }

}  // namespace pendulum::lli::hw
