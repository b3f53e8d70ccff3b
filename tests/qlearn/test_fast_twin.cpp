// FastTwin (the speed path of the training loop) must behave exactly as sim::Environment with a
// noiseless TwinPlant: same observations, rewards and episode ends, to the last bit.
#include <catch2/catch.hpp>

#include <random>

#include "pendulum/qlearn/environments.hpp"

using namespace pendulum;

namespace {

template <sim::ModelKind Kind>
void compare(const sim::Parameters& p, const sim::TaskConfig& task, int episodes, std::uint64_t seed) {
  qlearn::FastTwin<Kind> fast(p, task);
  sim::Environment reference(task, std::make_unique<sim::TwinPlant>(p, 0.0, 99), 7);
  std::mt19937_64 rng(seed);
  std::uniform_int_distribution<int> action(0, 2);
  std::uniform_real_distribution<double> angle(-3.2, 3.2);
  long steps = 0;
  for (int e = 0; e < episodes; ++e) {
    // Alternate the task's own reset with explicit starts (the evaluation protocol's path).
    const bool explicit_start = e % 2 == 1;
    const sim::State start{0.0, 0.0, angle(rng), 0.0};
    const sim::Observation o1 = explicit_start ? fast.reset(start) : fast.reset();
    const sim::Observation o2 = explicit_start ? reference.reset(start) : reference.reset();
    REQUIRE(o1 == o2);
    // Runs of one action make long episodes and large velocities; random switches test the rest.
    int a = action(rng), hold = 0;
    for (;;) {
      if (hold-- <= 0) {
        a = action(rng);
        hold = int(rng() % 12);
      }
      const qlearn::Step f = fast.step(a);
      const sim::Transition r = reference.step(a);
      ++steps;
      INFO("episode " << e << " step " << reference.steps_in_episode());
      REQUIRE(f.observation == r.observation);
      REQUIRE(f.reward == r.reward);
      REQUIRE(f.terminated == r.terminated);
      REQUIRE(f.truncated == r.truncated);
      if (r.terminated || r.truncated) break;
    }
  }
  CHECK(steps > episodes);  // the episodes were not all one step long
}

}  // namespace

TEST_CASE("qlearn: FastTwin equals sim::Environment: basic model (Fig. 4a/b)", "[fast_twin]") {
  sim::TaskConfig task;
  compare<sim::ModelKind::basic>(sim::basic_model_parameters(), task, 3000, 1);
  sim::Parameters weak = sim::basic_model_parameters();
  weak.U = 2.4;  // long swings, many wraps of theta
  compare<sim::ModelKind::basic>(weak, task, 300, 4);
}

TEST_CASE("qlearn: FastTwin equals sim::Environment: basic integrator with friction, thetadot limit, short track",
          "[fast_twin]") {
  sim::Parameters p;  // the full model's friction values ...
  p.model = sim::ModelKind::basic;  // ... with the one-step integrator, so tanh and k_nu run
  sim::TaskConfig task;
  task.thetadot_limit = 9.0;
  task.x_max = 0.2;
  task.episode_steps = 300;
  compare<sim::ModelKind::basic>(p, task, 200, 2);
}

TEST_CASE("qlearn: FastTwin equals sim::Environment: full model", "[fast_twin]") {
  sim::Parameters p;
  p.U = 7.1;
  sim::TaskConfig task;
  task.episode_steps = 200;
  compare<sim::ModelKind::full>(p, task, 6, 3);
}

TEST_CASE("qlearn: FastTwin is chosen only where it is exact", "[fast_twin]") {
  env::EnvironmentSpec s;
  CHECK(qlearn::fast_twin_applicable(s));
  s.task.reset_mode = sim::ResetMode::random;
  CHECK_FALSE(qlearn::fast_twin_applicable(s));
  s = {};
  s.action_noise_percent = 1.0;
  CHECK_FALSE(qlearn::fast_twin_applicable(s));
  s = {};
  s.task.measurement_noise_sigma_theta = 1e-3;
  CHECK_FALSE(qlearn::fast_twin_applicable(s));
  s = {};
  s.endpoint = "tcp://127.0.0.1:5555";
  CHECK_FALSE(qlearn::fast_twin_applicable(s));
}
