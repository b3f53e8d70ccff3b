#include "pendulum/lli/twin.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <numbers>
#include <string>

namespace pendulum::lli {

TwinConfig read_twin_config(ConfigSection section) {
  TwinConfig c;
  c.model = read_model(section.child("model"));
  c.action_noise_percent = section.get<double>("action_noise_percent", c.action_noise_percent);
  if (!(c.action_noise_percent >= 0.0) || !std::isfinite(c.action_noise_percent))
    section.fail("action_noise_percent", "must be finite and >= 0");
  c.seed = section.get<std::uint64_t>("seed", c.seed);
  c.action_delay_s = section.get<double>("action_delay_s", c.action_delay_s);
  if (!(c.action_delay_s >= 0.0) || !std::isfinite(c.action_delay_s))
    section.fail("action_delay_s", "must be finite and >= 0");
  c.max_voltage = section.get<double>("max_voltage", std::fmax(12.0, c.model.U));
  if (!(c.max_voltage >= c.model.U) || !std::isfinite(c.max_voltage))
    section.fail("max_voltage", "must be finite and >= model.U");
  ConfigSection m = section.child("measurement");
  const auto non_negative = [&m](const char* key, double value) {
    const double v = m.get<double>(key, value);
    if (!(v >= 0.0) || !std::isfinite(v)) m.fail(key, "must be finite and >= 0");
    return v;
  };
  c.measurement.pendulum_counts_per_rev =
      non_negative("pendulum_counts_per_rev", c.measurement.pendulum_counts_per_rev);
  c.measurement.metres_per_count = non_negative("metres_per_count", c.measurement.metres_per_count);
  c.measurement.sigma_theta = non_negative("sigma_theta", c.measurement.sigma_theta);
  m.finish();
  section.finish();
  return c;
}

namespace {
// The measurement stream is seeded apart from the action noise's (same seed, another stream).
constexpr std::uint64_t kMeasurementStream = 0x6d65617375726573ULL;
double quantise(double value, double step) {
  return step > 0.0 ? step * std::round(value / step) : value;
}
}  // namespace
TwinBackend::TwinBackend(const TwinConfig& config)
    : config_(config), plant_(config.model, config.action_noise_percent, config.seed),
      rng_(config.seed), measurement_rng_(config.seed ^ kMeasurementStream) {
  const double dt = config.model.dt;
  delay_periods_ = std::size_t(std::floor(config.action_delay_s / dt + 1e-12));
  delay_fraction_s_ = config.action_delay_s - double(delay_periods_) * dt;
  if (delay_fraction_s_ < 1e-12 * dt) delay_fraction_s_ = 0.0;
  if (delay_periods_ > kMaxDelayPeriods)
    throw ConfigError("twin.action_delay_s = " + std::to_string(config.action_delay_s) +
                      ": at most " + std::to_string(kMaxDelayPeriods) + " periods");
  if (delay_fraction_s_ > 0.0) {
    sim::Parameters a = config.model, b = config.model;
    a.dt = delay_fraction_s_;
    b.dt = dt - delay_fraction_s_;
    first_part_.emplace(a);
    second_part_.emplace(b);
  }
  info_.kind = "twin";
  info_.description = "simulated twin (" + std::string(sim::to_string(config.model.model)) +
                      " model, U = " + std::to_string(config.model.U) + " V, action noise " +
                      std::to_string(config.action_noise_percent) + " %, delay " +
                      std::to_string(config.action_delay_s) + " s)";
  info_.dt = dt;
  info_.amplitude = config.model.U;
  info_.max_voltage = config.max_voltage;
  info_.lockstep = true;
  info_.arbitrary_reset = true;
  info_.model = config.model;
  info_.action_noise_percent = config.action_noise_percent;
  info_.action_delay_s = config.action_delay_s;
}

Status TwinBackend::activate() {
  if (state_ == BackendState::fault) return Status::error(Status::Code::fault, fault_reason_);
  state_ = BackendState::active;
  return Status::success();
}

void TwinBackend::deactivate() noexcept {
  written_ = 0.0;
  history_.fill(0.0);
  state_ = BackendState::inactive;
}

Status TwinBackend::clear_fault() {
  if (state_ != BackendState::fault) return Status::success();
  // The only twin fault is a non-finite state; a reset replaces it, so the fault can go.
  fault_reason_ = "";
  state_ = BackendState::active;
  return Status::success();
}

Status TwinBackend::start_reset(const ResetRequest& request, ResetProgress& progress,
                                Sample& reached) {
  sim::State start{};
  if (request.kind == ResetRequest::Kind::state) {
    start = request.start;
    // Each field is checked on its own so that the error names it.
    const double max_x = std::min(info_.track_limit, kMaxStartPosition);
    const struct {
      const char* name;
      double value, limit;
      const char* unit;
    } fields[] = {{"x", start.x, max_x, "m"},
                  {"xdot", start.xdot, kMaxStartSpeed, "m/s"},
                  {"theta", start.theta, kMaxStartAngle, "rad"},
                  {"thetadot", start.thetadot, kMaxStartAngularSpeed, "rad/s"}};
    for (const auto& f : fields) {
      if (!std::isfinite(f.value))
        return Status::error(Status::Code::invalid_argument,
                             std::string("start state: ") + f.name + " is not finite");
      // Found by the fuzzer: a finite but absurd start (thetadot = -4e71 rad/s) kept the
      // adaptive integrator busy for minutes, i.e. one request froze the daemon. Starts are
      // limited to what the real cart-pendulum can reach.
      if (std::fabs(f.value) > f.limit)
        return Status::error(Status::Code::invalid_argument,
                             std::string("start state: ") + f.name + " = " +
                                 fmt::format("{:g}", f.value) + " is outside the twin's physical range |" +
                                 f.name + "| <= " + fmt::format("{:g}", f.limit) + " " + f.unit);
    }
  }
  if (state_ == BackendState::fault) {
    const Status s = clear_fault();
    if (!s.ok()) return s;
  }
  if (request.noise_seed) {
    plant_ = sim::TwinPlant(config_.model, config_.action_noise_percent, *request.noise_seed);
    rng_.seed(*request.noise_seed);
    normal_.reset();
    measurement_rng_.seed(*request.noise_seed ^ kMeasurementStream);
    measurement_normal_.reset();
  }
  written_ = 0.0;
  history_.fill(0.0);
  reached.state = plant_.reset(start);
  if (config_.measurement.enabled()) {
    restart_measurement(reached.state);
    // A reset's velocities are known (the start state); its positions are measured.
    reached.state.x = measured_x_;
    reached.state.theta = measured_theta_;
  }
  reached.limit_switch = false;
  progress = ResetProgress::done;
  return Status::success();
}

double TwinBackend::delayed_voltage(std::size_t periods_back) const noexcept {
  const std::size_t n = history_.size();
  return history_[(head_ + n - periods_back % n) % n];
}

void TwinBackend::advance_one_period() {
  if (config_.action_delay_s == 0.0) {
    plant_.step_voltage(written_);
    return;
  }
  head_ = (head_ + 1) % history_.size();
  history_[head_] = written_;
  const double noise = config_.action_noise_percent > 0.0
                           ? config_.action_noise_percent / 100.0 * normal_(rng_)
                           : 0.0;
  sim::State s = plant_.state();
  if (delay_fraction_s_ > 0.0) {
    s = first_part_->step(s, delayed_voltage(delay_periods_ + 1), noise);
    s = second_part_->step(s, delayed_voltage(delay_periods_), noise);
  } else {
    s = plant_.simulator().step(s, delayed_voltage(delay_periods_), noise);
  }
  plant_.reset(s);
}

Sample TwinBackend::read(const Tick& tick) noexcept {
  if (state_ == BackendState::active) {
    // Found by the fuzzer: after missed periods a state that overflowed in the first one was
    // integrated again, and Simulator::step's exception escaped this noexcept function
    // (std::terminate). Each period is checked, and any failure becomes a latched fault.
    for (std::uint32_t i = 0; i < tick.periods; ++i) {
      bool failed = false;
      try {
        advance_one_period();
      } catch (const std::exception&) {
        failed = true;
      }
      const sim::State& s = plant_.state();
      if (failed || !std::isfinite(s.x) || !std::isfinite(s.xdot) || !std::isfinite(s.theta) ||
          !std::isfinite(s.thetadot)) {
        state_ = BackendState::fault;
        fault_reason_ = "the simulated state is not finite";
        written_ = 0.0;
        break;
      }
    }
  }
  if (!config_.measurement.enabled() || state_ == BackendState::fault) return {plant_.state(), false};
  return {measure(plant_.state(), tick.periods), false};
}

void TwinBackend::restart_measurement(const sim::State& exact) noexcept {
  const sim::State m = measure(exact, 1);
  measured_x_ = m.x;
  measured_theta_ = m.theta;
}

sim::State TwinBackend::measure(const sim::State& exact, std::uint32_t periods) noexcept {
  const TwinMeasurement& c = config_.measurement;
  const double sx = 6e-3 * c.sigma_theta;
  const double x = quantise(exact.x + sx * measurement_normal_(measurement_rng_), c.metres_per_count);
  const double count_angle = c.pendulum_counts_per_rev > 0.0 ? 2.0 * std::numbers::pi / c.pendulum_counts_per_rev : 0.0;
  const double theta = sim::wrap_angle(quantise(
      exact.theta + c.sigma_theta * measurement_normal_(measurement_rng_), count_angle));
  const double elapsed = double(periods == 0 ? 1 : periods) * config_.model.dt;
  sim::State m{x, (x - measured_x_) / elapsed, theta,
               sim::wrap_angle(theta - measured_theta_) / elapsed};
  measured_x_ = x;
  measured_theta_ = theta;
  return m;
}

void TwinBackend::write(double voltage) noexcept {
  written_ = state_ == BackendState::active ? voltage : 0.0;
}

std::unique_ptr<Backend> make_twin_backend(const YAML::Node& section, const BackendContext& ctx) {
  return std::make_unique<TwinBackend>(
      read_twin_config(ConfigSection(section, ctx.config_file, ctx.section)));
}

const char* to_string(BackendState s) {
  switch (s) {
    case BackendState::inactive: return "inactive";
    case BackendState::active: return "active";
    case BackendState::fault: return "fault";
  }
  return "?";
}

}  // namespace pendulum::lli
