#include "pendulum/dqn/evaluation.hpp"

#include <algorithm>
#include <stdexcept>
#include <utility>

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

ObservationHistory::ObservationHistory(InputLayout layout)
    : layout_(layout), v_(std::size_t(std::max(layout.size(), 0))) {
  if (layout.history < 1)
    throw std::invalid_argument("observation history must be >= 1, not " + std::to_string(layout.history));
}

void ObservationHistory::write_slot(float* slot, const sim::Observation& o, int action_before) const {
  to_float(o, slot);
  if (layout_.last_action) slot[sim::kObservationSize] = float(action_before - 1);
}

const float* ObservationHistory::reset(const sim::Observation& o) {
  const int slot = layout_.slot();
  for (std::size_t j = 0; j < v_.size(); j += std::size_t(slot)) write_slot(v_.data() + j, o, 1);
  return v_.data();
}

const float* ObservationHistory::push(const sim::Observation& o, int action_before) {
  std::copy_backward(v_.begin(), v_.end() - layout_.slot(), v_.end());
  write_slot(v_.data(), o, action_before);
  return v_.data();
}

GreedyPolicy::GreedyPolicy(Networks nets, InputLayout layout, const std::string& source)
    : nets_(std::move(nets)), history_(layout) {
  if (nets_.empty()) throw std::invalid_argument(source + ": a policy needs a network");
  // Callers take the layout from the checkpoints (input_layout, which checks it) or the run's
  // configuration; a mismatch here is a programming error.
  for (const nn::Mlp* net : nets_)
    if (net->input_size() != layout.size() || net->output_size() != nets_.front()->output_size())
      throw std::invalid_argument(source + ": a network has " + std::to_string(net->input_size()) +
                                  " inputs, the input layout " + std::to_string(layout.size()));
  sum_.resize(nets_.front()->output_size());
}

int GreedyPolicy::operator()(const sim::Observation& o) {
  const float* input = fresh_ ? history_.reset(o) : history_.push(o, last_action_);
  fresh_ = false;
  if (nets_.size() == 1) {
    last_action_ = nn::argmax_action(*nets_.front(), input, a_, b_);
  } else {
    sum_.setZero();
    for (const nn::Mlp* net : nets_) sum_ += nn::ConstVectorMap(nn::q_values(*net, input, a_, b_), sum_.size());
    Eigen::Index best = 0;
    sum_.maxCoeff(&best);
    last_action_ = int(best);
  }
  return last_action_;
}

experiment::RestCheck check_rest_start(const Networks& nets, InputLayout layout, const env::EnvironmentSpec& spec) {
  auto env = env::make_environment(env::noise_free_twin(spec));
  GreedyPolicy policy(nets, layout, "check_rest_start");
  return experiment::check_rest_start(
      *env, env->task().episode_steps, [&](const sim::Observation& o) { return policy(o); },
      [&] { policy.begin_episode(); }, env->plant().dt());
}

experiment::EvalResult evaluate_policy(const Networks& nets, InputLayout layout, env::Environment& env,
                                       const experiment::EvalProtocol& protocol,
                                       const experiment::EvalHooks& hooks) {
  GreedyPolicy policy(nets, layout, "evaluate_policy");
  experiment::EvalHooks h = hooks;
  h.begin_episode = [&] {
    policy.begin_episode();
    if (hooks.begin_episode) hooks.begin_episode();
  };
  return experiment::evaluate(
      env, protocol, env.task().episode_steps, [&](const sim::Observation& o) { return policy(o); }, h,
      env.plant().dt());
}

std::vector<experiment::CaseResult> evaluate_policy_on_cases(const Networks& nets, InputLayout layout,
                                                             const std::vector<experiment::PlantCase>& cases,
                                                             const env::EnvironmentSpec& nominal,
                                                             const experiment::EvalProtocol& protocol) {
  GreedyPolicy policy(nets, layout, "evaluate_policy_on_cases");
  return experiment::evaluate_cases(
      cases, nominal, protocol, [&](const sim::Observation& o) { return policy(o); },
      [&] { policy.begin_episode(); });
}

}  // namespace pendulum::dqn
