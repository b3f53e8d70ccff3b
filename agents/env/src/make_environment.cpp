#include "pendulum/env/make_environment.hpp"

#include <stdexcept>

namespace pendulum::env {

std::unique_ptr<sim::Environment> make_environment(const EnvironmentSpec& spec) {
  if (spec.endpoint == "local") {
    auto plant = std::make_unique<sim::TwinPlant>(spec.parameters, spec.action_noise_percent,
                                                  spec.seed ^ 0x9e3779b97f4a7c15ULL);
    return std::make_unique<sim::Environment>(spec.task, std::move(plant), spec.seed);
  }
  throw std::invalid_argument("--env '" + spec.endpoint +
                              "': expected 'local' (remote endpoints need the daemon client)");
}

}  // namespace pendulum::env
