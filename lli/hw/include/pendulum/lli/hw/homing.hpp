#pragma once
// Homing and the between-episode reset as explicit state machines fed one measurement at a time:
// no pins, no clock, no sleeping, so every branch is tested with made-up inputs and the same code
// runs on the simulated and the real rig.
//
// Homing (counts only: nothing is calibrated yet):
//   leave a pressed switch -> seek left fast -> back off -> seek left slowly (count c_L)
//   -> seek right fast -> back off -> seek right slowly (count c_R) -> check the track length
//   -> x = 0 at (c_L + c_R)/2 -> drive there -> motor off, wait until the pendulum hangs still
//   (its count spreads over at most `still_counts` for `hold_s`; refused after `max_wait_s`)
//   -> theta = 0 at that count.
// It is stepped once per control period (the daemon's ticks), so each end is found late by up to
// the distance the slow approach covers in one period (~1.3 mm at 1.6 V and dt = 50 ms on the
// paper's cart); both ends are approached outwards at the same speed, so the middle's error is
// only the difference of the two, and the half length is over-estimated by at most that much.
#include <cstdint>
#include <string>

namespace pendulum::lli::hw {

struct HomingConfig {
  bool on_activate = true;       // home when the daemon activates the backend
  double fast_voltage = 3.0;     // V, seeking a switch
  double slow_voltage = 1.6;     // V, the final approach (above the dry-friction threshold)
  double backoff = 0.02;         // m, back off a switch before the slow approach
  double seek_timeout_s = 30.0;  // per phase
  double centre_gain = 40.0;     // V/m, driving to x = 0
  double centre_min_voltage = 1.5;  // V, below this the cart sticks (dry friction)
  double centre_max_voltage = 3.0;  // V
  double centre_tolerance = 0.003;  // m
  int still_counts = 2;          // pendulum count spread that still counts as "at rest"
  double hold_s = 1.0;           // at rest for this long
  double max_wait_s = 60.0;      // refuse if it is still moving after this
  double expected_half_length = 0.423;  // m, switch to middle (0.846 m track of the original rig)
  double length_tolerance = 0.03;       // m, |measured - expected| allowed
};
void validate(const HomingConfig& c);

struct HomingInput {
  std::int64_t t_ns = 0;
  std::int64_t cart_count = 0;      // already multiplied by the configured cart direction
  std::int64_t pendulum_count = 0;
  bool left = false, right = false;  // switches pressed
};

struct HomingResult {
  double cart_zero_count = 0.0;      // x = 0 (may be half-way between two counts)
  std::int64_t pendulum_zero_count = 0;
  std::int64_t left_count = 0, right_count = 0;
  double half_length = 0.0;          // m, middle to switch
};

class Homing {
 public:
  enum class Phase {
    start, leave_switch, seek_left_fast, back_off_left, seek_left_slow, seek_right_fast,
    back_off_right, seek_right_slow, centre, settle, done, failed
  };
  Homing(const HomingConfig& c, double metres_per_count);
  // Returns the voltage to apply until the next input.
  double step(const HomingInput& in);
  Phase phase() const { return phase_; }
  bool finished() const { return phase_ == Phase::done || phase_ == Phase::failed; }
  bool succeeded() const { return phase_ == Phase::done; }
  const std::string& failure() const { return failure_; }
  const HomingResult& result() const { return result_; }
  static const char* name(Phase p);

 private:
  void enter(Phase p, const HomingInput& in);
  double fail(std::string why);
  double x_of(std::int64_t count) const { return (count - result_.cart_zero_count) * mpc_; }
  HomingConfig c_;
  double mpc_;
  Phase phase_ = Phase::start;
  std::int64_t phase_start_ns_ = 0;
  std::int64_t phase_start_count_ = 0;
  std::int64_t window_start_ns_ = 0;
  std::int64_t window_min_ = 0, window_max_ = 0;
  std::string failure_;
  HomingResult result_;
};

// The between-episode reset of the paper's protocol: drive the cart back to x ~ 0, then wait
// (motor at 0 V) until |theta|, |thetadot| (and |x|) stay under their thresholds for hold_s.
// After max_wait_s it reports ready anyway and says so, since an agent cannot do anything better
// than start from where the pendulum is.
struct ResetConfig {
  double centre_gain = 40.0;        // V/m
  double centre_min_voltage = 1.5;  // V
  double centre_max_voltage = 3.0;  // V
  double x_tolerance = 0.01;        // m
  double theta_tolerance = 0.05;    // rad
  double thetadot_tolerance = 0.1;  // rad/s
  double hold_s = 1.0;
  double max_wait_s = 120.0;
};
void validate(const ResetConfig& c);

class ResetSequencer {
 public:
  enum class Phase { centre, settle, done };
  explicit ResetSequencer(const ResetConfig& c) : c_(c) {}
  void start(std::int64_t t_ns);
  // x [m], xdot [m/s], theta [rad, wrapped], thetadot [rad/s] at t_ns; returns the voltage.
  double step(std::int64_t t_ns, double x, double xdot, double theta, double thetadot);
  Phase phase() const { return phase_; }
  bool done() const { return phase_ == Phase::done; }
  bool timed_out() const { return timed_out_; }
  double waited_s() const { return waited_s_; }

 private:
  ResetConfig c_;
  Phase phase_ = Phase::done;
  std::int64_t start_ns_ = 0, still_since_ns_ = -1;
  bool timed_out_ = false;
  double waited_s_ = 0.0;
};

// P control towards x = 0 with a minimum voltage (dry friction) and a tolerance band.
double centring_voltage(double x, double gain, double min_v, double max_v, double tolerance);

}  // namespace pendulum::lli::hw
