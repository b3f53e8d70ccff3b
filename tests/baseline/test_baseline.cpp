// The model-based baseline: its linearisation, its LQR, and that it balances and swings up on the
// twin through the same environment and protocol as the RL agents.
#include <catch2/catch.hpp>

#include <Eigen/Eigenvalues>
#include <cmath>
#include <numbers>

#include "pendulum/baseline/controller.hpp"
#include "pendulum/baseline/run.hpp"
#include "pendulum/env/make_environment.hpp"

using namespace pendulum;

namespace {

baseline::Settings tuned() {  // config/baseline.yaml, the settings the README's numbers use
  return baseline::read_run_config(std::string(PENDULUM_SOURCE_ROOT) + "/config/baseline.yaml", {})
      .settings;
}

std::unique_ptr<env::Environment> twin(const sim::Parameters& p) {
  env::EnvironmentSpec spec;
  spec.parameters = p;
  spec.seed = 7;
  return env::make_environment(spec);
}

}  // namespace

TEST_CASE("baseline: the upright linearisation matches the analytic Jacobian", "[baseline]") {
  const sim::Parameters p;
  const auto lin = baseline::linearise_upright(p);
  const double l = p.length();
  // About theta = pi: xddot = -xdot/tau + (kU/tau) V + (m g / M) e_theta, and
  // thetaddot = omega^2 e_theta + xddot / l - k_nu thetadot.
  const double c = p.m_pole * p.g / p.M_cart;
  CHECK(lin.A(0, 1) == Approx(1.0));
  CHECK(lin.A(1, 1) == Approx(-p.inv_tau).epsilon(1e-6));
  CHECK(lin.A(1, 2) == Approx(c).epsilon(1e-6));
  CHECK(lin.A(3, 2) == Approx(p.omega * p.omega + c / l).epsilon(1e-6));
  CHECK(lin.A(3, 1) == Approx(-p.inv_tau / l).epsilon(1e-6));
  CHECK(lin.A(3, 3) == Approx(-p.k_nu).epsilon(1e-5));
  CHECK(lin.B(1) == Approx(p.kU_over_tau).epsilon(1e-6));
  CHECK(lin.B(3) == Approx(p.kU_over_tau / l).epsilon(1e-6));
  CHECK(std::fabs(lin.B(0)) < 1e-9);
  // Upright is unstable open loop: one eigenvalue with a positive real part.
  const Eigen::Vector4cd ev = lin.A.eigenvalues();
  CHECK(ev.real().maxCoeff() > 1.0);
}

TEST_CASE("baseline: the discrete LQR solves the Riccati equation and stabilises the linear model", "[baseline]") {
  const sim::Parameters p;
  const auto m = baseline::discretise(baseline::linearise_upright(p), p.dt);
  // The zero-order hold of an unstable pole stays outside the unit circle.
  CHECK(m.A.eigenvalues().cwiseAbs().maxCoeff() > 1.0);
  const auto s = tuned();
  const auto lqr = baseline::solve_discrete_lqr(m, s.q.asDiagonal().toDenseMatrix(), s.r);
  CHECK(lqr.riccati_residual < 1e-6 * lqr.P.cwiseAbs().maxCoeff());
  CHECK(lqr.spectral_radius < 1.0);
  CHECK(lqr.P.eigenvalues().real().minCoeff() > 0.0);
  // Different weights give different gains: they are computed, not stored.
  const auto other = baseline::solve_discrete_lqr(m, baseline::Matrix4::Identity(), 1.0);
  CHECK((other.K - lqr.K).norm() > 1e-3 * lqr.K.norm());
  CHECK_THROWS(baseline::solve_discrete_lqr(m, baseline::Matrix4::Identity(), 0.0));
}

TEST_CASE("baseline: the baseline balances from theta = pi - 0.1 on the twin", "[baseline]") {
  const sim::Parameters p;  // 12 V, full friction model
  baseline::Controller c(p, tuned());
  auto env = twin(p);
  sim::Observation obs = env->reset(sim::State{0.0, 0.0, std::numbers::pi - 0.1, 0.0});
  double worst = 0, ret = 0;
  int steps = 0;
  for (; steps < 800; ++steps) {
    const int a = c.act(obs);
    REQUIRE(c.mode() == baseline::Mode::balance);
    const auto tr = env->step(a);
    ret += tr.reward;
    worst = std::max(worst, std::fabs(sim::wrap_angle(tr.state.theta - std::numbers::pi)));
    obs = tr.observation;
    if (tr.terminated) break;
  }
  CHECK(steps == 800);
  CHECK(worst < 0.3);
  CHECK(ret / 800 > 0.9);
}

TEST_CASE("baseline: the baseline swings up from rest at 12 V and stays up", "[baseline]") {
  const sim::Parameters p;
  baseline::Controller c(p, tuned());
  auto env = twin(p);
  baseline::EvalProtocol protocol;
  protocol.theta0_first_deg = protocol.theta0_last_deg = 0.0;
  protocol.episodes = 1;
  std::vector<experiment::TrajectoryRow> rows;
  const auto r = baseline::evaluate(c, *env, protocol, &rows);
  REQUIRE(r.episodes.size() == 1);
  CHECK(r.episodes[0].length == 800);
  CHECK(r.balance_steps[0] > 500);
  // Upright (within 0.3 rad) and on the track for the whole last 10 s.
  REQUIRE(rows.size() == 801);  // the start state, then one row per step
  CHECK(rows[0].step == 0);
  CHECK(rows[0].action == -1);
  CHECK(rows[800].step == 800);
  for (size_t i = 600; i < rows.size(); ++i) {
    CHECK(std::fabs(sim::wrap_angle(rows[i].state.theta - std::numbers::pi)) < 0.3);
    CHECK(std::fabs(rows[i].state.x) < 0.36);
  }
  CHECK(r.score > 0.7);
}

TEST_CASE("baseline: at 2.4 V the same controller cannot swing up in one episode's time", "[baseline]") {
  // The paper's threshold: with 2.4 V the cart's speed (0.12 m/s) limits the energy pumped per
  // swing. This guards the scoring path: a failed swing-up must score near 0, not near 1.
  sim::Parameters p;
  p.U = 2.4;
  baseline::Controller c(p, tuned());
  auto env = twin(p);
  const auto r = baseline::evaluate(c, *env, baseline::EvalProtocol{});
  REQUIRE(r.episodes.size() == 10);
  CHECK(r.score < 0.3);
}

TEST_CASE("baseline: the baseline config is read strictly", "[baseline]") {
  const std::string file = std::string(PENDULUM_SOURCE_ROOT) + "/config/baseline.yaml";
  CHECK_THROWS_WITH(baseline::read_run_config(file, {"baseline.swing_gian=3"}),
                    Catch::Contains("baseline.swing_gian"));
  CHECK_THROWS_WITH(baseline::read_run_config(file, {"baseline.q=[1,2,3]"}),
                    Catch::Contains("baseline.q"));
  CHECK_THROWS_WITH(baseline::read_run_config(file, {"baseline.r=0"}), Catch::Contains("baseline.r"));
  CHECK_THROWS_WITH(baseline::read_run_config(file, {"eval.episodes=0"}),
                    Catch::Contains("eval.episodes"));
  const auto c = baseline::read_run_config(file, {"model.U=7.1", "eval.episodes=3"});
  CHECK(c.env.parameters.U == 7.1);
  CHECK(c.eval.theta0_rad().size() == 3);
  CHECK(c.eval.theta0_rad().front() == Approx(10.0 * std::numbers::pi / 180));
  CHECK(c.eval.theta0_rad().back() == Approx(-10.0 * std::numbers::pi / 180));
}
