#include "pendulum/env/make_environment.hpp"

#include <fmt/format.h>

#include <array>
#include <cmath>
#include <optional>
#include <random>
#include <stdexcept>

#include "pendulum/env/lli_client.hpp"
#include "pendulum/v1/lli.pb.h"

namespace pendulum::env {

namespace {
// The plant's noise stream is decorrelated from the task's (resets, measurement noise).
constexpr std::uint64_t kPlantSeedMix = 0x9e3779b97f4a7c15ULL;

bool daemon_endpoint(const std::string& e) { return e.rfind("tcp://", 0) == 0 || e.rfind("ipc://", 0) == 0; }

// The twin with an actuation delay d = n dt + f (0 <= f < dt), as the daemon's twin runs it
// (lli/core/src/twin.cpp): during a period the plant sees, for its first f seconds, the command
// written n + 1 periods ago and then the one written n periods ago; one action-noise draw per
// period for both parts. Same seed, same numbers as the daemon's twin with twin.action_delay_s.
class DelayedTwinPlant final : public sim::Plant {
 public:
  static constexpr std::size_t kMaxDelayPeriods = 64;  // the daemon's limit

  DelayedTwinPlant(const sim::Parameters& p, double action_noise_percent, double delay_s, std::uint64_t seed)
      : whole_(p), U_(p.U), noise_fraction_(action_noise_percent / 100.0), rng_(seed) {
    if (!(action_noise_percent >= 0.0) || !std::isfinite(action_noise_percent))
      throw std::invalid_argument(fmt::format("action_noise_percent = {}: must be finite and >= 0", action_noise_percent));
    if (!(delay_s >= 0.0) || !std::isfinite(delay_s))
      throw std::invalid_argument(fmt::format("action_delay_s = {}: must be finite and >= 0", delay_s));
    periods_ = std::size_t(std::floor(delay_s / p.dt + 1e-12));
    fraction_ = delay_s - double(periods_) * p.dt;
    if (fraction_ < 1e-12 * p.dt) fraction_ = 0.0;
    if (periods_ > kMaxDelayPeriods)
      throw std::invalid_argument(fmt::format("action_delay_s = {}: at most {} periods", delay_s, kMaxDelayPeriods));
    if (fraction_ > 0.0) {
      sim::Parameters a = p, b = p;
      a.dt = fraction_;
      b.dt = p.dt - fraction_;
      first_.emplace(a);
      second_.emplace(b);
    }
  }
  double dt() const override { return whole_.parameters().dt; }
  double amplitude() const override { return U_; }
  sim::State reset(const sim::State& start) override {
    state_ = start;
    state_.theta = sim::wrap_angle(state_.theta);
    history_.fill(0.0);
    return state_;
  }
  sim::PlantStep step(int action_index) override {
    if (action_index < 0 || action_index >= sim::kActionCount)
      throw std::out_of_range("action index " + std::to_string(action_index) + " not in 0..2");
    head_ = (head_ + 1) % history_.size();
    history_[head_] = sim::action_sign(action_index) * U_;
    const double noise = noise_fraction_ > 0.0 ? noise_fraction_ * normal_(rng_) : 0.0;
    if (fraction_ > 0.0) {
      state_ = first_->step(state_, written(periods_ + 1), noise);
      state_ = second_->step(state_, written(periods_), noise);
    } else {
      state_ = whole_.step(state_, written(periods_), noise);
    }
    return {state_, written(periods_)};
  }

 private:
  double written(std::size_t periods_back) const {
    const std::size_t n = history_.size();
    return history_[(head_ + n - periods_back % n) % n];
  }
  sim::Simulator whole_;
  std::optional<sim::Simulator> first_, second_;
  double U_, noise_fraction_;
  std::size_t periods_ = 0;
  double fraction_ = 0.0;
  std::array<double, kMaxDelayPeriods + 2> history_{};
  std::size_t head_ = 0;
  std::mt19937_64 rng_;
  std::normal_distribution<double> normal_{0.0, 1.0};
  sim::State state_{};
};
}  // namespace

void read_environment(base::ConfigSection e, EnvironmentSpec& spec) {
  spec.endpoint = e.get<std::string>("endpoint", "local");
  if (!spec.in_process() && !daemon_endpoint(spec.endpoint))
    e.fail("endpoint", "= '" + spec.endpoint + "': expected local, tcp://host:port or ipc://path");
  spec.action_noise_percent = e.get<double>("action_noise_percent", 0.0);
  if (!(spec.action_noise_percent >= 0.0) || !std::isfinite(spec.action_noise_percent))
    e.fail("action_noise_percent", "must be a finite number >= 0");
  spec.action_delay_s = e.get<double>("action_delay_s", 0.0);
  if (!(spec.action_delay_s >= 0.0) || !std::isfinite(spec.action_delay_s))
    e.fail("action_delay_s", "must be a finite number >= 0");
  if (spec.action_delay_s > 64 * spec.parameters.dt) e.fail("action_delay_s", "must be at most 64 control periods");
  spec.timeout_ms = e.get<int>("timeout_ms", spec.timeout_ms);
  if (spec.timeout_ms <= 0) e.fail("timeout_ms", "must be > 0");
  if (!spec.in_process() && spec.action_delay_s > 0.0)
    e.fail("action_delay_s", "applies to the in-process twin only (env.endpoint = '" + spec.endpoint +
                                 "'): a daemon's delay is its own twin.action_delay_s");
  if (!spec.in_process() && spec.randomize.enabled())
    e.fail("endpoint", "= '" + spec.endpoint + "': model.randomize needs the in-process twin (env.endpoint: "
                       "local); a daemon drives one plant, which cannot be redrawn per episode");
  e.finish();
}

Environment::Environment(const EnvironmentSpec& spec, std::unique_ptr<sim::Plant> plant, Capabilities caps,
                         std::optional<sim::Parameters> model, std::string description)
    : sim::Environment(spec.task, std::move(plant), spec.seed), caps_(caps), model_(std::move(model)),
      description_(std::move(description)) {}

void Environment::stop() noexcept {
  if (caps_.copies) return;  // an in-process twin holds no command
  try {
    plant().step(1);
  } catch (const std::exception&) {
    // The daemon's watchdog stops the motor when it hears nothing.
  }
}

EnvironmentSpec noise_free_twin(EnvironmentSpec spec) {
  spec.endpoint = "local";
  spec.action_noise_percent = 0.0;
  spec.task.measurement_noise_sigma_theta = 0.0;
  spec.randomize = {};
  return spec;
}

std::unique_ptr<Environment> make_environment(const EnvironmentSpec& spec) {
  if (spec.in_process() && spec.action_delay_s > 0.0) {
    auto plant = std::make_unique<DelayedTwinPlant>(spec.parameters, spec.action_noise_percent, spec.action_delay_s,
                                                    spec.seed ^ kPlantSeedMix);
    return std::make_unique<Environment>(spec, std::move(plant), Capabilities{true, true, true, true},
                                         spec.parameters, fmt::format("local twin, action delay {} s", spec.action_delay_s));
  }
  if (spec.in_process()) {
    auto plant = std::make_unique<sim::TwinPlant>(spec.parameters, spec.action_noise_percent,
                                                  spec.seed ^ kPlantSeedMix);
    return std::make_unique<Environment>(spec, std::move(plant), Capabilities{true, true, true, true},
                                         spec.parameters, "local twin");
  }
  if (daemon_endpoint(spec.endpoint)) {
    // The daemon's own model and action noise apply; its twin is reseeded like the local one.
    auto plant = std::make_unique<RemotePlant>(spec.endpoint, spec.timeout_ms, spec.seed ^ kPlantSeedMix,
                                              spec.client_name);
    const v1::Info& info = plant->info();
    std::optional<sim::Parameters> model = model_of(info);
    const Capabilities caps{info.arbitrary_reset(), lockstep(info), model.has_value(), false};
    std::string description = fmt::format("daemon at {} ({} backend, {})", spec.endpoint, backend_name(info),
                                          lockstep(info) ? "lockstep" : "real time");
    return std::make_unique<Environment>(spec, std::move(plant), caps, std::move(model), std::move(description));
  }
  throw std::invalid_argument("--env '" + spec.endpoint +
                              "': expected 'local', 'tcp://host:port' or 'ipc://path'");
}

std::string describe_plant(Environment& env) {
  std::string out = fmt::format("# The plant this run acted on, as the plant reports it.\nenvironment: \"{}\"\n"
                                "dt: {}\nU: {}\n", env.description(), env.plant().dt(), env.plant().amplitude());
  if (!env.model()) return out + "model: unknown\n";
  const sim::Parameters& p = *env.model();
  out += fmt::format("model:\n  kind: {}\n", sim::to_string(p.model));
  for (const auto& name : sim::parameter_names()) out += fmt::format("  {}: {}\n", name, sim::get_parameter(p, name));
  return out;
}

std::string describe_randomization(const Randomization& randomize) {
  if (!randomize.enabled()) return "";
  return "# Training episodes ran on plants drawn around this one (evaluations on this one):\nrandomize: \"" +
         randomize.describe() + "\"\n";
}

}  // namespace pendulum::env
