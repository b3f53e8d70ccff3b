#pragma once
// Where the DQN's episodes come from (the in-process twin, reseeded per episode, or the daemon),
// and its greedy policy under the evaluation protocol of docs/evaluation.md.
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "pendulum/dqn/config.hpp"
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

// The input of InputLayout: reset() fills every slot with an episode's first observation (and the
// action 0: the motor is off at an episode's start); push() adds the newest. With history 1 and no
// action it is to_float of the current observation.
class ObservationHistory {
 public:
  explicit ObservationHistory(InputLayout layout);
  const float* reset(const sim::Observation& o);
  // `action_before`: the action index (0 = -U, 1 = 0 V, 2 = +U) whose step led to `o`.
  const float* push(const sim::Observation& o, int action_before);
  const float* data() const { return v_.data(); }
  int size() const { return int(v_.size()); }

 private:
  void write_slot(float* slot, const sim::Observation& o, int action_before) const;
  InputLayout layout_;
  std::vector<float> v_;
};

// The networks a greedy policy acts with: one, or an ensemble (several networks of the same input
// layout, e.g. the best.pb of several seeds) that acts on the sum of their Q-values.
using Networks = std::vector<const nn::Mlp*>;

// The greedy policy of `nets` (argmax over the summed Q-values; with one network, its own argmax)
// on the observations it was given, as inputs of `layout`; begin_episode() before each episode,
// so that its first observation fills the history. Throws std::invalid_argument naming `source`
// if a network's input is not the layout's.
class GreedyPolicy {
 public:
  GreedyPolicy(Networks nets, InputLayout layout, const std::string& source);
  int operator()(const sim::Observation& o);
  void begin_episode() { fresh_ = true; }

 private:
  Networks nets_;
  ObservationHistory history_;
  nn::Vector a_, b_, sum_;
  bool fresh_ = true;
  int last_action_ = 1;
};

// experiment::check_rest_start of the greedy policy of `nets` on the noise-free in-process twin of
// `spec`'s plant (never on a daemon: a check must not move the rig).
experiment::RestCheck check_rest_start(const Networks& nets, InputLayout layout, const env::EnvironmentSpec& spec);

// The protocol's greedy episodes of `net` (argmax over its Q-values) on inputs of `layout`.
experiment::EvalResult evaluate_policy(const Networks& nets, InputLayout layout, env::Environment& env,
                                       const experiment::EvalProtocol& protocol,
                                       const experiment::EvalHooks& hooks = {});

// The same greedy policy on each plant of `cases` around `nominal` (experiment::evaluate_cases).
std::vector<experiment::CaseResult> evaluate_policy_on_cases(const Networks& nets, InputLayout layout,
                                                             const std::vector<experiment::PlantCase>& cases,
                                                             const env::EnvironmentSpec& nominal,
                                                             const experiment::EvalProtocol& protocol);

}  // namespace pendulum::dqn
