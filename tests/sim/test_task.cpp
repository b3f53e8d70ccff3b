#include <catch2/catch.hpp>

#include <cmath>

#include "pendulum/sim/environment.hpp"

namespace sim = pendulum::sim;

namespace {
std::unique_ptr<sim::Environment> make_env(const sim::TaskConfig& task, double action_noise,
                                           std::uint64_t seed) {
  return std::make_unique<sim::Environment>(
      task, std::make_unique<sim::TwinPlant>(sim::Parameters{}, action_noise, seed * 7 + 1), seed);
}
}  // namespace

TEST_CASE("sim: reward is (1 - cos theta)/2 - (x/x0)^2 with x clipped to the track") {
  const sim::TaskConfig c;
  CHECK(sim::reward(c, 0.0, 1.0) == 0.0);
  CHECK(sim::reward(c, 0.0, -1.0) == 1.0);
  CHECK(sim::reward(c, 0.2, -1.0) == Approx(1.0 - 0.04 / 0.4));
  CHECK(sim::reward(c, 5.0, -1.0) == Approx(1.0 - 0.36 * 0.36 / 0.4));
  // The code's form (1 - cos - 5 x^2) / 2.
  CHECK(sim::reward(c, 0.1, 0.3) == Approx((1 - 0.3 - 5 * 0.01) / 2));
}

TEST_CASE("sim: termination: track limit with its penalty, thetadot limit, time limit") {
  sim::TaskConfig c;
  auto out = sim::evaluate(c, sim::State{0.37, 0, M_PI, 0}, 10);
  CHECK(out.terminated);
  CHECK_FALSE(out.truncated);
  CHECK(out.reward == Approx(1.0 - 0.36 * 0.36 / 0.4 - 400.0));
  out = sim::evaluate(c, sim::State{0.0, 0, 0, 50.0}, 10);
  CHECK_FALSE(out.terminated);  // the default limit is the DQN simulations' effective 100 rad/s
  CHECK(sim::evaluate(c, sim::State{0.0, 0, 0, -100.5}, 10).terminated);
  CHECK_FALSE(sim::evaluate(c, sim::State{0.0, 0, 0, 99.5}, 10).terminated);
  c.thetadot_limit = 14.0;
  CHECK(sim::evaluate(c, sim::State{0.0, 0, 0, -14.5}, 10).terminated);
  CHECK(sim::evaluate(c, sim::State{0.0, 0, 0, 0}, 799).truncated == false);
  CHECK(sim::evaluate(c, sim::State{0.0, 0, 0, 0}, 800).truncated);
}

TEST_CASE("sim: an episode runs to 800 steps or leaves the track") {
  auto env = make_env(sim::TaskConfig{}, 0.0, 1);
  env->reset();
  int steps = 0;
  sim::Transition t{};
  do {
    t = env->step(2);  // full throttle: leaves the track
    ++steps;
  } while (!t.terminated && !t.truncated);
  CHECK(t.terminated);
  CHECK(steps < 800);
  CHECK(std::fabs(t.state.x) > 0.36);

  env->reset();
  steps = 0;
  do {
    t = env->step(1);
    ++steps;
  } while (!t.terminated && !t.truncated);
  CHECK(t.truncated);
  CHECK(steps == 800);
}

TEST_CASE("sim: reset modes") {
  sim::TaskConfig c;
  sim::TaskRandom r(3);
  CHECK(r.initial_state(c) == sim::State{});
  c.reset_mode = sim::ResetMode::goal;
  CHECK(r.initial_state(c).theta == Approx(M_PI));
  c.reset_mode = sim::ResetMode::explicit_state;
  c.start_state = {0.1, 0.2, 0.3, 0.4};
  CHECK(r.initial_state(c) == c.start_state);
  c.reset_mode = sim::ResetMode::random;
  for (int i = 0; i < 100; ++i) {
    const sim::State s = r.initial_state(c);
    CHECK(std::fabs(s.x) <= c.x_max / 2);
    CHECK(std::fabs(s.theta) <= M_PI);
  }
  c.reset_mode = sim::ResetMode::random_theta_thetadot;
  const sim::State s = r.initial_state(c);
  CHECK(s.x == 0.0);
  CHECK(s.xdot == 0.0);
  CHECK(sim::parse_reset_mode("random_theta_thetaDot") == sim::ResetMode::random_theta_thetadot);
  CHECK_THROWS_WITH(sim::parse_reset_mode("upright"), Catch::Contains("upright"));
}

TEST_CASE("sim: noise is seeded: same seed same trajectory, different seeds differ") {
  sim::TaskConfig c;
  c.measurement_noise_sigma_theta = 0.0175;
  auto run = [&](std::uint64_t seed) {
    auto env = make_env(c, 10.0, seed);
    std::vector<double> trace;
    env->reset();
    for (int k = 0; k < 100; ++k) {
      const auto t = env->step(k % 3);
      trace.push_back(t.observation[0]);
      trace.push_back(t.observation[4]);
      trace.push_back(t.state.x);
    }
    return trace;
  };
  CHECK(run(5) == run(5));
  CHECK(run(5) != run(6));
}

TEST_CASE("sim: measurement noise: observation only, scaled as paper §2") {
  sim::TaskConfig c;
  c.measurement_noise_sigma_theta = 0.01;
  sim::TaskRandom r(11);
  const sim::State s{0.1, 0.0, 1.0, 0.0};
  double sum_x = 0, sum_x2 = 0, sum_td2 = 0;
  const int n = 20000;
  for (int i = 0; i < n; ++i) {
    const auto o = r.observe(c, s, 0.05);
    sum_x += o[0] - 0.1;
    sum_x2 += (o[0] - 0.1) * (o[0] - 0.1);
    sum_td2 += o[4] * o[4];
    REQUIRE(o[2] * o[2] + o[3] * o[3] == Approx(1.0));
  }
  CHECK(std::sqrt(sum_x2 / n) == Approx(6e-3 * 0.01).epsilon(0.05));
  CHECK(std::sqrt(sum_td2 / n) == Approx(0.01 / 0.05).epsilon(0.05));
  CHECK(std::fabs(sum_x / n) < 3e-6);
  c.measurement_noise_sigma_theta = 0.0;
  CHECK(r.observe(c, s, 0.05) == sim::observe_exact(s));
}

TEST_CASE("sim: invalid task settings are refused by name") {
  sim::TaskConfig c;
  c.x_max = 0;
  CHECK_THROWS_WITH(sim::validate(c), Catch::Contains("'x_max'"));
  c = {};
  c.episode_steps = 0;
  CHECK_THROWS_WITH(sim::validate(c), Catch::Contains("'episode_steps'"));
  c = {};
  c.measurement_noise_sigma_theta = -1;
  CHECK_THROWS_WITH(sim::validate(c), Catch::Contains("'measurement_noise_sigma_theta'"));
  CHECK_THROWS_WITH(sim::TwinPlant(sim::Parameters{}, -1.0, 1), Catch::Contains("action_noise_percent"));
  sim::TwinPlant plant(sim::Parameters{}, 0.0, 1);
  CHECK_THROWS(plant.step(3));
}
