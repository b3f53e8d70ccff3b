#pragma once
// The evaluation protocol of docs/evaluation.md, once for every agent: greedy episodes from rest at
// x = 0, one per start angle θ0 = linspace(first, last, episodes), scored by the mean normalised
// return (return / task.episode_steps). `evaluate` is a template over the environment (the
// in-process fast twin or any sim::Environment) and the policy, so that the tabular agent's
// evaluations, which cost as many steps as its training, stay inlined.
#include <atomic>
#include <concepts>
#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include "pendulum/base/config.hpp"
#include "pendulum/sim/state.hpp"

namespace pendulum::experiment {

struct EvalProtocol {
  std::uint64_t every_steps = 5000;  // 0: no evaluation during training
  std::uint64_t per_decade = 0;      // extra evaluations at 10^(k/per_decade) steps (log x-axes)
  double theta0_first_deg = 10.0, theta0_last_deg = -10.0;
  int episodes = 10;
  double target_score = 0.90;        // summary.json reports when it was first reached
  bool stop_at_target = false;       // end the run once the target score is reached
  // Start angles given one by one (rad), instead of the linspace; `episodes` is their number.
  std::vector<double> explicit_theta0;
  double start_x = 0.0;              // m, the cart's start (the protocol's: centred)

  // numpy.linspace(first, last, episodes)[i] in rad: start + i*step, the last value exactly `last`.
  double theta0(int i) const;
  std::vector<double> theta0_rad() const;
  // The next evaluation point after `steps`: multiples of every_steps, plus (per_decade > 0) the
  // rounded-up points 10^(k/per_decade). UINT64_MAX: none.
  std::uint64_t next_after(std::uint64_t steps) const;
};

// Which of the optional keys an agent's `eval:` section accepts (the others are refused).
struct EvalKeys {
  bool per_decade = false;
  bool target = false;  // target_score, stop_at_target
};
// Reads `eval:` (every_steps, theta0_deg: [first, last], episodes, and the keys of `keys`).
EvalProtocol read_eval_protocol(base::ConfigSection section, EvalKeys keys = {});

struct EpisodeResult {
  int index = 0;
  double theta0 = 0.0;             // rad
  double normalised_return = 0.0;  // return / task.episode_steps
  int length = 0;
};

struct EvalResult {
  std::vector<EpisodeResult> episodes;
  double score = 0.0;              // mean normalised return
  bool interrupted = false;        // a stop request ended it early (score of the finished ones)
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

struct EvalHooks {
  TrajectorySink trajectory;                // every step (environments that report their state)
  const std::atomic<bool>* stop = nullptr;  // checked before every step
  std::function<void()> begin_episode;      // e.g. a controller's mode reset
};

// Runs the protocol with `policy(observation) -> action` on `env` (reset(start), step(action) ->
// {observation, reward, terminated, truncated[, state, applied_voltage]}).
template <class Env, class Policy>
EvalResult evaluate(Env& env, const EvalProtocol& protocol, int episode_steps, Policy&& policy,
                    const EvalHooks& hooks = {}, double dt = 0.0) {
  EvalResult r;
  const double norm = 1.0 / double(episode_steps);
  for (int i = 0; i < protocol.episodes; ++i) {
    const double theta0 = protocol.theta0(i);
    const sim::State start{protocol.start_x, 0.0, theta0, 0.0};
    if (hooks.begin_episode) hooks.begin_episode();
    sim::Observation obs = env.reset(start);
    if (hooks.trajectory) hooks.trajectory({i, theta0, 0, 0.0, start, -1, 0.0, 0.0});
    double ret = 0.0;
    int length = 0;
    for (;;) {
      if (hooks.stop && hooks.stop->load(std::memory_order_relaxed)) {
        r.interrupted = true;
        break;
      }
      const int a = policy(obs);
      const auto st = env.step(a);
      ret += st.reward;
      ++length;
      if constexpr (requires { st.state; st.applied_voltage; }) {
        if (hooks.trajectory)
          hooks.trajectory({i, theta0, length, length * dt, st.state, a, st.applied_voltage, st.reward});
      }
      obs = st.observation;
      if (st.terminated || st.truncated) break;
    }
    if (r.interrupted) break;
    r.episodes.push_back({i, theta0, ret * norm, length});
    r.score += ret * norm / protocol.episodes;
  }
  if (r.interrupted) {
    // The finished episodes' mean, so that an interrupted score still means something.
    r.score = 0.0;
    for (const auto& e : r.episodes) r.score += e.normalised_return;
    if (!r.episodes.empty()) r.score /= double(r.episodes.size());
  }
  return r;
}

// Starts near rest, which the protocol's default (±10°) never tries: the daemon's twin resets to
// exact rest (x = ẋ = θ = θ̇ = 0), the rig to a pendulum hanging still, read to one encoder count
// (2400 counts/rev), with the cart within its centring tolerance (10 mm). Under 0 V nothing moves
// from exact rest (no force acts), so the observation never changes, and a greedy policy that
// answers 0 V there never starts; a count or a centimetre off, its input is another one, and its
// answer may be too. The check runs one episode from each start.
struct RestStart {
  double x, theta;  // m, rad; velocities 0
};
inline constexpr double kEncoderCount = 2.0 * 3.14159265358979323846 / 2400.0;
inline constexpr RestStart kRestStarts[] = {{0.0, 0.0}, {0.0, kEncoderCount}, {0.0, -kEncoderCount},
                                            {0.01, 0.0}, {-0.01, 0.0}};
// A normalised return below this: no swing-up was held (a pendulum swinging ±30° about hanging
// scores about 0.03, a cart that leaves the track less than 0; a swing-up held to the end of the
// episode, 0.3 and more).
inline constexpr double kSwingUpReturn = 0.1;

struct RestCheck {
  std::vector<double> returns;  // one per kRestStarts
  int failed() const;           // starts whose return is below kSwingUpReturn
  bool swings_up() const { return failed() == 0; }
};

// One episode of `policy` from each of kRestStarts on `env`, which should be the noise-free twin
// of the policy's plant (measurement noise would move the observation off rest). `begin_episode`
// as EvalHooks's.
template <class Env, class Policy>
RestCheck check_rest_start(Env& env, int episode_steps, Policy&& policy, const std::function<void()>& begin_episode,
                           double dt = 0.0) {
  RestCheck r;
  EvalHooks hooks;
  hooks.begin_episode = begin_episode;
  for (const RestStart& start : kRestStarts) {
    EvalProtocol one;
    one.episodes = 1;
    one.explicit_theta0 = {start.theta};
    one.start_x = start.x;
    r.returns.push_back(evaluate(env, one, episode_steps, policy, hooks, dt).score);
  }
  return r;
}

// One line for a command's output: the returns, and a warning if a start does not swing up.
std::string describe(const RestCheck& check);

}  // namespace pendulum::experiment
