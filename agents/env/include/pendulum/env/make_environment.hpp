#pragma once
#include <cstdint>
#include <memory>
#include <string>

#include "pendulum/sim/environment.hpp"

namespace pendulum::env {

struct EnvironmentSpec {
  // "local" (in-process twin) or the daemon's control endpoint ("tcp://host:port", "ipc://path").
  std::string endpoint = "local";
  sim::Parameters parameters{};       // local twin only: a daemon reports its own
  double action_noise_percent = 0.0;  // local twin only
  sim::TaskConfig task{};
  std::uint64_t seed = 1;
  int timeout_ms = 5000;              // remote: a reply later than this is a lost connection
};

// The same sim::Environment for both: agents switch with --env and nothing else.
std::unique_ptr<sim::Environment> make_environment(const EnvironmentSpec& spec);

}  // namespace pendulum::env
