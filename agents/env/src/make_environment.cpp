#include "pendulum/env/make_environment.hpp"

#include <stdexcept>

#include "pendulum/env/lli_client.hpp"

namespace pendulum::env {

namespace {
// The plant's noise stream is decorrelated from the task's (resets, measurement noise).
constexpr std::uint64_t kPlantSeedMix = 0x9e3779b97f4a7c15ULL;
}  // namespace

std::unique_ptr<sim::Environment> make_environment(const EnvironmentSpec& spec) {
  if (spec.endpoint == "local") {
    auto plant = std::make_unique<sim::TwinPlant>(spec.parameters, spec.action_noise_percent,
                                                  spec.seed ^ kPlantSeedMix);
    return std::make_unique<sim::Environment>(spec.task, std::move(plant), spec.seed);
  }
  if (spec.endpoint.rfind("tcp://", 0) == 0 || spec.endpoint.rfind("ipc://", 0) == 0) {
    // The daemon's own model and action noise apply; its twin is reseeded like the local one.
    auto plant = std::make_unique<RemotePlant>(spec.endpoint, spec.timeout_ms,
                                               spec.seed ^ kPlantSeedMix);
    return std::make_unique<sim::Environment>(spec.task, std::move(plant), spec.seed);
  }
  throw std::invalid_argument("--env '" + spec.endpoint +
                              "': expected 'local', 'tcp://host:port' or 'ipc://path'");
}

}  // namespace pendulum::env
