#include <catch2/catch.hpp>

#include <cmath>

#include "pendulum/qlearn/agent.hpp"

using namespace pendulum;
using namespace pendulum::qlearn;

namespace {

// Two states on a grid with one edge at -1 in every dimension: observation component -2 is
// cell 0, 0 is cell 1; only the last component (fastest index) differs, so A = 0 and B = 1.
const sim::Observation kA{-2, -2, -2, -2, -2}, kB{-2, -2, -2, -2, 0};

// A -> B with reward 1 for action 2 and 0 otherwise; B -> A with reward 0. Episodes of 10 steps
// end by truncation (bootstrapped), or after the first step if `terminal_after_first`.
struct ToyMdp {
  bool terminal_after_first = false;
  bool at_a = true;
  int steps = 0;
  sim::Observation reset() { return reset(sim::State{}); }
  sim::Observation reset(const sim::State&) {
    at_a = true;
    steps = 0;
    return kA;
  }
  Step step(int a) {
    const double r = at_a && a == 2 ? 1.0 : 0.0;
    at_a = !at_a;
    ++steps;
    const bool terminated = terminal_after_first;
    return {at_a ? kA : kB, r, terminated, !terminated && steps >= 10};
  }
};

RunConfig toy_config(std::uint64_t episodes, double gamma) {
  RunConfig c;
  c.q.bins = {1, 1, 1, 1, 1};
  c.q.limits = {1, 1, 1, 1, 1};
  c.q.gamma = gamma;
  c.q.episodes = episodes;
  c.task.episode_steps = 10;
  c.eval.every_steps = 0;
  c.eval.episodes = 1;
  return c;
}

}  // namespace

TEST_CASE("qlearn: one hand-computed Q-learning update", "[update]") {
  float q[3] = {0.2f, -0.4f, 0.0f};
  const float next[3] = {1.0f, 3.0f, 2.0f};
  // target = r + gamma * max Q(s') = 0.5 + 0.99 * 3 = 3.47; Q += 0.1 * (3.47 - (-0.4)) = 0.387
  q_update(q, next, 1, 0.5, true, 0.1, 0.99);
  CHECK(q[1] == Approx(-0.4 + 0.1 * (0.5 + 0.99 * 3.0 + 0.4)).epsilon(1e-6));
  CHECK(q[1] == Approx(-0.013).epsilon(1e-5));
  CHECK(q[0] == 0.2f);
  CHECK(q[2] == 0.0f);
  // Without bootstrap (a terminal transition when bootstrap_terminal is off): target = r.
  float t[3] = {0.0f, 0.0f, 1.0f};
  q_update(t, next, 2, 0.5, false, 0.1, 0.99);
  CHECK(t[2] == Approx(1.0 + 0.1 * (0.5 - 1.0)).epsilon(1e-6));
}

TEST_CASE("qlearn: greedy action is numpy.argmax (first maximum)", "[update]") {
  const float zeros[3] = {0, 0, 0}, a[3] = {1, 2, 2}, b[3] = {-1, -3, -0.5f}, c[3] = {5, 5, 4};
  CHECK(greedy_action(zeros) == 0);
  CHECK(greedy_action(a) == 1);
  CHECK(greedy_action(b) == 2);
  CHECK(greedy_action(c) == 0);
}

TEST_CASE("qlearn: the first update through the training loop is alpha * r", "[update]") {
  RunConfig c = toy_config(1, 0.99);
  Agent agent(c, Grid(c.q.bins, c.q.limits));
  ToyMdp env;
  env.terminal_after_first = true;
  REQUIRE(agent.train(env, env, {}));
  const auto& Q = agent.table();
  int nonzero = 0;
  for (float v : Q) nonzero += v != 0.0f;
  // Episode 0 has epsilon 1: a random action; only action 2 pays, so Q(A,2) = 0.1 or nothing.
  const bool took_2 = Q[2] != 0.0f;
  CHECK(nonzero == (took_2 ? 1 : 0));
  if (took_2) CHECK(Q[2] == float(0.1 * 1.0));
  CHECK(agent.progress().steps == 1);
  CHECK(agent.progress().episode == 1);
}

TEST_CASE("qlearn: terminal transitions bootstrap only when configured", "[update]") {
  for (bool bootstrap : {true, false}) {
    RunConfig c = toy_config(3000, 0.9);
    c.q.bootstrap_terminal = bootstrap;
    Agent agent(c, Grid(c.q.bins, c.q.limits));
    // Give B a value so that bootstrapping from it shows.
    for (int a = 0; a < 3; ++a) agent.table()[3 + a] = 2.0f;
    ToyMdp env;
    env.terminal_after_first = true;  // every episode: A -> B, terminated
    agent.train(env, env, {});
    const float qa2 = agent.table()[2];
    INFO("bootstrap_terminal = " << bootstrap);
    CHECK(qa2 == Approx(bootstrap ? 1.0 + 0.9 * 2.0 : 1.0).epsilon(1e-4));
    CHECK(agent.table()[0] == Approx(bootstrap ? 0.9 * 2.0 : 0.0).margin(1e-4));
  }
}

TEST_CASE("qlearn: Q converges to the known values of a 2-state MDP", "[update]") {
  const double gamma = 0.9;
  RunConfig c = toy_config(30000, gamma);
  Agent agent(c, Grid(c.q.bins, c.q.limits));
  ToyMdp env;
  REQUIRE(agent.train(env, env, {}));
  const double va = 1.0 / (1.0 - gamma * gamma);  // V(A) = 1 + gamma^2 V(A)
  const auto& Q = agent.table();
  CHECK(Q[2] == Approx(va).epsilon(1e-4));                  // Q(A,+U) = 1 + gamma V(B)
  CHECK(Q[0] == Approx(gamma * gamma * va).epsilon(1e-4));  // Q(A,-U) = gamma V(B)
  CHECK(Q[1] == Approx(gamma * gamma * va).epsilon(1e-4));
  for (int a = 0; a < 3; ++a) CHECK(Q[3 + a] == Approx(gamma * va).epsilon(1e-4));  // Q(B,.) = gamma V(A)
  // The greedy evaluation follows A -> B -> A ...: 5 rewards of 1 in 10 steps, normalised by 10.
  CHECK(agent.progress().last_score == Approx(0.5));
}

namespace {
RunConfig pendulum_config(std::uint64_t seed, std::uint64_t episodes) {
  RunConfig c;
  c.seed = seed;
  c.model = sim::basic_model_parameters();
  c.q.limits[0] = c.task.x_max;
  c.q.episodes = episodes;
  c.eval.every_steps = 20000;
  return c;
}
std::vector<float> train_table(const RunConfig& c) {
  Agent agent(c, Grid(c.q.bins, c.q.limits));
  FastTwin<sim::ModelKind::basic> env(c.model, c.task), eval(c.model, c.task);
  agent.train(env, eval, {});
  return agent.table();
}
}  // namespace

TEST_CASE("qlearn: the same seed gives the same table, another seed another", "[update]") {
  const auto a = train_table(pendulum_config(1, 4000));
  const auto b = train_table(pendulum_config(1, 4000));
  const auto c = train_table(pendulum_config(2, 4000));
  REQUIRE(a.size() == b.size());
  CHECK(a == b);
  CHECK(a != c);
  std::size_t nonzero = 0;
  for (float v : a) nonzero += v != 0.0f;
  CHECK(nonzero > 1000);  // it did learn something
}

TEST_CASE("qlearn: the progress line is throttled by the injected clock", "[update]") {
  RunConfig c = toy_config(5120, 0.9);  // 20 checks, one every 256 episodes
  for (double tick : {0.0, 0.05, 0.3}) {
    Agent agent(c, Grid(c.q.bins, c.q.limits));
    ToyMdp env;
    double now = 0.0;
    int calls = 0;
    std::uint64_t last_episode = 0;
    TrainHooks h;
    h.clock = [&] { return now += tick; };  // time advances only when read
    h.progress = [&](const Progress& p, double eps, double avg) {
      ++calls;
      CHECK(p.episode > last_episode);
      last_episode = p.episode;
      CHECK(eps <= 1.0);
      CHECK(avg == Approx(avg));  // a number, not NaN
    };
    REQUIRE(agent.train(env, env, h));
    INFO("tick " << tick);
    if (tick == 0.0) CHECK(calls == 0);          // a stopped clock: never
    if (tick == 0.3) CHECK(calls >= 8);          // ~1 s between lines: about every 3rd check
    CHECK(calls <= 20);
    // wall_s is the clock's, not the machine's.
    CHECK(agent.progress().wall_s == Approx(now - tick).margin(1.0));
  }
}
