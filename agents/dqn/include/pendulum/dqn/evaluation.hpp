#pragma once
// Where the DQN's episodes come from (the in-process twin, reseeded per episode, or the daemon),
// and its greedy policy under the evaluation protocol of docs/evaluation.md.
#include <cstdint>
#include <memory>

#include "pendulum/env/make_environment.hpp"
#include "pendulum/experiment/protocol.hpp"
#include "pendulum/nn/mlp.hpp"

namespace pendulum::dqn {

// Environments that can be copied (the in-process twin) are made afresh, seeded from (seed, role,
// index), for every training episode and every evaluation (always the same stream): a resumed run
// then draws exactly the noise an uninterrupted one would have. With `model.randomize` each
// training episode's plant is drawn too (env::draw_plant); evaluations run on the configured
// plant. A daemon is one plant: it is connected once and used for everything.
class EnvironmentSource {
 public:
  explicit EnvironmentSource(const env::EnvironmentSpec& spec);
  env::Environment& training(std::int64_t episode);
  env::Environment& evaluation();

 private:
  env::Environment& make(std::unique_ptr<env::Environment>& slot, std::uint64_t role, std::int64_t index);
  env::EnvironmentSpec spec_;
  std::unique_ptr<env::Environment> remote_, training_, evaluation_;
};

using env::derive_seed;

inline void to_float(const sim::Observation& o, float* out) {
  for (int i = 0; i < sim::kObservationSize; ++i) out[i] = float(o[i]);
}

// The protocol's greedy episodes of `net` (argmax over its Q-values).
experiment::EvalResult evaluate_policy(const nn::Mlp& net, env::Environment& env,
                                       const experiment::EvalProtocol& protocol,
                                       const experiment::EvalHooks& hooks = {});

}  // namespace pendulum::dqn
