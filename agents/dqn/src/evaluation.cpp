#include "pendulum/dqn/evaluation.hpp"

namespace pendulum::dqn {

std::uint64_t derive_seed(std::uint64_t seed, std::uint64_t role, std::uint64_t index) {
  // splitmix64 over the three words: independent streams for every (role, index).
  std::uint64_t z = seed;
  for (std::uint64_t w : {role, index}) {
    z += 0x9e3779b97f4a7c15ULL + w;
    z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
    z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
    z ^= z >> 31;
  }
  return z;
}

EnvironmentSource::EnvironmentSource(const env::EnvironmentSpec& spec) : spec_(spec) {
  // A first instance says whether copies can be made at all; a daemon's is kept.
  auto first = env::make_environment(spec_);
  if (!first->capabilities().copies) remote_ = std::move(first);
}

env::Environment& EnvironmentSource::make(std::unique_ptr<env::Environment>& slot, std::uint64_t role,
                                          std::int64_t index) {
  if (remote_) return *remote_;
  env::EnvironmentSpec s = spec_;
  s.seed = derive_seed(spec_.seed, role, std::uint64_t(index));
  slot = env::make_environment(s);
  return *slot;
}

// Each role has its own slot: an evaluation in mid-episode must not replace the training twin.
env::Environment& EnvironmentSource::training(std::int64_t episode) { return make(training_, 1, episode); }
// Every evaluation draws the same noise (a fixed test set): scores of different checkpoints are
// comparable, and `eval` of best.pb reproduces the score recorded during training.
env::Environment& EnvironmentSource::evaluation() { return make(evaluation_, 2, 0); }

experiment::EvalResult evaluate_policy(const nn::Mlp& net, env::Environment& env,
                                       const experiment::EvalProtocol& protocol,
                                       const experiment::EvalHooks& hooks) {
  nn::Vector a, b;
  float obs[sim::kObservationSize];
  return experiment::evaluate(
      env, protocol, env.task().episode_steps,
      [&](const sim::Observation& o) {
        to_float(o, obs);
        return nn::argmax_action(net, obs, a, b);
      },
      hooks, env.plant().dt());
}

}  // namespace pendulum::dqn
