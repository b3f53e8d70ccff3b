#pragma once
// The evaluation protocol of paper.md §3 (greedy episodes from θ0 = +10° … −10°, mean normalised
// return) and where episodes come from (the in-process twin or the daemon).
#include <cstdint>
#include <functional>
#include <memory>
#include <vector>

#include "pendulum/env/make_environment.hpp"
#include "pendulum/nn/mlp.hpp"
#include "pendulum/sim/environment.hpp"

namespace pendulum::dqn {

// Local twins are made afresh, seeded from (seed, role, index), for every training episode and
// every evaluation (always the same stream): a resumed run then draws exactly the noise an
// uninterrupted one would have.
// A daemon is one plant: it is connected once and used for everything.
class EnvironmentSource {
 public:
  explicit EnvironmentSource(const env::EnvironmentSpec& spec);
  bool local() const { return spec_.endpoint == "local"; }
  sim::Environment& training(std::int64_t episode);
  sim::Environment& evaluation();

 private:
  sim::Environment& make(std::unique_ptr<sim::Environment>& slot, std::uint64_t role, std::int64_t index);
  env::EnvironmentSpec spec_;
  std::unique_ptr<sim::Environment> remote_, training_, evaluation_;
};

std::uint64_t derive_seed(std::uint64_t seed, std::uint64_t role, std::uint64_t index);

struct EpisodeResult {
  double theta0 = 0.0;              // rad
  double normalised_return = 0.0;   // return / task.episode_steps
  int length = 0;
};

// One row of a trajectory: step 0 is the start state (action -1); row k >= 1 is the state after
// the k-th step, with the action, applied voltage and reward of that step.
struct TrajectoryRow {
  int episode_index;
  double theta0;
  int step;
  double t;
  sim::State state;
  int action;
  double voltage;
  double reward;
};
using TrajectorySink = std::function<void(const TrajectoryRow&)>;

// Greedy episodes of `net` from rest at each θ0 (x = ẋ = θ̇ = 0).
std::vector<EpisodeResult> evaluate_policy(const nn::Mlp& net, sim::Environment& env,
                                           const std::vector<double>& theta0_rad,
                                           const TrajectorySink& sink = {});
double mean_score(const std::vector<EpisodeResult>& results);

inline void to_float(const sim::Observation& o, float* out) {
  for (int i = 0; i < sim::kObservationSize; ++i) out[i] = float(o[i]);
}

}  // namespace pendulum::dqn
