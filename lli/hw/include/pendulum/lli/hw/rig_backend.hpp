#pragma once
// The rig backend of pendulum-lli (`backend: rig`): measurement (quadrature counts -> x, theta,
// finite-difference velocities, optional Butterworth), homing, the between-episode reset, and
// the rig's own safety layers under the daemon's:
//   soft limit   |x| > soft limit: outward commands are zeroed (the daemon has its own, inside);
//   hard limit   |x| > hard limit or a switch closed while active: latched FAULT, enable low,
//                state still published; cleared only by clear_fault(), which re-homes;
//   motor watchdog  no write() for motor_timeout_s (the control thread stalled): its own thread
//                drives enable low and latches FAULT;
//   exits        deactivate(), the destructor, fatal signals and exit() drive enable low
//                (safe_stop.hpp); the enable line is the first pin set low when opening.
// Homing (after activate() and when clear_fault() re-homes) and the between-episode reset are
// state machines stepped by reset_tick() once per control period: nothing here sleeps or blocks
// the daemon's loop. read()/write() share no lock with any thread and allocate nothing.
#include <atomic>
#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include "pendulum/lli/backend.hpp"
#include "pendulum/lli/config.hpp"
#include "pendulum/lli/hw/butterworth.hpp"
#include "pendulum/base/clock.hpp"
#include "pendulum/lli/hw/homing.hpp"
#include "pendulum/lli/hw/io.hpp"
#include "pendulum/lli/hw/legacy_bridge.hpp"
#include "pendulum/lli/hw/motor.hpp"
#include "pendulum/lli/hw/quadrature.hpp"
#include "pendulum/lli/hw/sim_rig.hpp"
#include "pendulum/lli/hw/sysfs_pwm.hpp"

namespace pendulum::lli::hw {

struct PinConfig {  // BCM numbers on `chip`
  std::string chip = "gpiochip0";
  unsigned enable = 23;           // motor-driver enable (active high, pull-down on the board)
  unsigned direction = 16;
  unsigned left_switch = 17, right_switch = 18;
  unsigned cart_a = 20, cart_b = 21;
  unsigned pendulum_a = 19, pendulum_b = 26;
  bool switch_active_low = true;  // switches pull the line to ground when pressed
  std::string switch_bias = "pull-up";
  std::string encoder_bias = "pull-up";
};

struct EncoderConfig {
  double metres_per_count = 3.990566037735849e-05;  // pendule_pi: 0.846 m / 21200 counts
  int pendulum_counts_per_rev = 2400;               // 600 lines x 4
  int cart_direction = 1, pendulum_direction = 1;   // -1 flips the sign
  double holdback_us = 200.0;                       // gpiod: see GpiodEncoderSource
};

struct FilterConfig {
  bool enabled = false;   // off by default: at dt = 50 ms it would need a cut-off below 10 Hz
  double cutoff_hz = 12.5;
  bool publish_filtered = true;  // when enabled: the daemon gets filtered values
};

struct RigConfig {
  std::string hardware = "gpio";  // gpio | simulated
  double dt = 0.05;               // s, one read()/write() per dt (the agents' step)
  double amplitude = 7.1;         // V, U of the actions (the paper's rig experiment)
  PinConfig pins;
  SysfsPwmConfig pwm;
  EncoderConfig encoders;
  DutyMapConfig motor;
  FilterConfig filter;
  double hard_margin = 0.05;      // m before the switches: FAULT
  double soft_margin = 0.10;      // m inside the hard limit: outward commands zeroed
  bool fault_on_encoder_error = false;  // lost edges: FAULT instead of a counted warning
  double motor_timeout_s = 0.25;  // 0 disables the motor watchdog thread
  HomingConfig homing;
  ResetConfig reset;
  // SCHED_FIFO priority of the edge-decoding threads (0: normal). The daemon's own thread is set
  // by the top-level `realtime:` section; the decoders should sit above it.
  int encoder_priority = 0;
  // The original pendule_pi ASCII ports (off by default). While a legacy client has sent a valid
  // command within legacy.max_idle_s it drives the motor, as the original's only client did; the
  // rig's own soft/hard limits apply, and the daemon treats it as one more controller: it takes
  // the lease only when free, and the daemon's watchdog and lease timeout hold for it.
  LegacyBridgeConfig legacy;
  SimRigConfig simulated;         // hardware: simulated
  bool simulated_lockstep = true; // the simulated rig can advance exactly one dt per request
};

// Section `rig:` (see config/lli-rig.yaml); strict keys, errors name file and key.
RigConfig read_rig_config(ConfigSection section);

// The pins the backend drives, with their owners.
struct RigHardware {
  DigitalOut* enable = nullptr;
  DigitalOut* direction = nullptr;
  PwmOut* pwm = nullptr;
  DigitalIn* left_switch = nullptr;
  DigitalIn* right_switch = nullptr;
  EdgeSource* cart_encoder = nullptr;
  EdgeSource* pendulum_encoder = nullptr;
  base::Clock* clock = nullptr;  // homing loop and the motor watchdog
  SimRig* simulated = nullptr;   // set for the simulated rig: read() advances it to the tick time
  bool threaded_encoders = false;
  std::vector<std::shared_ptr<void>> owned;  // released last-opened first (lines before chip)

  RigHardware() = default;
  RigHardware(RigHardware&&) = default;
  RigHardware& operator=(RigHardware&&) = default;
  ~RigHardware() {
    while (!owned.empty()) owned.pop_back();
  }
};

// Opens the Pi's pins: the enable line first (requested low), then the PWM (duty 0, disabled),
// the direction, switches and encoders. Throws std::runtime_error naming the pin.
RigHardware open_gpio_hardware(const RigConfig& c);
RigHardware make_simulated_hardware(const RigConfig& c);
class RigBackend;
// The backend on the hardware `c.hardware` names (gpio or simulated).
std::unique_ptr<RigBackend> make_rig(const RigConfig& c);

struct RigStatistics {
  std::uint64_t ticks = 0, overruns = 0;       // overruns: ticks that covered > 1 period
  std::int64_t max_latency_ns = 0;             // wake-up lateness: now - tick.now_ns (real time)
  double mean_latency_ns = 0.0;
  std::int64_t max_jitter_ns = 0;              // |tick interval - periods * dt|
  std::int64_t max_read_ns = 0;                // time spent inside read()
  EncoderReading cart, pendulum;
  std::uint64_t soft_limit_zeroed = 0, faults = 0, homings = 0, resets = 0, reset_timeouts = 0;
  std::uint64_t legacy_commands = 0, legacy_malformed = 0;
};

class RigBackend final : public Backend {
 public:
  RigBackend(const RigConfig& config, RigHardware hardware);
  ~RigBackend() override;

  const BackendInfo& info() const override { return info_; }
  BackendState state() const override { return state_.load(); }
  std::string fault_reason() const override;
  Status activate() override;
  void deactivate() noexcept override;
  Status clear_fault() override;
  Status start_reset(const ResetRequest& request, ResetProgress& progress, Sample& reached) override;
  ResetProgress reset_tick(const Sample& latest, double& voltage) noexcept override;
  const char* reset_phase() const noexcept override;
  bool poll_external_command(ExternalCommand& out) noexcept override;
  Sample read(const Tick& tick) noexcept override;
  void write(double voltage) noexcept override;
  double applied_voltage(double /*written*/) const noexcept override { return applied_; }

  bool homed() const { return homed_; }
  bool homing() const { return procedure_ == Procedure::homing; }
  const HomingResult& homing_result() const { return homing_; }
  double applied_voltage() const { return applied_; }   // after limits and saturation
  const sim::State& raw_state() const { return raw_; }
  const sim::State& filtered_state() const { return filtered_; }
  RigStatistics statistics() const;  // the daemon's thread only, like every call but the next
  double soft_limit() const { return soft_limit_; }
  double hard_limit() const { return hard_limit_; }
  // The motor watchdog's check, called by its thread every 10 ms (tests call it directly). It
  // touches only atomics and the enable line's force_low().
  void check_motor_watchdog(std::int64_t now_ns) noexcept;
  SimRig* simulated_rig() { return hw_.simulated; }
  const LegacyBridge* legacy_bridge() const { return legacy_.get(); }

 private:
  struct Counts {
    std::int64_t cart = 0, pendulum = 0;
    bool left = false, right = false;
  };
  enum class Procedure { none, homing, reset };
  Counts sample_pins();
  void measure(std::int64_t t_ns, const Counts& c, bool first);
  void latch_fault(const char* reason) noexcept;  // copies into a fixed buffer: no allocation
  void start_homing();
  void finish_homing() noexcept;
  void log_statistics() noexcept;
  void start_threads();
  void stop_threads() noexcept;

  RigConfig config_;
  RigHardware hw_;
  BackendInfo info_;
  MotorDriver motor_;
  std::unique_ptr<Encoder> cart_, pendulum_;
  std::optional<Butterworth4> f_x_, f_theta_, f_xdot_, f_thetadot_;

  // Written by the loop; the motor watchdog thread only CASes active -> fault (then
  // watchdog_age_ns_ says why) after forcing the enable line low.
  std::atomic<BackendState> state_{BackendState::inactive};
  char fault_[256] = {0};
  bool loop_fault_ = false;      // fault_ holds the reason; else the motor watchdog latched it
  bool watchdog_fault_counted_ = false;
  std::atomic<std::int64_t> watchdog_age_ns_{0};
  std::atomic<bool> driving_{false};  // the motor gets a non-zero duty
  int safe_stop_ = -1;

  Procedure procedure_ = Procedure::none;
  std::optional<Homing> homing_run_;
  Counts last_counts_{};
  bool homed_ = false;
  HomingResult homing_{};
  double hard_limit_, soft_limit_;

  // Measurement.
  bool have_previous_ = false;
  std::int64_t prev_t_ns_ = 0, prev_cart_ = 0, prev_pendulum_ = 0;
  sim::State raw_{}, filtered_{};
  double theta_unwrapped_filtered_ = 0.0;
  bool limit_engaged_ = false;
  std::uint64_t reported_encoder_errors_ = 0;

  // Time: simulated rig follows the daemon's ticks from this origin.
  bool tick_origin_valid_ = false;
  std::int64_t tick_origin_ns_ = 0, sim_origin_ns_ = 0, last_tick_ns_ = 0;
  base::MonotonicClock wall_;

  double applied_ = 0.0;
  std::atomic<std::int64_t> last_write_ns_{0};

  ResetSequencer reset_;
  RigStatistics stats_;
  std::uint64_t logged_ticks_ = 0;  // statistics are logged once per activation

  std::unique_ptr<zmq::context_t> legacy_context_;
  std::unique_ptr<LegacyBridge> legacy_;

  std::atomic<bool> watchdog_running_{false};
  std::thread watchdog_;
};

}  // namespace pendulum::lli::hw
