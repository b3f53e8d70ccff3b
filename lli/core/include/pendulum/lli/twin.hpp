#pragma once
// The simulated twin backend: sim::TwinPlant (the same code an agent runs in-process, so that a
// lockstep episode over the wire equals the in-process one bit for bit), plus an optional
// actuator delay so that agents can rehearse the rig's latency.
#include <array>
#include <optional>
#include <random>

#include "pendulum/lli/backend.hpp"
#include "pendulum/base/model_config.hpp"
#include "pendulum/lli/config.hpp"
#include "pendulum/sim/environment.hpp"

namespace pendulum::lli {

// What the twin reports instead of the exact state, to rehearse the rig's encoders (off by
// default, so that a lockstep episode equals the in-process twin's): positions with Gaussian
// noise, then quantised to encoder counts; velocities as the rig computes them, the difference of
// two measured positions over the periods between them.
struct TwinMeasurement {
  double pendulum_counts_per_rev = 0.0;  // 0: no quantisation of theta (the rig: 2400)
  double metres_per_count = 0.0;         // 0: no quantisation of x (the rig: 3.99e-5 m)
  double sigma_theta = 0.0;              // rad; x gets 6e-3 * sigma_theta (docs/task.md's scaling)
  bool enabled() const {
    return pendulum_counts_per_rev > 0.0 || metres_per_count > 0.0 || sigma_theta > 0.0;
  }
};

struct TwinConfig {
  sim::Parameters model{};
  TwinMeasurement measurement{};
  double action_noise_percent = 0.0;
  std::uint64_t seed = 1;          // action noise; a ResetRequest.noise_seed replaces it
  double action_delay_s = 0.0;     // a written voltage reaches the plant this much later
  double max_voltage = 12.0;       // V
};

// Section `twin:` {model: {kind, dt, ..., U}, action_noise_percent, seed, action_delay_s,
// max_voltage, measurement: {pendulum_counts_per_rev, metres_per_count, sigma_theta}}; unknown
// keys are refused.
TwinConfig read_twin_config(ConfigSection section);

// A `model:`-style section (docs/model.md names, `kind: full|basic`), validated: the same reader
// as the agents'.
using base::read_model;

class TwinBackend final : public Backend {
 public:
  explicit TwinBackend(const TwinConfig& config);
  ~TwinBackend() override = default;

  const BackendInfo& info() const override { return info_; }
  BackendState state() const override { return state_; }
  std::string fault_reason() const override { return fault_reason_; }  // "" unless fault
  Status activate() override;
  void deactivate() noexcept override;
  Status clear_fault() override;
  Status start_reset(const ResetRequest& request, ResetProgress& progress,
                     Sample& reached) override;
  Sample read(const Tick& tick) noexcept override;
  void write(double voltage) noexcept override;

  const sim::State& plant_state() const { return plant_.state(); }

 private:
  static constexpr std::size_t kMaxDelayPeriods = 64;
  // Reset states beyond these are refused (INVALID_ARGUMENT): the rig cannot get there either.
  static constexpr double kMaxStartPosition = 10.0;       // m (the twin has no track ends)
  static constexpr double kMaxStartSpeed = 10.0;          // m/s
  static constexpr double kMaxStartAngularSpeed = 100.0;  // rad/s
  // rad: any angle is wrapped to (-pi, pi]; beyond a few turns a start angle is a client's bug,
  // and far out (1e300) the wrap cannot even be computed to a meaningful digit.
  static constexpr double kMaxStartAngle = 1000.0;
  void advance_one_period();  // may throw (Simulator::step); read() turns that into a fault
  double delayed_voltage(std::size_t periods_back) const noexcept;
  sim::State measure(const sim::State& exact, std::uint32_t periods) noexcept;
  void restart_measurement(const sim::State& exact) noexcept;

  TwinConfig config_;
  BackendInfo info_;
  BackendState state_ = BackendState::inactive;
  const char* fault_reason_ = "";  // static strings: set from read(), which must not allocate
  sim::TwinPlant plant_;  // no delay: exactly what the agents' local environment runs
  // With a delay d = n dt + f (0 <= f < dt): during a period the plant sees the voltage written
  // n+1 periods ago for its first f seconds, then the one written n periods ago.
  std::size_t delay_periods_ = 0;
  double delay_fraction_s_ = 0.0;
  std::optional<sim::Simulator> first_part_, second_part_;
  std::mt19937_64 rng_;
  std::normal_distribution<double> normal_{0.0, 1.0};
  std::array<double, kMaxDelayPeriods + 2> history_{};  // ring of written voltages, per period
  std::size_t head_ = 0;
  double written_ = 0.0;
  std::mt19937_64 measurement_rng_;  // its own stream: the action noise is the same with or without
  std::normal_distribution<double> measurement_normal_{0.0, 1.0};
  double measured_x_ = 0.0, measured_theta_ = 0.0;  // the last measured positions
};

}  // namespace pendulum::lli
