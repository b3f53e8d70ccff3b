#include "pendulum/dqn/evaluation.hpp"

namespace pendulum::dqn {
using env::kEvaluationRole;
using env::kTrainingRole;

EnvironmentSource::EnvironmentSource(const env::EnvironmentSpec& spec) : spec_(spec) {
  // A first instance says whether copies can be made at all; a daemon's is kept.
  auto first = env::make_environment(spec_);
  if (!first->capabilities().copies) remote_ = std::move(first);
}

env::Environment& EnvironmentSource::make(std::unique_ptr<env::Environment>& slot, std::uint64_t role,
                                          std::int64_t index) {
  if (remote_) return *remote_;
  // Training episodes run on drawn plants when randomised; evaluations on the configured one.
  env::EnvironmentSpec s = role == kTrainingRole ? env::draw_plant(spec_, std::uint64_t(index)) : spec_;
  s.seed = derive_seed(spec_.seed, role, std::uint64_t(index));
  slot = env::make_environment(s);
  return *slot;
}

// Each role has its own slot: an evaluation in mid-episode must not replace the training twin.
env::Environment& EnvironmentSource::training(std::int64_t episode) { return make(training_, kTrainingRole, episode); }
// Every evaluation draws the same noise (a fixed test set): scores of different checkpoints are
// comparable, and `eval` of best.pb reproduces the score recorded during training.
env::Environment& EnvironmentSource::evaluation() { return make(evaluation_, kEvaluationRole, 0); }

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
