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
  if (!local()) remote_ = env::make_environment(spec_);
}

sim::Environment& EnvironmentSource::make(std::unique_ptr<sim::Environment>& slot, std::uint64_t role,
                                          std::int64_t index) {
  if (!local()) return *remote_;
  env::EnvironmentSpec s = spec_;
  s.seed = derive_seed(spec_.seed, role, std::uint64_t(index));
  slot = env::make_environment(s);
  return *slot;
}

// Each role has its own slot: an evaluation in mid-episode must not replace the training twin.
sim::Environment& EnvironmentSource::training(std::int64_t episode) { return make(training_, 1, episode); }
// Every evaluation draws the same noise (a fixed test set): scores of different checkpoints are
// comparable, and `eval` of best.pb reproduces the score recorded during training.
sim::Environment& EnvironmentSource::evaluation() { return make(evaluation_, 2, 0); }

std::vector<EpisodeResult> evaluate_policy(const nn::Mlp& net, sim::Environment& env,
                                           const std::vector<double>& theta0_rad,
                                           const TrajectorySink& sink) {
  std::vector<EpisodeResult> results;
  nn::Vector a, b;
  float obs[sim::kObservationSize];
  const double dt = env.plant().dt();
  for (size_t e = 0; e < theta0_rad.size(); ++e) {
    sim::State start{};
    start.theta = theta0_rad[e];
    to_float(env.reset(start), obs);
    if (sink) sink({int(e), theta0_rad[e], 0, 0.0, start, -1, 0.0, 0.0});
    EpisodeResult r;
    r.theta0 = theta0_rad[e];
    double total = 0.0;
    for (;;) {
      const int action = nn::argmax_action(net, obs, a, b);
      const sim::Transition tr = env.step(action);
      total += tr.reward;
      ++r.length;
      if (sink)
        sink({int(e), theta0_rad[e], r.length, r.length * dt, tr.state, action, tr.applied_voltage,
              tr.reward});
      to_float(tr.observation, obs);
      if (tr.terminated || tr.truncated) break;
    }
    r.normalised_return = total / env.task().episode_steps;
    results.push_back(r);
  }
  return results;
}

double mean_score(const std::vector<EpisodeResult>& results) {
  if (results.empty()) return 0.0;
  double s = 0.0;
  for (const auto& r : results) s += r.normalised_return;
  return s / double(results.size());
}

}  // namespace pendulum::dqn
