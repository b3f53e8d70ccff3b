#pragma once
// Tabular Q-learning as the paper (Israilov et al. 2023, §4) describes it, in one place: Agent::train reads
// top to bottom (epsilon per episode, epsilon-greedy behaviour, the Q-learning target, the periodic
// greedy evaluation of docs/evaluation.md). Its whole state is the table plus Progress, which is
// what the checkpoint holds. The training step allocates nothing; the table is one flat float32 array.
#include <algorithm>
#include <array>
#include <atomic>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <functional>
#include <limits>
#include <string>
#include <vector>

#include "pendulum/experiment/protocol.hpp"
#include "pendulum/experiment/run_folder.hpp"
#include "pendulum/qlearn/config.hpp"
#include "pendulum/qlearn/environments.hpp"
#include "pendulum/qlearn/grid.hpp"

namespace pendulum::qlearn {

// The behaviour policy's random numbers: xoshiro256** (fast, and its state is four integers the
// checkpoint can hold, unlike std::mt19937_64 which would cost 2.5 kB and a slow text dump).
class Rng {
 public:
  explicit Rng(std::uint64_t seed = 1) {
    for (auto& w : s) {  // splitmix64 expansion of the seed
      seed += 0x9e3779b97f4a7c15ULL;
      std::uint64_t z = seed;
      z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
      z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
      w = z ^ (z >> 31);
    }
  }
  std::uint64_t next() {
    const std::uint64_t result = rotl(s[1] * 5, 7) * 9;
    const std::uint64_t t = s[1] << 17;
    s[2] ^= s[0];
    s[3] ^= s[1];
    s[1] ^= s[2];
    s[0] ^= s[3];
    s[2] ^= t;
    s[3] = rotl(s[3], 45);
    return result;
  }
  double uniform() { return double(next() >> 11) * 0x1.0p-53; }       // [0, 1)
  int action() { return int(((next() >> 32) * std::uint64_t(kActions)) >> 32); }  // 0..2
  std::array<std::uint64_t, 4> s{};

 private:
  static std::uint64_t rotl(std::uint64_t x, int k) { return (x << k) | (x >> (64 - k)); }
};

// Everything besides the table that a checkpoint must hold for resume == uninterrupted run.
struct Progress {
  std::uint64_t episode = 0;  // finished training episodes
  std::uint64_t steps = 0;    // cumulative training steps
  double wall_s = 0.0;        // training wall time, summed over resumes
  double best_score = -std::numeric_limits<double>::infinity();
  std::uint64_t best_step = 0;
  double last_score = std::numeric_limits<double>::quiet_NaN();
  std::uint64_t evaluations = 0;
  std::uint64_t last_eval_step = 0;
  std::uint64_t next_eval_step = 0;
  std::uint64_t next_checkpoint_step = 0;
  // The learning.csv block not yet written (log_every_episodes > 1).
  double block_return = 0.0;
  std::uint64_t block_length = 0, block_episodes = 0;
  // Sizes of the CSV files when the checkpoint was written: resume cuts them back to this.
  std::uint64_t learning_csv_bytes = 0, inference_csv_bytes = 0;
  Rng rng;
};

using experiment::EvalResult;

// Where training reports to; every member is optional.
struct TrainHooks {
  experiment::RunFolder* run = nullptr;  // learning.csv and inference.csv rows
  std::function<void(const std::string&)> log;
  // Called about once per second of `clock` (a terminal progress line).
  std::function<void(const Progress&, double epsilon, double moving_average)> progress;
  std::function<void()> checkpoint;  // a checkpoint is due (episode boundary)
  std::function<void()> new_best;    // the table just scored best
  std::function<double()> clock;     // monotonic seconds; injected by tests
  const std::atomic<bool>* stop = nullptr;   // interruption request (signal)
  std::uint64_t stop_after_episodes = 0;     // 0: none; else stop (incomplete) at this episode
};

// The Q-learning update (the paper, §4) on one entry: Q(s,a) += alpha (target - Q(s,a)).
inline void q_update(float* q_s, const float* q_next, int a, double reward, bool bootstrap,
                     double alpha, double gamma) {
  const double best_next = std::max({q_next[0], q_next[1], q_next[2]});
  const double target = reward + (bootstrap ? gamma * best_next : 0.0);
  q_s[a] = float(q_s[a] + alpha * (target - q_s[a]));
}

// numpy.argmax: the first maximum (with Q = 0 everywhere this is action 0).
inline int greedy_action(const float* q) {
  // Selects, not branches: which action is best is data, and a mispredicted branch costs more
  // than the whole comparison.
  const int a01 = q[1] > q[0] ? 1 : 0;
  const float m01 = q[1] > q[0] ? q[1] : q[0];
  return q[2] > m01 ? 2 : a01;
}

class Agent {
 public:
  Agent(const RunConfig& config, Grid grid)
      : config_(config), grid_(std::move(grid)), table_(grid_.entries(), 0.0f) {
    progress_.rng = Rng(config.seed);
    progress_.next_eval_step = config.eval.next_after(0);
    progress_.next_checkpoint_step = config.q.checkpoint_every_steps;
  }

  const RunConfig& config() const { return config_; }
  const Grid& grid() const { return grid_; }
  std::vector<float>& table() { return table_; }
  const std::vector<float>& table() const { return table_; }
  Progress& progress() { return progress_; }
  const Progress& progress() const { return progress_; }
  bool finished() const {
    const auto& s = config_.q;
    return progress_.episode >= s.episodes || (s.total_steps > 0 && progress_.steps >= s.total_steps);
  }

  // Trains until the budget is spent (returns true) or a stop is requested (false; the state is
  // consistent at an episode boundary and can be checkpointed). `eval_env` may be `env`.
  template <class Env, class EvalEnv>
  bool train(Env& env, EvalEnv& eval_env, const TrainHooks& h) {
    const QLearningSettings& s = config_.q;
    const double d = s.epsilon_d();
    const double norm = 1.0 / double(config_.task.episode_steps);
    const auto clock = h.clock ? h.clock : [] { return 0.0; };
    const double t0 = clock(), wall0 = progress_.wall_s;
    double last_progress = t0;
    float* const Q = table_.data();
    Progress& P = progress_;
    Rng rng = P.rng;  // a local copy stays in registers across the libm calls of the step

    while (!finished()) {
      if ((h.stop && h.stop->load(std::memory_order_relaxed)) ||
          (h.stop_after_episodes > 0 && P.episode >= h.stop_after_episodes))
        return false;

      // --- one training episode ---
      const double epsilon = epsilon_for_episode(P.episode, d, s.epsilon_min);
      if constexpr (requires { env.begin_episode(P.episode); }) env.begin_episode(P.episode);  // a drawn plant
      std::size_t state = grid_.state_index(env.reset());
      double episode_return = 0.0;
      std::uint64_t length = 0;
      for (;;) {
        float* q = Q + state * kActions;
        const bool explore = rng.uniform() < epsilon;
        const int a = explore ? rng.action() : greedy_action(q);
        const Step st = env.step(a);
        const std::size_t next = grid_.state_index(st.observation);
        q_update(q, Q + next * kActions, a, st.reward, !st.terminated || s.bootstrap_terminal,
                 s.alpha, s.gamma);
        episode_return += st.reward;
        ++length;
        state = next;
        if (st.terminated || st.truncated) break;
      }
      P.steps += length;
      ++P.episode;
      P.rng = rng;

      // --- bookkeeping at the episode boundary ---
      const double normalised = episode_return * norm;
      recent_[recent_next_++ % recent_.size()] = normalised;
      P.block_return += normalised;
      P.block_length += length;
      if (++P.block_episodes == s.log_every_episodes) {
        P.wall_s = wall0 + (clock() - t0);
        write_learning_row(h, epsilon);
      }
      if (h.progress && (P.episode & 255) == 0) {
        const double now = clock();
        if (now - last_progress >= 1.0) {
          last_progress = now;
          P.wall_s = wall0 + (now - t0);
          h.progress(P, epsilon, moving_average());
        }
      }
      if (P.steps >= P.next_eval_step) {
        P.wall_s = wall0 + (clock() - t0);
        run_evaluation(eval_env, h);
      }
      if (s.checkpoint_every_steps > 0 && P.steps >= P.next_checkpoint_step) {
        P.next_checkpoint_step = (P.steps / s.checkpoint_every_steps + 1) * s.checkpoint_every_steps;
        P.wall_s = wall0 + (clock() - t0);
        if (h.checkpoint) h.checkpoint();
      }
    }
    // Close the run: the last partial block, and a score for the final table.
    P.wall_s = wall0 + (clock() - t0);
    if (P.block_episodes > 0) write_learning_row(h, epsilon_for_episode(P.episode - 1, d, s.epsilon_min));
    if (P.evaluations == 0 || P.last_eval_step != P.steps) run_evaluation(eval_env, h);
    P.wall_s = wall0 + (clock() - t0);
    return true;
  }

  // The greedy episodes of the evaluation protocol (docs/evaluation.md); `hooks.trajectory` gets
  // every step where the environment reports its state (TracedEnv).
  template <class Env>
  EvalResult evaluate(Env& env, const experiment::EvalHooks& hooks = {}) const {
    if constexpr (requires { env.begin_evaluation(); }) env.begin_evaluation();
    return experiment::evaluate(env, config_.eval, config_.task.episode_steps,
                                [this](const sim::Observation& o) { return greedy(o); }, hooks,
                                config_.model.dt);
  }
  // The table's greedy action in the state `o` falls in.
  int greedy(const sim::Observation& o) const {
    return greedy_action(table_.data() + grid_.state_index(o) * kActions);
  }

 private:
  template <class Env>
  void run_evaluation(Env& env, const TrainHooks& h) {
    Progress& P = progress_;
    const EvalResult r = evaluate(env);
    ++P.evaluations;
    P.last_eval_step = P.steps;
    P.last_score = r.score;
    P.next_eval_step = config_.eval.next_after(P.steps);
    if (h.run) h.run->inference_rows(P.steps, r);
    const bool best = r.score > P.best_score;
    if (best) {
      P.best_score = r.score;
      P.best_step = P.steps;
    }
    if (h.log) h.log(eval_line(r.score, best));
    if (best && h.new_best) h.new_best();
  }
  void write_learning_row(const TrainHooks& h, double epsilon);
  std::string eval_line(double score, bool best) const;
  double moving_average() const;

  RunConfig config_;
  Grid grid_;
  std::vector<float> table_;
  Progress progress_;
  std::array<double, 300> recent_{};  // the progress line's moving average (not checkpointed)
  std::uint64_t recent_next_ = 0;
};

}  // namespace pendulum::qlearn
