#pragma once
// The simulated rig: the physics twin (sim/) behind the rig's pins, so the whole hardware path
// (encoder edges -> decoder -> filter -> safety -> duty -> motor) runs without a Pi. The physics is
// integrated in sub-steps of ~1 ms; each sub-step turns the change of cart position and pendulum
// angle into the Gray-code edges a real encoder would emit, time-stamped by interpolation; the
// limit switches close at their physical positions; the motor gets the voltage that the enable,
// direction and PWM pins command, minus the motor's dead zone. The rig is also the clock: sleeping
// until t advances the physics to t, so tests run faster than real time and reproducibly.
#include <cstdint>
#include <vector>

#include "pendulum/base/clock.hpp"
#include "pendulum/lli/hw/io.hpp"
#include "pendulum/lli/hw/motor.hpp"
#include "pendulum/sim/model.hpp"

namespace pendulum::lli::hw {

struct SimRigConfig {
  sim::Parameters model{};               // dt is replaced by substep_s
  double substep_s = 0.001;
  double switch_position = 0.423;        // m, switches at ±this from the track's middle (0.846 m track)
  double end_stop = 0.44;                // m, mechanical stop: the cart halts there
  double metres_per_count = 3.990566037735849e-05;  // pendule_pi: 0.846 m / 21200 counts
  int pendulum_counts_per_rev = 2400;
  int cart_direction = 1;                // -1: encoder counts down when x grows (miswired)
  sim::State start{0.1, 0.0, 0.0, 0.0};  // physical state at power-on (x from the middle)
  DutyMapConfig motor{};                 // the real motor's dead zone and supply
  std::size_t edge_buffer = 65536;       // per encoder; overflow drops edges (and says so)
  bool pace_wall_clock = false;          // also sleep in real time (an interactive daemon)
  // A hand that lifts the pendulum, as a rig owner does for the free-swing experiment: once the
  // pendulum and cart have been still with the motor off for rest_s, it raises the pendulum to
  // `angle` (rad) over lift_s, holds it for hold_s and lets go; at most `times` times. angle 0:
  // no hand (the default).
  struct Hand {
    double angle = 0.0;
    double rest_s = 3.0, lift_s = 1.0, hold_s = 1.0;  // rest longer than homing's 1 s of stillness
    int times = 1;
  } hand{};
};
void validate(const SimRigConfig& c);

class SimRig final : public base::Clock {
 public:
  explicit SimRig(const SimRigConfig& c, std::int64_t start_ns = 0);
  SimRig(const SimRig&) = delete;
  SimRig& operator=(const SimRig&) = delete;

  // Clock: the physics follows.
  std::int64_t now_ns() override { return now_ns_; }
  bool sleep_until(std::int64_t t_ns) override;

  DigitalOut& enable() { return enable_; }
  DigitalOut& direction() { return direction_; }
  PwmOut& pwm() { return pwm_; }
  DigitalIn& left_switch() { return left_; }
  DigitalIn& right_switch() { return right_; }
  EdgeSource& cart_encoder() { return cart_; }
  EdgeSource& pendulum_encoder() { return pendulum_; }

  // For tests: the truth the rig's measurements should match.
  const sim::State& true_state() const { return state_; }
  double motor_voltage() const;                       // what the motor gets now
  std::int64_t cart_count() const { return cart_.count; }
  std::int64_t pendulum_count() const { return pendulum_.count; }
  std::uint64_t end_stop_hits() const { return end_stop_hits_; }
  void set_state(const sim::State& s);                // teleport (edges are emitted as for motion)
  void drop_next_edges(bool pendulum, int n);         // simulate lost edges
  const SimRigConfig& config() const { return config_; }

 private:
  class Out final : public DigitalOut {
   public:
    void write(bool high) override { level_ = high; }
    bool level() const override { return level_; }
    bool level_ = true;  // unknown at power-on: start-up must drive it low
  };
  class Pwm final : public PwmOut {
   public:
    void set_duty(double f) override { duty_ = f < 0 ? 0 : (f > 1 ? 1 : f); }
    double duty() const override { return duty_; }
    void set_enabled(bool on) override { enabled_ = on; }
    bool enabled() const override { return enabled_; }
    double duty_ = 0.3;  // unknown at power-on
    bool enabled_ = true;
  };
  class Switch final : public DigitalIn {
   public:
    Switch(const SimRig& rig, double sign) : rig_(rig), sign_(sign) {}
    bool read() override;
   private:
    const SimRig& rig_;
    double sign_;
  };
  class Encoder final : public EdgeSource {
   public:
    std::uint8_t levels() override;
    std::size_t read_edges(std::span<EdgeEvent> out) override;
    bool wait_edges(std::int64_t) override { return head != tail; }
    std::uint64_t dropped() const override { return dropped_; }
    void move_to(std::int64_t new_count, std::int64_t t0, std::int64_t t1);
    std::vector<EdgeEvent> ring;  // fixed capacity, allocated once
    std::size_t head = 0, tail = 0;
    std::int64_t count = 0;
    std::uint64_t dropped_ = 0;
    int drop_next = 0;
  };

  void substep();
  void apply_hand(sim::State& s);  // the hand's part of a sub-step (SimRigConfig::Hand)
  std::int64_t cart_count_of(double x) const;
  std::int64_t pendulum_count_of(double theta_unwrapped) const;

  SimRigConfig config_;
  sim::Simulator simulator_;
  std::int64_t now_ns_;
  std::int64_t physics_ns_;
  std::int64_t substep_ns_;
  std::int64_t wall_origin_ns_ = 0;
  sim::State state_;
  double theta_unwrapped_;
  double x_origin_, theta_origin_;  // physical position of count 0
  std::uint64_t end_stop_hits_ = 0;
  enum class HandPhase { waiting, lifting, holding, done } hand_phase_ = HandPhase::waiting;
  double hand_t_ = 0.0, hand_from_ = 0.0;  // s in the phase; the angle the lift started from
  int hand_lifts_ = 0;
  Out enable_, direction_;
  Pwm pwm_;
  Switch left_{*this, -1.0}, right_{*this, +1.0};
  Encoder cart_, pendulum_;
  base::MonotonicClock wall_;
};

}  // namespace pendulum::lli::hw
