#include <catch2/catch.hpp>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <sstream>
#include <string>

#include "pendulum/sim/model.hpp"
#include "pendulum/sim/trajectory_csv.hpp"

namespace sim = pendulum::sim;

namespace {

sim::Trajectory load(const std::string& name) {
  const std::string path = std::string(PENDULUM_TEST_DATA) + "/reference/sim/" + name;
  std::ifstream in(path);
  REQUIRE(in.good());
  return sim::read_trajectory_csv(in, path);
}

sim::Parameters frictionless() {
  sim::Parameters p;
  p.inv_tau = p.f_c = p.f_d = p.k_nu = 0.0;
  return p;
}

// Period from upward zero crossings of theta (linear interpolation), over the whole run.
double measured_period(const sim::Parameters& p, double theta0, int steps) {
  const sim::Simulator s(p);
  sim::State x{0, 0, theta0, 0};
  double first = -1, last = -1;
  int crossings = 0;
  for (int k = 0; k < steps; ++k) {
    const sim::State n = s.step(x, 0.0);
    if (x.theta < 0 && n.theta >= 0) {
      const double t = (k + (-x.theta) / (n.theta - x.theta)) * p.dt;
      if (first < 0) first = t;
      last = t;
      ++crossings;
    }
    x = n;
  }
  REQUIRE(crossings >= 3);
  return (last - first) / (crossings - 1);
}

}  // namespace

TEST_CASE("sim: one step from every reference row matches the authors' LSODA solution to 1e-7") {
  for (const char* name : {"free_swing_10deg.csv", "frictionless_random.csv", "near_upright_zero.csv",
                           "random_hold4_12V.csv", "random_hold8_4.7V.csv"}) {
    const sim::Trajectory ref = load(name);
    const sim::Simulator simulator(ref.parameters);
    double worst = 0.0;
    for (size_t k = 1; k < ref.states.size(); ++k) {
      const sim::State n = simulator.step(ref.states[k - 1], ref.actions[k] * ref.parameters.U);
      const sim::State& r = ref.states[k];
      worst = std::max({worst, std::fabs(n.x - r.x), std::fabs(n.xdot - r.xdot),
                        std::fabs(std::remainder(n.theta - r.theta, 2 * M_PI)),
                        std::fabs(n.thetadot - r.thetadot)});
    }
    INFO(name << ": max one-step error " << worst);
    CHECK(worst < 1e-7);
  }
}

TEST_CASE("sim: small-angle oscillation has the pendulum's period") {
  SECTION("cart held by its friction, pendulum friction off: 2 pi / omega") {
    sim::Parameters p;
    p.k_nu = 0.0;
    const double T = measured_period(p, 0.05, 800);
    CHECK(T == Approx(2 * M_PI / p.omega).epsilon(0.005));
  }
  SECTION("all friction off, the cart free: 2 pi / (omega sqrt((M + m) / M))") {
    const sim::Parameters p = frictionless();
    const double T = measured_period(p, 0.05, 800);
    CHECK(T == Approx(2 * M_PI / (p.omega * std::sqrt((p.M_cart + p.m_pole) / p.M_cart))).epsilon(0.005));
  }
}

TEST_CASE("sim: energy: conserved without friction and action, dissipated with friction") {
  const sim::State start{0, 0, 2.0, 0};
  {
    const sim::Parameters p = frictionless();
    const sim::Simulator s(p);
    sim::State x = start;
    const double e0 = sim::energy(p, x);
    double drift = 0;
    for (int k = 0; k < 800; ++k) {
      x = s.step(x, 0.0);
      drift = std::max(drift, std::fabs(sim::energy(p, x) - e0));
    }
    CHECK(drift / e0 < 1e-6);
  }
  {
    const sim::Parameters p;
    const sim::Simulator s(p);
    sim::State x = start;
    double e = sim::energy(p, x);
    const double e0 = e;
    for (int k = 0; k < 800; ++k) {
      x = s.step(x, 0.0);
      const double en = sim::energy(p, x);
      CHECK(en <= e + 1e-9);  // never gains energy
      e = en;
    }
    CHECK(e < 0.5 * e0);
  }
}

TEST_CASE("sim: dry friction holds a cart at rest when a = 0") {
  const sim::Simulator s(sim::Parameters{});
  SECTION("everything at rest stays exactly at rest") {
    sim::State x{0.1, 0, 0, 0};
    for (int k = 0; k < 200; ++k) x = s.step(x, 0.0);
    CHECK(x == sim::State{0.1, 0, 0, 0});
  }
  SECTION("a swinging pendulum does not drag the cart") {
    sim::State x{0, 0, 0.3, 0};
    double max_x = 0;
    for (int k = 0; k < 400; ++k) {
      x = s.step(x, 0.0);
      max_x = std::max(max_x, std::fabs(x.x));
    }
    CHECK(max_x < 1e-4);
  }
}

TEST_CASE("sim: full throttle accelerates the cart toward k_U U with relaxation tau") {
  const sim::Parameters p;
  const sim::Simulator s(p);
  sim::State x{};
  for (int k = 0; k < 10; ++k) x = s.step(x, p.U);  // 0.5 s = 10 tau
  // Terminal speed where the motor balances relaxation, dry friction and the asymmetry.
  const double v = (p.kU_over_tau * p.U - p.f_c - p.f_d) / p.inv_tau;
  CHECK(x.xdot == Approx(v).epsilon(0.05));
}

TEST_CASE("sim: basic model: one semi-implicit Euler step as the authors wrote it") {
  const sim::Parameters p = sim::basic_model_parameters();
  REQUIRE(p.U == 8.47);
  const sim::State s0{0.1, 0.2, 1.0, -0.5};
  const double F = p.M_cart * p.kU_over_tau * p.U;  // a = +1, no friction
  const double sn = std::sin(1.0), cs = std::cos(1.0), l = p.length();
  const double xdd = (F + p.m_pole * l * 0.25 * sn + p.m_pole * p.g * sn * cs) / (p.M_cart + p.m_pole * sn * sn);
  const double tdd = -p.omega * p.omega * sn - xdd / l * cs;
  const double xdot = 0.2 + p.dt * xdd, x = 0.1 + p.dt * xdot;
  const double thetadot = -0.5 + p.dt * tdd, theta = 1.0 + p.dt * thetadot;
  const sim::State n = sim::Simulator(p).step(s0, p.U);
  CHECK(n.x == Approx(x).margin(1e-15));
  CHECK(n.xdot == Approx(xdot).margin(1e-15));
  CHECK(n.theta == Approx(theta).margin(1e-15));
  CHECK(n.thetadot == Approx(thetadot).margin(1e-15));
}

TEST_CASE("sim: theta is wrapped into -pi exclusive to pi inclusive") {
  CHECK(sim::wrap_angle(M_PI) == M_PI);
  CHECK(sim::wrap_angle(-M_PI) == Approx(M_PI));
  CHECK(sim::wrap_angle(3 * M_PI / 2) == Approx(-M_PI / 2));
  CHECK(sim::wrap_angle(-7.0) == Approx(-7.0 + 2 * M_PI));
  CHECK(sim::wrap_angle(0.25) == 0.25);
}

TEST_CASE("sim: wrapping is exact for any finite angle, however large") {
  for (double theta : {1e300, -1e300, 1e17, -3.5e15, 123456789.25, 7.0e22}) {
    const double w = sim::wrap_angle(theta);
    INFO(theta << " -> " << w);
    CHECK(w > -M_PI);
    CHECK(w <= M_PI);
    // The exact remainder modulo the double 2 pi: fmod is exact too, and differs by a whole period.
    const double f = std::fmod(theta, 2 * M_PI);
    CHECK((w == f || w == f - 2 * M_PI || w == f + 2 * M_PI));
  }
  CHECK(sim::wrap_angle(1e300) == sim::wrap_angle(1e300 + 0.0));
}

TEST_CASE("sim: sin_cos is within 2 ulp of std::sin and std::cos at every angle") {
  // Dense over the angles the model sees (a few turns, quadrant edges included), then beyond.
  double worst = 0.0;
  for (long i = -2000000; i <= 2000000; ++i) {
    const double theta = i * 1e-5 * M_PI;  // +-20 pi, every multiple of pi/2 among them
    const sim::SinCos t = sim::sin_cos(theta);
    worst = std::max({worst, std::fabs(t.sin - std::sin(theta)), std::fabs(t.cos - std::cos(theta))});
  }
  INFO("largest difference " << worst);
  CHECK(worst <= 4.5e-16);
  for (double theta : {64.0, -100.0, 1e6, 1e300, -0.0, 5e-324}) {
    const sim::SinCos t = sim::sin_cos(theta);
    CHECK(std::fabs(t.sin - std::sin(theta)) <= 4.5e-16);
    CHECK(std::fabs(t.cos - std::cos(theta)) <= 4.5e-16);
  }
  CHECK(std::isnan(sim::sin_cos(std::nan("")).sin));
}

TEST_CASE("sim: integrator names round-trip and an unknown one is refused") {
  for (auto m : {sim::Integrator::switched, sim::Integrator::switched_rodas4, sim::Integrator::switched_dopri5,
                 sim::Integrator::dormand_prince})
    CHECK(sim::parse_integrator(sim::to_string(m)) == m);
  CHECK_THROWS_WITH(sim::parse_integrator("rk4"), Catch::Contains("switched-dopri5"));
}

TEST_CASE("sim: every invalid parameter is refused with an error naming it") {
  for (const auto& name : sim::parameter_names()) {
    sim::Parameters p;
    sim::set_parameter(p, name, std::nan(""));
    INFO(name);
    CHECK_THROWS_WITH(sim::validate(p), Catch::Contains("'" + name + "'"));
  }
  for (const char* name : {"dt", "M_cart", "m_pole", "g", "omega"}) {
    sim::Parameters p;
    sim::set_parameter(p, name, 0.0);
    INFO(name);
    CHECK_THROWS_WITH(sim::validate(p), Catch::Contains(std::string("'") + name + "'") && Catch::Contains("> 0"));
    sim::set_parameter(p, name, -1.0);
    CHECK_THROWS_WITH(sim::Simulator(p), Catch::Contains(std::string("'") + name + "'"));
  }
  sim::Parameters p;
  p.f_c = -0.1;
  CHECK_THROWS_WITH(sim::validate(p), Catch::Contains("'f_c'"));
  CHECK_THROWS_WITH(sim::set_parameter(p, "mass", 1.0), Catch::Contains("'mass'"));
  CHECK_THROWS(sim::Simulator(sim::Parameters{}).step(sim::State{0, std::nan(""), 0, 0}, 0.0));
}

TEST_CASE("sim: trajectory files: round trip and clear errors") {
  const sim::Trajectory ref = load("random_hold8_4.7V.csv");
  CHECK(ref.parameters.U == 4.7);
  CHECK(ref.states.size() == 401);
  std::stringstream buf;
  sim::write_trajectory_csv(buf, ref);
  const sim::Trajectory back = sim::read_trajectory_csv(buf, "roundtrip");
  CHECK(back.states == ref.states);
  CHECK(back.actions == ref.actions);
  CHECK(back.parameters.U == ref.parameters.U);

  std::istringstream bad("# dt=0.05\nstep,action,x,xdot,theta,thetadot\n0,0,0,0,zero,0\n");
  CHECK_THROWS_WITH(sim::read_trajectory_csv(bad, "bad.csv"), Catch::Contains("bad.csv:3") && Catch::Contains("zero"));
}
