// The twin backend: lockstep identity with sim::TwinPlant, the actuator delay, resets.
#include <catch2/catch.hpp>

#include <cmath>
#include <numbers>

#include "pendulum/lli/twin.hpp"

using namespace pendulum;
using namespace pendulum::lli;

namespace {
Sample reset(TwinBackend& twin, sim::State s, std::optional<std::uint64_t> seed = {}) {
  ResetRequest r;
  r.kind = ResetRequest::Kind::state;
  r.start = s;
  r.noise_seed = seed;
  ResetProgress progress;
  Sample reached;
  REQUIRE(twin.start_reset(r, progress, reached).ok());
  REQUIRE(progress == ResetProgress::done);
  return reached;
}
sim::State step(TwinBackend& twin, double v) {
  twin.write(v);
  return twin.read(Tick{}).state;
}
}  // namespace

TEST_CASE("lli: twin: write then read is one TwinPlant step, with the same action noise stream", "[twin]") {
  TwinConfig c;
  c.action_noise_percent = 10.0;
  TwinBackend twin(c);
  REQUIRE(twin.activate().ok());
  sim::TwinPlant plant(c.model, 10.0, 42);
  reset(twin, {0.0, 0.0, 0.5, 0.0}, 42);
  plant.reset({0.0, 0.0, 0.5, 0.0});
  for (int i = 0; i < 100; ++i) {
    const int a = i % 3;
    REQUIRE(step(twin, sim::action_sign(a) * 12.0) == plant.step(a).state);
  }
}

TEST_CASE("lli: twin: inactive holds 0 V and does not move", "[twin]") {
  TwinBackend twin{TwinConfig{}};
  reset(twin, {0.1, 0.2, 0.3, 0.4});
  twin.write(12.0);
  CHECK(twin.read(Tick{}).state == sim::State{0.1, 0.2, 0.3, 0.4});
  CHECK(twin.state() == BackendState::inactive);
}

TEST_CASE("lli: twin: an action delay of n periods shifts the command sequence by n", "[twin][delay]") {
  TwinConfig undelayed, delayed;
  delayed.action_delay_s = 2 * delayed.model.dt;
  TwinBackend a(undelayed), b(delayed);
  REQUIRE(a.activate().ok());
  REQUIRE(b.activate().ok());
  // Start at rest hanging: 0 V keeps it exactly there, so two zero periods first are a no-op.
  reset(a, {});
  reset(b, {});
  std::vector<double> commands;
  for (int i = 0; i < 60; ++i) commands.push_back(((i / 5) % 2 ? -1.0 : 1.0) * 12.0);
  step(a, 0.0);
  step(a, 0.0);
  std::vector<sim::State> undelayed_states;
  for (std::size_t i = 0; i < commands.size(); ++i) {
    undelayed_states.push_back(step(a, commands[i]));
    step(b, commands[i]);
    INFO("step " << i);
    // After period i, b has felt commands[0..i-2]: where a was two periods earlier.
    if (i >= 2) REQUIRE(b.plant_state() == undelayed_states[i - 2]);
  }
}

TEST_CASE("lli: twin: a fractional delay moves the cart less in the first period", "[twin][delay]") {
  double previous = INFINITY;
  for (double fraction : {0.0, 0.2, 0.6, 0.95}) {
    TwinConfig c;
    c.model.f_c = 0.0;  // no dry friction, so any push moves the cart
    c.action_delay_s = fraction * c.model.dt;
    TwinBackend twin(c);
    REQUIRE(twin.activate().ok());
    reset(twin, {});
    const double x = step(twin, 12.0).x;
    INFO("fraction " << fraction);
    CHECK(x > 0.0);
    CHECK(x < previous);
    previous = x;
  }
}

TEST_CASE("lli: twin: config is strict and validated", "[twin][config]") {
  const auto read = [](const std::string& yaml) {
    return read_twin_config(ConfigSection(YAML::Load(yaml), "twin.yaml", "twin"));
  };
  CHECK(read("model: {U: 7.1}\naction_delay_s: 0.01").model.U == 7.1);
  CHECK(read("{}").max_voltage == 12.0);
  CHECK_THROWS_WITH(read("model: {Uu: 7.1}"), Catch::Contains("twin.yaml") && Catch::Contains("'twin.model.Uu'"));
  CHECK_THROWS_WITH(read("seeed: 3"), Catch::Contains("'twin.seeed'"));
  CHECK_THROWS_WITH(read("action_noise_percent: -1"), Catch::Contains("twin.action_noise_percent"));
  CHECK_THROWS_WITH(read("model: {dt: -1}"), Catch::Contains("twin.yaml"));
  CHECK_THROWS_WITH(read("max_voltage: 5"), Catch::Contains("twin.max_voltage"));
  CHECK_THROWS_WITH(read("model: {kind: quantum}"), Catch::Contains("twin.model.kind"));
  CHECK(read("model: {kind: basic}").model.U == sim::basic_model_parameters().U);
}

TEST_CASE("lli: twin: measurement quantises positions to encoder counts, adds noise, and differentiates as the rig does",
          "[twin][measurement]") {
  TwinConfig exact;
  TwinConfig measured;
  measured.measurement = {2400.0, 4e-5, 2.6e-3};
  TwinBackend a(exact), b(measured);
  REQUIRE(a.activate().ok());
  REQUIRE(b.activate().ok());
  const sim::State start{0.0, 0.0, 0.6, 0.0};
  reset(a, start, 7);
  const Sample r = reset(b, start, 7);
  const double count = 2.0 * std::numbers::pi / 2400.0;
  CHECK(std::fabs(r.state.theta / count - std::round(r.state.theta / count)) < 1e-9);
  double sum2 = 0.0, prev_x = r.state.x, prev_theta = r.state.theta;
  const int n = 400;
  for (int i = 0; i < n; ++i) {
    const double v = (i / 20) % 2 ? -6.0 : 6.0;
    const sim::State e = step(a, v);
    const sim::State m = step(b, v);
    // The plant itself is the same (the measurement has its own random stream).
    REQUIRE(b.plant_state() == a.plant_state());
    REQUIRE(std::fabs(m.theta / count - std::round(m.theta / count)) < 1e-9);
    REQUIRE(std::fabs(m.x / 4e-5 - std::round(m.x / 4e-5)) < 1e-6);
    REQUIRE(m.xdot == Approx((m.x - prev_x) / 0.05).margin(1e-12));
    REQUIRE(m.thetadot == Approx(sim::wrap_angle(m.theta - prev_theta) / 0.05).margin(1e-9));
    prev_x = m.x;
    prev_theta = m.theta;
    sum2 += std::pow(sim::wrap_angle(m.theta - e.theta), 2);
    REQUIRE(std::fabs(m.x - e.x) < 6 * 6e-3 * 2.6e-3 + 4e-5);
  }
  // noise (2.6 mrad) and quantisation (count / sqrt(12) = 0.76 mrad) add up to about 2.7 mrad
  const double rms = std::sqrt(sum2 / n);
  CHECK(rms > 2.3e-3);
  CHECK(rms < 3.1e-3);
}

TEST_CASE("lli: twin: measurement settings are read and checked", "[twin][config]") {
  const auto read = [](const std::string& yaml) {
    return read_twin_config(ConfigSection(YAML::Load(yaml), "twin.yaml", "twin"));
  };
  CHECK_FALSE(read("{}").measurement.enabled());
  const TwinConfig c = read("measurement: {pendulum_counts_per_rev: 2400, metres_per_count: 4.0e-5, sigma_theta: 0.0026}");
  CHECK(c.measurement.pendulum_counts_per_rev == 2400.0);
  CHECK(c.measurement.metres_per_count == 4.0e-5);
  CHECK(c.measurement.sigma_theta == 0.0026);
  CHECK(c.measurement.enabled());
  CHECK_THROWS_WITH(read("measurement: {sigma_theta: -1}"), Catch::Contains("'twin.measurement.sigma_theta'"));
  CHECK_THROWS_WITH(read("measurement: {counts: 2400}"), Catch::Contains("'twin.measurement.counts'"));
}
