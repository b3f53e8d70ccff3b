#pragma once
// Where agents act: one environment type with one meaning. The in-process twin (`local`) and
// pendulum-lli over ZeroMQ (`tcp://host:port`, `ipc://path`) are both an env::Environment, and
// what differs between them is stated as capabilities, not found out by comparing endpoints.
#include <cstdint>
#include <memory>
#include <optional>
#include <string>

#include "pendulum/base/config.hpp"
#include "pendulum/env/randomization.hpp"
#include "pendulum/sim/environment.hpp"

namespace pendulum::env {

struct EnvironmentSpec {
  // "local" (in-process twin) or the daemon's control endpoint ("tcp://host:port", "ipc://path").
  std::string endpoint = "local";
  sim::Parameters parameters{};       // in-process twin only: a daemon reports its own
  double action_noise_percent = 0.0;  // in-process twin only
  // In-process twin only: a command reaches the plant this much later (as the daemon's
  // twin.action_delay_s, which a daemon applies itself).
  double action_delay_s = 0.0;
  // In-process twin only: the plants of training episodes are drawn by draw_plant();
  // make_environment itself builds the configured plant.
  Randomization randomize{};
  sim::TaskConfig task{};
  std::uint64_t seed = 1;
  int timeout_ms = 5000;              // daemon: a reply later than this is a lost connection
  // daemon: how this client introduces itself (Hello): the daemon's log, status and BUSY replies
  // to other clients name the lease holder by it. Programs set "<program> <subcommand> <run>".
  std::string client_name = "pendulum-agent";

  bool in_process() const { return endpoint == "local"; }
};

// Reads `env:` (endpoint, action_noise_percent, action_delay_s, timeout_ms) into `spec`; refuses
// bad endpoints, and a daemon endpoint together with an action delay or `spec.randomize` (set it
// before): a daemon's plant is its own.
void read_environment(base::ConfigSection section, EnvironmentSpec& spec);

// The in-process twin of `spec`'s configured plant (its parameters and action delay) without
// measurement or action noise: for checks that must see the exact state and must not run on a
// daemon's plant.
EnvironmentSpec noise_free_twin(EnvironmentSpec spec);

struct Capabilities {
  bool arbitrary_reset = false;  // any start state; the rig resets to rest only
  bool lockstep = false;         // the plant waits for the agent; false: it runs in real time
  bool model_known = false;      // the plant's parameters are known (twin, simulated daemon)
  // Independent copies can be made (the in-process twin, reseeded per episode); a daemon is one
  // plant, so an evaluation there waits for the end of the training episode.
  bool copies = false;
};

class Environment : public sim::Environment {
 public:
  Environment(const EnvironmentSpec& spec, std::unique_ptr<sim::Plant> plant, Capabilities caps,
              std::optional<sim::Parameters> model, std::string description);
  const Capabilities& capabilities() const { return caps_; }
  // The plant's own parameters (the twin's, or the daemon's Info.model), not the configuration's.
  const std::optional<sim::Parameters>& model() const { return model_; }
  const std::string& description() const { return description_; }  // "local twin", "daemon at ..."
  // Leaves the plant at rest (0 V) between or inside episodes: the daemon holds its last command,
  // the twin holds nothing. Never throws (it runs on the way out of errors too).
  void stop() noexcept;

 private:
  Capabilities caps_;
  std::optional<sim::Parameters> model_;
  std::string description_;
};

std::unique_ptr<Environment> make_environment(const EnvironmentSpec& spec);

// The plant's parameters as YAML (model kind, dt, U, every sim parameter; or "unknown" and the
// amplitude and dt the plant reports): the run folder's plant.yaml.
std::string describe_plant(Environment& env);
// What plant.yaml adds after describe_plant for a randomised run (training episodes on plants
// drawn around the described one, model.randomize); nothing when `randomize` is off.
std::string describe_randomization(const Randomization& randomize);

}  // namespace pendulum::env
