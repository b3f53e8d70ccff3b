#include "pendulum/env/make_environment.hpp"

#include <fmt/format.h>

#include <cmath>
#include <stdexcept>

#include "pendulum/env/lli_client.hpp"

namespace pendulum::env {

namespace {
// The plant's noise stream is decorrelated from the task's (resets, measurement noise).
constexpr std::uint64_t kPlantSeedMix = 0x9e3779b97f4a7c15ULL;

bool daemon_endpoint(const std::string& e) { return e.rfind("tcp://", 0) == 0 || e.rfind("ipc://", 0) == 0; }
}  // namespace

void read_environment(base::ConfigSection e, EnvironmentSpec& spec) {
  spec.endpoint = e.get<std::string>("endpoint", "local");
  if (!spec.in_process() && !daemon_endpoint(spec.endpoint))
    e.fail("endpoint", "= '" + spec.endpoint + "': expected local, tcp://host:port or ipc://path");
  spec.action_noise_percent = e.get<double>("action_noise_percent", 0.0);
  if (!(spec.action_noise_percent >= 0.0) || !std::isfinite(spec.action_noise_percent))
    e.fail("action_noise_percent", "must be a finite number >= 0");
  spec.timeout_ms = e.get<int>("timeout_ms", spec.timeout_ms);
  if (spec.timeout_ms <= 0) e.fail("timeout_ms", "must be > 0");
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

std::unique_ptr<Environment> make_environment(const EnvironmentSpec& spec) {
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
    const RemoteInfo info = plant->info();
    const Capabilities caps{info.arbitrary_reset, info.lockstep, info.model.has_value(), false};
    return std::make_unique<Environment>(spec, std::move(plant), caps, info.model,
                                         fmt::format("daemon at {} ({} backend, {})", spec.endpoint, info.backend,
                                                     info.lockstep ? "lockstep" : "real time"));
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

}  // namespace pendulum::env
