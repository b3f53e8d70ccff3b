#pragma once
// Where the DQN's episodes come from (the in-process twin, reseeded per episode, or the daemon),
// and its greedy policy under the evaluation protocol of docs/evaluation.md.
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "pendulum/env/make_environment.hpp"
#include "pendulum/experiment/protocol.hpp"
#include "pendulum/experiment/robustness.hpp"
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

// The network's input: the last k observations, newest first (dqn.observation_history, the
// checkpoint's observation.history); reset() fills all k with an episode's first observation.
// With k = 1 it is to_float of the current observation.
class ObservationHistory {
 public:
  explicit ObservationHistory(int k);
  // k from a network's input size (a multiple of the observation's); throws otherwise.
  static int of_network(const nn::Mlp& net, const std::string& source);
  const float* reset(const sim::Observation& o);
  const float* push(const sim::Observation& o);
  const float* data() const { return v_.data(); }
  int size() const { return int(v_.size()); }

 private:
  std::vector<float> v_;
};

// The protocol's greedy episodes of `net` (argmax over its Q-values); the network's input size
// says how many observations it stacks (ObservationHistory).
experiment::EvalResult evaluate_policy(const nn::Mlp& net, env::Environment& env,
                                       const experiment::EvalProtocol& protocol,
                                       const experiment::EvalHooks& hooks = {});

// The same greedy policy on each plant of `cases` around `nominal` (experiment::evaluate_cases).
std::vector<experiment::CaseResult> evaluate_policy_on_cases(const nn::Mlp& net,
                                                             const std::vector<experiment::PlantCase>& cases,
                                                             const env::EnvironmentSpec& nominal,
                                                             const experiment::EvalProtocol& protocol);

}  // namespace pendulum::dqn
