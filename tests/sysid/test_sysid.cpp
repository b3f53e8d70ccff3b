// pendulum-sysid without a daemon: the recording format, the checks of bad recordings, the swing's
// first guess, and the fit on recordings simulated here (exact, so the fit must be exact too).
#include <catch2/catch.hpp>

#include <yaml-cpp/yaml.h>

#include <cmath>
#include <filesystem>

#include "pendulum/base/config.hpp"
#include "pendulum/base/model_config.hpp"
#include "pendulum/sysid/fit.hpp"
#include "pendulum/sysid/recording.hpp"
#include "pendulum/v1/lli.pb.h"

using namespace pendulum;
using namespace pendulum::sysid;

namespace {
// A lockstep recording of `p` from `start`, one row per period: row k > 0 holds the state after
// period k and the voltage held during it (the daemon's lockstep convention).
void append(Recording& r, const sim::Parameters& p, sim::State s, const std::vector<double>& volts, int segment) {
  const sim::Simulator simulator(p);
  std::uint64_t seq = r.samples.empty() ? 0 : r.samples.back().sequence;
  r.samples.push_back({segment, seq, 0, 0, s, 0.0, {}});
  for (double v : volts) {
    s = simulator.step(s, v);
    r.samples.push_back({segment, ++seq, 0, 0, s, v, {}});
  }
}

Recording swing(const sim::Parameters& p, double theta0, int periods) {
  Recording r;
  r.experiment = "swing";
  r.file = "swing.csv";
  append(r, p, {0.0, 0.0, theta0, 0.0}, std::vector<double>(std::size_t(periods), 0.0), 0);
  return r;
}

std::vector<double> pattern(double U, int n) {
  std::vector<double> v;
  for (auto [volts, count] : {std::pair{U, n}, {-U, 2 * n}, {U, n}, {0.0, 20}})
    v.insert(v.end(), std::size_t(count), volts);
  return v;
}

Recording cart_steps(const sim::Parameters& p, const std::vector<double>& voltages) {
  Recording r;
  r.experiment = "cart_steps";
  r.file = "cart_steps.csv";
  int segment = 0;
  for (double U : voltages) append(r, p, {}, pattern(U, 10), segment++);
  return r;
}

sim::Parameters perturbed() {
  sim::Parameters p;
  p.omega *= 1.1;
  p.k_nu *= 0.8;
  p.inv_tau *= 1.2;
  p.kU_over_tau *= 0.85;
  p.f_c *= 1.25;
  p.f_d *= 0.75;
  return p;
}
}  // namespace

TEST_CASE("sysid: a recording read back has every field, the twin's model and the gaps", "[sysid][recording]") {
  const auto dir = std::filesystem::temp_directory_path() / "pendulum-sysid-test-recording";
  std::filesystem::remove_all(dir);
  v1::Info info;
  info.set_backend(v1::BACKEND_KIND_TWIN);
  info.set_mode(v1::MODE_REAL_TIME);
  info.set_dt(0.05);
  info.set_max_voltage(12.0);
  info.set_soft_limit(0.27);
  auto* model = info.mutable_model();
  model->set_kind("full");
  for (const auto& name : sim::parameter_names())  // ModelParameters' fields are the sim's names
    model->GetReflection()->SetDouble(model, model->GetDescriptor()->FindFieldByName(name),
                                      sim::get_parameter(perturbed(), name));
  model->set_action_delay_s(0.01);
  {
    RecordingWriter w(dir / "r.csv", "cart_steps", info, {{"distance", "0.1"}});
    v1::Observation o;
    o.set_sequence(10);
    o.set_timestamp_ns(123456789012345ULL);
    o.mutable_state()->set_x(0.1);
    o.mutable_state()->set_xdot(-0.2);
    o.mutable_state()->set_theta(3.0);
    o.mutable_state()->set_thetadot(1.0 / 3.0);
    o.set_applied_voltage(-7.25);
    w.write(o, 0);
    o.set_sequence(13);  // two periods missing
    o.mutable_flags()->set_watchdog_fired(true);
    o.mutable_flags()->set_clipped_command(true);
    w.write(o, 0);
    o.set_sequence(13);  // a new segment repeats the period: not a gap
    o.clear_flags();
    w.write(o, 1);
  }
  const Recording r = read_recording(dir / "r.csv");
  CHECK(r.experiment == "cart_steps");
  CHECK(r.backend == "twin");
  CHECK_FALSE(r.lockstep);
  CHECK(r.soft_limit == 0.27);
  CHECK(r.action_delay_s == 0.01);
  REQUIRE(r.model);
  for (const auto& name : sim::parameter_names())
    CHECK(sim::get_parameter(*r.model, name) == sim::get_parameter(perturbed(), name));
  CHECK(r.notes.at("distance") == "0.1");
  REQUIRE(r.samples.size() == 3);
  CHECK(r.samples[0].timestamp_ns == 123456789012345ULL);
  CHECK(r.samples[0].state == sim::State{0.1, -0.2, 3.0, 1.0 / 3.0});
  CHECK(r.samples[0].applied_voltage == -7.25);
  CHECK(r.samples[0].gap == 0);
  CHECK(r.samples[1].gap == 2);
  CHECK(r.samples[1].flags.watchdog_fired);
  CHECK(r.samples[1].flags.clipped_command);
  CHECK_FALSE(r.samples[1].flags.limit_reached);
  CHECK(r.samples[2].segment == 1);
  CHECK(r.samples[2].gap == 0);
  std::filesystem::remove_all(dir);
}

TEST_CASE("sysid: a row's voltage is the next row's in lockstep and its own in real time", "[sysid][recording]") {
  Recording r;
  r.samples = {{0, 0, 0, 0, {}, 0.0, {}}, {0, 1, 0, 0, {}, 3.0, {}}, {0, 2, 0, 0, {}, -3.0, {}},
               {1, 2, 0, 0, {}, 0.0, {}}, {1, 3, 0, 0, {}, 6.0, {}}};
  r.lockstep = true;
  CHECK(voltage_after_rows(r) == std::vector<double>{3.0, -3.0, 0.0, 6.0, 0.0});
  r.lockstep = false;
  CHECK(voltage_after_rows(r) == std::vector<double>{0.0, 3.0, 0.0, 0.0, 0.0});
}

TEST_CASE("sysid: recordings that cannot identify anything are refused naming the experiment", "[sysid][checks]") {
  const sim::Parameters p;
  CHECK_NOTHROW(check_recording(swing(p, 0.6, 200)));
  CHECK_NOTHROW(check_recording(cart_steps(p, {6.0})));
  CHECK_THROWS_WITH(check_recording(swing(p, 0.6, 30)),
                    Catch::Contains("swing (swing.csv)") && Catch::Contains("too short"));
  CHECK_THROWS_WITH(check_recording(swing(p, 0.02, 200)),
                    Catch::Contains("swing (swing.csv)") && Catch::Contains("never swung"));
  CHECK_THROWS_WITH(check_recording(cart_steps(p, {6.0, 0.5})),
                    Catch::Contains("cart_steps (cart_steps.csv)") && Catch::Contains("never moved in segment 1"));
  Recording saturated = cart_steps(p, {12.0});
  for (std::size_t i = 0; i < saturated.samples.size(); i += 5) saturated.samples[i].flags.limit_reached = true;
  CHECK_THROWS_WITH(check_recording(saturated), Catch::Contains("cart_steps (cart_steps.csv)") &&
                                                    Catch::Contains("saturated"));
  // What the watchdog zeroed (a late client in real time) is recorded as applied: not saturated.
  Recording late = cart_steps(p, {12.0});
  for (std::size_t i = 0; i < late.samples.size(); i += 5)
    late.samples[i].flags.watchdog_fired = late.samples[i].flags.clipped_command = true;
  CHECK_NOTHROW(check_recording(late));
  Recording fault = swing(p, 0.6, 200);
  fault.samples[50].flags.fault_latched = true;
  CHECK_THROWS_WITH(check_recording(fault), Catch::Contains("fault"));
  // The fit refuses to identify the cart from a swing alone.
  CHECK_THROWS_WITH(fit({swing(p, 0.6, 200)}, FitOptions{}), Catch::Contains("no recording moves the cart"));
}

TEST_CASE("sysid: a free swing's period and decay give omega within 0.5 % and k_nu within 10 %", "[sysid][guess]") {
  const sim::Parameters p = perturbed();
  const PendulumGuess g = guess_pendulum(swing(p, 0.6, 400));
  CHECK(g.omega == Approx(p.omega).epsilon(0.005));
  CHECK(g.k_nu == Approx(p.k_nu).epsilon(0.10));
}

TEST_CASE("sysid: the fit recovers exact recordings' parameters from the authors' values, and its model: reads back",
          "[sysid][fit]") {
  const sim::Parameters truth = perturbed();
  const std::vector<Recording> recs{swing(truth, 0.6, 200), cart_steps(truth, {6.0, 12.0})};
  const FitResult r = fit(recs, FitOptions{});
  REQUIRE(r.parameters.size() == 6);
  for (const auto& fp : r.parameters) {
    INFO(fp.name << ": fitted " << fp.value << ", true " << sim::get_parameter(truth, fp.name));
    CHECK(fp.value == Approx(sim::get_parameter(truth, fp.name)).epsilon(1e-4));
    CHECK(fp.sigma > 0.0);
  }
  CHECK(r.rms_x < 1e-6);
  CHECK(r.rms_theta < 1e-5);
  // The model: section, read as the agents and the twin read it.
  YAML::Node root = YAML::Load(model_yaml(r, {"swing.csv", "cart_steps.csv"}));
  const sim::Parameters read = base::read_model(base::ConfigSection(root, "model.yaml").child("model"));
  for (const auto& fp : r.parameters) CHECK(sim::get_parameter(read, fp.name) == Approx(fp.value).epsilon(1e-9));
  CHECK(read.dt == 0.05);
}
