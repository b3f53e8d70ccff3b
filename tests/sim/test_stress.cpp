// The stick-slip stress set (tests/data/stress/README.md): every one-step case against LSODA.
#include <catch2/catch.hpp>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "pendulum/sim/model.hpp"

namespace sim = pendulum::sim;

namespace {

struct Case {
  int group;
  double U, f_c, k_nu;
  int action;
  sim::State from, to;
};

std::vector<Case> load_stress_set() {
  const std::string path = std::string(PENDULUM_TEST_DATA) + "/stress/stick_slip.f64";
  std::ifstream in(path, std::ios::binary);
  REQUIRE(in.good());
  std::string header;
  std::getline(in, header);
  REQUIRE(header.rfind("pendulum-stress-v1 ", 0) == 0);
  const auto at = header.find("records=");
  REQUIRE(at != std::string::npos);
  const long n = std::stol(header.substr(at + 8));
  std::vector<double> raw(size_t(n) * 13);
  in.read(reinterpret_cast<char*>(raw.data()), std::streamsize(raw.size() * sizeof(double)));
  REQUIRE(in.gcount() == std::streamsize(raw.size() * sizeof(double)));
  REQUIRE(in.peek() == std::char_traits<char>::eof());
  std::vector<Case> cases;
  for (long k = 0; k < n; ++k) {
    const double* r = &raw[size_t(k) * 13];  // little-endian float64, as this machine's
    cases.push_back({int(r[0]), r[1], r[2], r[3], int(r[4]), {r[5], r[6], r[7], r[8]},
                     {r[9], r[10], r[11], r[12]}});
  }
  return cases;
}

struct Worst {
  double error = 0.0;
  long index = -1;
  int component = -1;
  long above = 0;  // cases with any component above 1e-7
};

// Largest component error of each case (angles modulo 2 pi), for the given integrator.
// `model` may change the parameters the integrator is given (a deliberately wrong model).
std::array<Worst, 3> replay(const std::vector<Case>& cases, sim::IntegratorTolerance tol, double* rhs_mean,
                            void (*model)(sim::Parameters&) = nullptr) {
  std::array<Worst, 3> worst{};
  long evaluations = 0;
  for (size_t k = 0; k < cases.size(); ++k) {
    const Case& c = cases[k];
    sim::Parameters p;
    p.U = c.U;
    p.f_c = c.f_c;
    p.k_nu = c.k_nu;
    if (model) model(p);
    const sim::Simulator simulator(p, tol);
    sim::StepStats stats;
    const sim::State n = simulator.step(c.from, c.action * c.U, 0.0, &stats);
    evaluations += stats.rhs_evaluations;
    const std::array<double, 4> e{std::fabs(n.x - c.to.x), std::fabs(n.xdot - c.to.xdot),
                                  std::fabs(std::remainder(n.theta - c.to.theta, 2 * M_PI)),
                                  std::fabs(n.thetadot - c.to.thetadot)};
    Worst& w = worst[size_t(std::clamp(c.group, 0, 2))];
    bool above = false;
    for (int i = 0; i < 4; ++i) {
      above = above || !(e[size_t(i)] <= 1e-7);
      if (!(e[size_t(i)] <= w.error)) w = {e[size_t(i)], long(k), i, w.above};
    }
    w.above += above;
  }
  if (rhs_mean) *rhs_mean = double(evaluations) / double(cases.size());
  return worst;
}

std::string describe(const std::vector<Case>& cases, const Worst& w) {
  if (w.index < 0) return "no case";
  static const char* names[] = {"x", "xdot", "theta", "thetadot"};
  const Case& c = cases[size_t(w.index)];
  std::ostringstream o;
  o.precision(6);
  o << w.error << " in " << names[w.component] << " at record " << w.index << " (U=" << c.U
    << " f_c=" << c.f_c << " k_nu=" << c.k_nu << " a=" << c.action << " from x=" << c.from.x
    << " xdot=" << c.from.xdot << " theta=" << c.from.theta << " thetadot=" << c.from.thetadot
    << "); " << w.above << " cases above 1e-7";
  return o.str();
}

}  // namespace

TEST_CASE("sim: stick-slip stress set: every component of every case within 1e-7 of LSODA") {
  const std::vector<Case> cases = load_stress_set();
  REQUIRE(cases.size() >= 24000);
  double rhs_mean = 0.0;
  const auto worst = replay(cases, sim::IntegratorTolerance{}, &rhs_mean);
  const char* groups[] = {"random stick-slip cases", "balancing at 12 V", "balancing at 5.9 V"};
  for (int g = 0; g < 3; ++g) {
    INFO(groups[g] << ": worst " << describe(cases, worst[size_t(g)]) << "; " << rhs_mean
                   << " rhs evaluations per case");
    CHECK(worst[size_t(g)].index >= 0);
    CHECK(worst[size_t(g)].error <= 1e-7);
    WARN(groups[g] << ": worst " << describe(cases, worst[size_t(g)]));
  }
}

// The previous default (RODAS4 for the held cart, dop853 through transits) passes it as well, and
// the default's Rodas5 and Verner 6(5) really run: they cost fewer right-hand sides per case
// (measured 141.5 against 162.1), which a default quietly falling back to the old path would not.
TEST_CASE("sim: stick-slip stress set: the previous default passes it too and costs more evaluations") {
  const std::vector<Case> cases = load_stress_set();
  double rhs_default = 0.0, rhs_previous = 0.0;
  replay(cases, sim::IntegratorTolerance{}, &rhs_default);
  const auto worst = replay(cases, sim::switched_rodas4_tolerance(), &rhs_previous);
  for (int g = 0; g < 3; ++g) {
    INFO("switched-rodas4, group " << g << ": worst " << describe(cases, worst[size_t(g)]));
    CHECK(worst[size_t(g)].error <= 1e-7);
  }
  INFO(rhs_default << " against " << rhs_previous << " rhs evaluations per case");
  CHECK(rhs_default < 0.95 * rhs_previous);
}

// The set must be hard: the former explicit integrator, which passes every reference file, fails
// it. If a regenerated set stopped hitting the stick-slip switch, this would say so.
TEST_CASE("sim: stick-slip stress set: the former Dormand-Prince integrator does not pass it") {
  const std::vector<Case> cases = load_stress_set();
  const auto worst = replay(cases, sim::dormand_prince_tolerance(), nullptr);
  CHECK(worst[0].error > 1e-7);
  CHECK(worst[0].above > 0);
  WARN("Dormand-Prince, random stick-slip cases: worst " << describe(cases, worst[0]));
}

// The set must also notice a slightly wrong model: the tanh 1e-4 of itself wider, or the dry
// friction 1e-6 of itself stronger, each puts cases of the random group beyond 1e-7 (measured:
// 6.2e-7 and 8.9e-7 at worst, with thousands of cases above).
TEST_CASE("sim: stick-slip stress set: a slightly wrong friction model does not pass it") {
  const std::vector<Case> cases = load_stress_set();
  const auto wider = replay(cases, sim::IntegratorTolerance{}, nullptr,
                            [](sim::Parameters& p) { p.dry_sharpness *= 1.0 - 1e-4; });
  CHECK(wider[0].error > 1e-7);
  CHECK(wider[0].above > 100);
  WARN("tanh 1e-4 wider: worst " << describe(cases, wider[0]));
  const auto stronger = replay(cases, sim::IntegratorTolerance{}, nullptr,
                               [](sim::Parameters& p) { p.f_c *= 1.0 + 1e-6; });
  CHECK(stronger[0].error > 1e-7);
  CHECK(stronger[0].above > 100);
  WARN("f_c 1e-6 stronger: worst " << describe(cases, stronger[0]));
}
