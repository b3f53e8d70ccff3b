#pragma once
// Domain randomisation (`model.randomize`): every training episode runs on a plant drawn afresh
// around the configured one, so that a policy learns to cope with a rig that is not the twin. The
// draws of episode k come from a stream derived from (run seed, k) alone: a run is reproducible
// and a resumed run draws exactly the plants the uninterrupted one would have, with no random
// state to checkpoint.
#include <cstdint>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "pendulum/base/config.hpp"
#include "pendulum/sim/parameters.hpp"

namespace pendulum::env {

struct EnvironmentSpec;

// splitmix64 over (seed, role, index): independent streams for every (role, index).
std::uint64_t derive_seed(std::uint64_t seed, std::uint64_t role, std::uint64_t index);
// The roles of the agents' per-episode twins: training episode k is (seed, kTrainingRole, k),
// every evaluation (seed, kEvaluationRole, 0).
enum : std::uint64_t { kTrainingRole = 1, kEvaluationRole = 2 };

struct Range {
  double low = 0.0, high = 0.0;
  double at(double u) const { return low + (high - low) * u; }  // u in [0, 1)
};

struct Randomization {
  // Factor ranges on the configured value, in sim::parameter_names() order.
  std::vector<std::pair<std::string, Range>> factors;
  std::optional<Range> action_delay_s;                 // s, absolute
  std::optional<Range> measurement_noise_sigma_theta;  // rad, absolute

  bool enabled() const { return !factors.empty() || action_delay_s || measurement_noise_sigma_theta; }
  // One line for logs and summary.json: "omega x[0.8, 1.2], ..., action_delay_s [0, 0.02]".
  std::string describe() const;
};

// What `factor: [lo, hi]` applies to: the parameters a rig's identification measures, and the
// two masses.
const std::vector<std::string>& randomized_by_default();

// Reads `model.randomize` (`section` is that mapping):
//   factor: [lo, hi]                          every parameter of randomized_by_default()
//   <parameter>: [lo, hi]                     one parameter (sim's names), overrides `factor`
//   action_delay_s: [lo, hi]                  s
//   measurement_noise_sigma_theta: [lo, hi]   rad
// Refuses unknown keys, dt (the control period is the task's, not the plant's), reversed or
// non-finite ranges, and factors that make `nominal` invalid; errors name the file and the key.
Randomization read_randomization(base::ConfigSection section, const sim::Parameters& nominal);

// `model:` (base::read_model) with its `randomize:` mapping read into `randomize`.
sim::Parameters read_randomized_model(base::ConfigSection model, Randomization& randomize);

// The plant of training episode `episode`: `spec` with its parameters, action delay and
// measurement noise drawn from `spec.randomize` (spec itself when that is empty). Only the
// in-process twin can be redrawn; read_environment refuses randomisation with a daemon.
EnvironmentSpec draw_plant(const EnvironmentSpec& spec, std::uint64_t episode);

}  // namespace pendulum::env
