#include "pendulum/dqn/evaluation.hpp"

#include <algorithm>
#include <stdexcept>

#include "pendulum/base/config.hpp"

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

ObservationHistory::ObservationHistory(int k) : v_(std::size_t(std::max(k, 1)) * sim::kObservationSize) {
  if (k < 1) throw std::invalid_argument("observation history must be >= 1, not " + std::to_string(k));
}

int ObservationHistory::of_network(const nn::Mlp& net, const std::string& source) {
  const int n = net.input_size();
  if (n <= 0 || n % sim::kObservationSize != 0)
    throw base::ConfigError(source + ": the network has " + std::to_string(n) + " inputs, not a multiple of the " +
                            std::to_string(sim::kObservationSize) + " of an observation");
  return n / sim::kObservationSize;
}

const float* ObservationHistory::reset(const sim::Observation& o) {
  for (std::size_t j = 0; j < v_.size(); j += sim::kObservationSize) to_float(o, v_.data() + j);
  return v_.data();
}

const float* ObservationHistory::push(const sim::Observation& o) {
  std::copy_backward(v_.begin(), v_.end() - sim::kObservationSize, v_.end());
  to_float(o, v_.data());
  return v_.data();
}

namespace {

// The greedy policy of `net` (argmax over its Q-values) on the last k observations it was given;
// begin_episode() before each episode, so that its first observation fills the history.
class GreedyPolicy {
 public:
  GreedyPolicy(const nn::Mlp& net, const std::string& source)
      : net_(net), history_(ObservationHistory::of_network(net, source)) {}
  int operator()(const sim::Observation& o) {
    const float* obs = fresh_ ? history_.reset(o) : history_.push(o);
    fresh_ = false;
    return nn::argmax_action(net_, obs, a_, b_);
  }
  void begin_episode() { fresh_ = true; }

 private:
  const nn::Mlp& net_;
  ObservationHistory history_;
  nn::Vector a_, b_;
  bool fresh_ = true;
};

}  // namespace

experiment::EvalResult evaluate_policy(const nn::Mlp& net, env::Environment& env,
                                       const experiment::EvalProtocol& protocol,
                                       const experiment::EvalHooks& hooks) {
  GreedyPolicy policy(net, "evaluate_policy");
  experiment::EvalHooks h = hooks;
  h.begin_episode = [&] {
    policy.begin_episode();
    if (hooks.begin_episode) hooks.begin_episode();
  };
  return experiment::evaluate(
      env, protocol, env.task().episode_steps, [&](const sim::Observation& o) { return policy(o); }, h,
      env.plant().dt());
}

std::vector<experiment::CaseResult> evaluate_policy_on_cases(const nn::Mlp& net,
                                                             const std::vector<experiment::PlantCase>& cases,
                                                             const env::EnvironmentSpec& nominal,
                                                             const experiment::EvalProtocol& protocol) {
  GreedyPolicy policy(net, "evaluate_policy_on_cases");
  return experiment::evaluate_cases(
      cases, nominal, protocol, [&](const sim::Observation& o) { return policy(o); },
      [&] { policy.begin_episode(); });
}

}  // namespace pendulum::dqn
