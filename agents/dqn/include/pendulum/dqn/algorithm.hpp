#pragma once
// DQN as the paper's agent runs it (Israilov et al. 2023, §4: Stable-Baselines3 1.2 DQN.learn), top to
// bottom: act() is ε-greedy, step() stores the transition and does the per-step work (target
// update, step-unit training), end_episode() the per-episode training. Everything the algorithm
// remembers is in TrainingState, so a checkpoint is serialize(state) and a resume restore().
// Where episodes come from, evaluations, logs and files are the trainer's (trainer.cpp).
#include <cstdint>
#include <functional>
#include <limits>
#include <random>

#include "pendulum/dqn/config.hpp"
#include "pendulum/dqn/learner.hpp"
#include "pendulum/dqn/replay_buffer.hpp"
#include "pendulum/v1/dqn_checkpoint.pb.h"

namespace pendulum::dqn {

struct Counters {
  std::int64_t total_steps = 0;
  std::int64_t episodes = 0;
  std::int64_t steps_since_training = 0;
  std::int64_t evaluations = 0;
  double wall_s = 0.0;  // at the last checkpoint (the trainer adds the time of this process)
  double cpu_s = 0.0;
  double best_score = -std::numeric_limits<double>::infinity();
  std::int64_t best_step = -1;
  double best_selection_score = -std::numeric_limits<double>::infinity();  // eval.selection only
  double last_score = std::numeric_limits<double>::quiet_NaN();
  std::int64_t first_target_step = -1;
  double first_target_wall_s = std::numeric_limits<double>::quiet_NaN();
};

struct TrainingState {
  explicit TrainingState(const RunConfig& rc);
  Learner learner;
  ReplayBuffer buffer;
  std::mt19937_64 explore_rng, sample_rng;
  Counters counters;
};

LearnerConfig learner_config(const DqnConfig& c);

class Dqn {
 public:
  explicit Dqn(const RunConfig& rc);

  int act(const float* observation);
  // After env.step(action) from `observation`: the transition, then the per-step schedule.
  void step(const float* observation, int action, float reward, const float* next_observation,
            bool terminated, bool truncated);
  void end_episode();
  bool done() const { return state_.counters.total_steps >= c_.total_timesteps; }
  double epsilon() const { return c_.epsilon(state_.counters.total_steps); }

  TrainingState& state() { return state_; }
  const TrainingState& state() const { return state_; }
  // Tests: called right after each target update with the step and both parameter vectors.
  std::function<void(std::int64_t, const nn::Vector&, const nn::Vector&)> on_target_update;

 private:
  void train(std::int64_t gradient_steps);
  std::int64_t gradient_steps_now() const;

  DqnConfig c_;
  TrainingState state_;
  std::vector<std::int32_t> indices_;
  std::uniform_real_distribution<double> unit_{0.0, 1.0};
  std::uniform_int_distribution<int> random_action_{0, sim::kActionCount - 1};
};

// The state part of last.pb: networks, optimizer, replay buffer, target cache, random streams and
// counters (counters.wall_s/cpu_s as given). The rest of the message is the trainer's.
void serialize(const TrainingState& state, v1::DqnCheckpoint* out);
// Refuses a checkpoint whose shapes differ from the state's configuration (naming `source`).
void restore(TrainingState& state, const v1::DqnCheckpoint& checkpoint, const std::string& source);

}  // namespace pendulum::dqn
