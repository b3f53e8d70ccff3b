#pragma once
// The environments the Q-learning loop runs in, behind one small duck-typed interface
// (reset(), reset(start), step(action) -> Step) so that the loop is one template:
//   FastTwin<kind>  the in-process twin specialised for speed (the Fig. 4 study needs 1e10 steps);
//   GenericEnv      any sim::Environment from env::make_environment: the daemon over ZeroMQ, or a
//                   twin with noise, an action delay or random resets;
//   EpisodeTwins    a fresh in-process twin per episode: drawn plants for training
//                   (model.randomize), the configured plant for evaluations.
// FastTwin has the semantics of sim::Environment(TaskConfig, TwinPlant without action noise):
// tests/qlearn/test_fast_twin.cpp checks that step for step, bit for bit. It exists for speed: it
// hands the observation's cosine to sim::reward, where sim::evaluate would take its own, keeps
// sim::sin_cos of the angle for the next step, and calls sim's frictionless basic step inline;
// `pendulum-qlearn bench` measures the loop.
#include <cmath>
#include <memory>
#include <stdexcept>

#include "pendulum/env/make_environment.hpp"
#include "pendulum/sim/environment.hpp"
#include "pendulum/sim/model.hpp"
#include "pendulum/sim/task.hpp"

namespace pendulum::qlearn {

struct Step {
  sim::Observation observation;
  double reward;
  bool terminated;
  bool truncated;
};

// FastTwin covers the deterministic cases: no action noise, no measurement noise, no delay, no
// randomisation and a reset that draws nothing. Everything else goes through GenericEnv.
inline bool fast_twin_applicable(const env::EnvironmentSpec& spec) {
  const auto m = spec.task.reset_mode;
  return spec.in_process() && spec.action_noise_percent == 0.0 && spec.action_delay_s == 0.0 &&
         !spec.randomize.enabled() &&
         spec.task.measurement_noise_sigma_theta == 0.0 &&
         (m == sim::ResetMode::experimental || m == sim::ResetMode::goal ||
          m == sim::ResetMode::explicit_state);
}

template <sim::ModelKind Kind>
class FastTwin {
 public:
  FastTwin(const sim::Parameters& p, const sim::TaskConfig& task)
      : p_(p), task_(task), sim_(p), random_(0), basic_(p),
        frictionless_(p.f_c == 0.0 && p.inv_tau == 0.0 && p.f_d == 0.0 && p.k_nu == 0.0) {
    for (int a = 0; a < sim::kActionCount; ++a) {
      const double v = sim::action_sign(a) * p.U;
      force_by_action_[a] = v != 0.0 ? p.M_cart * (-p.f_d + p.kU_over_tau * v) : 0.0;
    }
    if (p.model != Kind) throw std::invalid_argument("FastTwin: model kind mismatch");
    sim::validate(task_);
  }

  sim::Observation reset() { return reset(random_.initial_state(task_)); }  // draws nothing here

  sim::Observation reset(const sim::State& start) {
    steps_ = 0;
    s_ = start;
    s_.theta = sim::wrap_angle(s_.theta);
    t_ = sim::sin_cos(s_.theta);
    return {s_.x, s_.xdot, std::cos(s_.theta), std::sin(s_.theta), s_.thetadot};
  }

  Step step(int action) {
    if (Kind == sim::ModelKind::basic && frictionless_) {
      frictionless_basic_step(action);
    } else {
      s_ = sim_.step(s_, sim::action_sign(action) * p_.U);  // sim's own integrator: exact by construction
    }
    // The next step's accelerations use this same angle (sim's sin_cos); the observation and the
    // reward take std::sin/std::cos as sim::Environment does (and any client recomputing them).
    // The full model's integrator takes its own, so there it would be wasted (0.2 % of a step).
    if constexpr (Kind == sim::ModelKind::basic) t_ = sim::sin_cos(s_.theta);
    const double cs = std::cos(s_.theta), sn = std::sin(s_.theta);
    ++steps_;
    // sim::evaluate, with the cosine we already have.
    const bool off_track = std::fabs(s_.x) > task_.x_max;
    const bool spinning = std::fabs(s_.thetadot) > task_.thetadot_limit;
    double r = sim::reward(task_, s_.x, cs);
    if (off_track) r += task_.out_of_track_penalty;
    const bool terminated = off_track || spinning;
    return {{s_.x, s_.xdot, cs, sn, s_.thetadot},
            r,
            terminated,
            !terminated && steps_ >= task_.episode_steps};
  }

  const sim::State& state() const { return s_; }
  const sim::TaskConfig& task() const { return task_; }

 private:
  // sim::Simulator::step_basic for the idealised model of Fig. 4a/b (no friction at all): sim's own
  // sim::BasicModelStep with the cached sin/cos, so the results are sim's to the last bit
  // (tests/qlearn checks ==; with friction, sim is called itself).
  void frictionless_basic_step(int action) {
    // Without friction the force depends on the action only: sim's M (kU/tau U a), computed once.
    // (Only the sign of a zero force can differ from sim, and no result depends on it.)
    s_ = basic_(s_, t_, force_by_action_[action]);
    constexpr double kPi = 3.14159265358979323846;
    if (!(s_.theta > -kPi && s_.theta <= kPi)) s_.theta = sim::wrap_angle(s_.theta);
  }

  sim::Parameters p_;
  sim::TaskConfig task_;
  sim::Simulator sim_;
  sim::TaskRandom random_;
  sim::BasicModelStep basic_;
  bool frictionless_;
  double force_by_action_[sim::kActionCount]{};
  sim::State s_{};
  sim::SinCos t_{0.0, 1.0};  // sim::sin_cos(s_.theta), for the basic model only
  int steps_ = 0;
};

// Adapter for any sim::Environment (remote daemon, noisy twin).
class GenericEnv {
 public:
  explicit GenericEnv(std::unique_ptr<env::Environment> env) : env_(std::move(env)) {}
  sim::Observation reset() { return env_->reset(); }
  sim::Observation reset(const sim::State& start) { return env_->reset(start); }
  Step step(int action) {
    const sim::Transition t = env_->step(action);
    return {t.observation, t.reward, t.terminated, t.truncated};
  }
  const sim::TaskConfig& task() const { return env_->task(); }
  env::Environment& environment() { return *env_; }

 protected:
  void replace(std::unique_ptr<env::Environment> env) { env_ = std::move(env); }

 private:
  std::unique_ptr<env::Environment> env_;
};

// Domain randomisation: training episode k runs on env::draw_plant(spec, k), a twin seeded from
// (seed, k); every evaluation on the configured plant with the same noise stream. Nothing here
// depends on earlier episodes, so a resumed run is the uninterrupted one (Agent::train calls
// begin_episode / begin_evaluation).
class EpisodeTwins : public GenericEnv {
 public:
  explicit EpisodeTwins(const env::EnvironmentSpec& spec) : GenericEnv(evaluation_twin(spec)), spec_(spec) {}
  void begin_episode(std::uint64_t episode) {
    env::EnvironmentSpec s = env::draw_plant(spec_, episode);
    s.seed = env::derive_seed(spec_.seed, env::kTrainingRole, episode);
    replace(env::make_environment(s));
  }
  void begin_evaluation() { replace(evaluation_twin(spec_)); }
  // environment(): the plant of the last begin_*.

 private:
  static std::unique_ptr<env::Environment> evaluation_twin(env::EnvironmentSpec spec) {
    if (!spec.in_process()) throw std::invalid_argument("EpisodeTwins: the in-process twin only");
    spec.seed = env::derive_seed(spec.seed, env::kEvaluationRole, 0);
    return env::make_environment(spec);
  }
  env::EnvironmentSpec spec_;
};

// Any of the above with each step's exact state and applied voltage, which the training loop's
// Step leaves out: for `eval --trajectory` (experiment::EvalHooks::trajectory).
template <class Env>
class TracedEnv {
 public:
  TracedEnv(Env& env, double U) : env_(env), U_(U) {}
  struct TracedStep : Step {
    sim::State state;
    double applied_voltage;
  };
  sim::Observation reset(const sim::State& start) { return env_.reset(start); }
  TracedStep step(int action) {
    if constexpr (requires { env_.state(); }) {  // FastTwin: no noise, the voltage is a * U
      const Step s = env_.step(action);
      return {s, env_.state(), sim::action_sign(action) * U_};
    } else {
      const sim::Transition t = env_.environment().step(action);
      return {{t.observation, t.reward, t.terminated, t.truncated}, t.state, t.applied_voltage};
    }
  }
  void begin_evaluation() {
    if constexpr (requires { env_.begin_evaluation(); }) env_.begin_evaluation();
  }

 private:
  Env& env_;
  double U_;
};

}  // namespace pendulum::qlearn
