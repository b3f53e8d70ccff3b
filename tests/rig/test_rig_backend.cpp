#include <catch2/catch.hpp>

#include <sys/mman.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cmath>
#include <csignal>

#include "pendulum/lli/hw/safe_stop.hpp"
#include "rig_fixture.hpp"

using namespace pendulum::lli::hw;
using pendulum::lli::BackendState;
using pendulum::lli::ResetProgress;
using pendulum::lli::ResetRequest;
using pendulum::lli::Sample;
using pendulum::lli::Tick;

namespace {
struct Loop {
  RigBackend& rig;
  std::uint64_t seq = 0;
  Sample tick(double volts) {
    Sample s = rig.read(Tick{static_cast<std::int64_t>(seq) * 50'000'000, seq, 1});
    ++seq;
    rig.write(volts);
    return s;
  }
};
}  // namespace

TEST_CASE("rig: start-up: the enable line is low and the PWM at 0 before anything else", "[rig]") {
  RigConfig c = rigtest::quick_config();
  RigHardware hw = make_simulated_hardware(c);
  SimRig* sim = hw.simulated;
  REQUIRE(sim->enable().level());  // power-on state: unknown, here high
  RigBackend rig(c, std::move(hw));
  CHECK_FALSE(sim->enable().level());
  CHECK(sim->pwm().duty() == 0.0);
  CHECK(sim->motor_voltage() == 0.0);
  // Inactive: writes do nothing.
  rig.write(6.0);
  CHECK(sim->motor_voltage() == 0.0);
  CHECK(rig.state() == BackendState::inactive);
}

TEST_CASE("rig: info: the rig's limits and capabilities", "[rig]") {
  RigConfig c = rigtest::quick_config();
  auto rig = rigtest::make(c);
  CHECK(rig->info().kind == "rig");
  CHECK(rig->info().track_limit == Approx(0.423 - 0.05));
  CHECK(rig->info().amplitude == Approx(7.1));
  CHECK_FALSE(rig->info().arbitrary_reset);
  CHECK(rig->info().lockstep);  // the simulated rig only
  ResetProgress p;
  Sample reached;
  ResetRequest r;
  r.kind = ResetRequest::Kind::state;
  CHECK(rig->start_reset(r, p, reached).code == pendulum::lli::Status::Code::unsupported);
}

TEST_CASE("rig: the voltage applied is reported and reaches the motor", "[rig]") {
  RigConfig c = rigtest::quick_config();
  auto rig = rigtest::make(c);
  REQUIRE(rigtest::activate(*rig));
  Loop loop{*rig};
  loop.tick(3.0);
  CHECK(rig->applied_voltage() == Approx(3.0));
  CHECK(rig->simulated_rig()->motor_voltage() == Approx(3.0));
  loop.tick(-20.0);  // beyond max_voltage: saturated, and the report says by how much
  CHECK(rig->applied_voltage() == Approx(-(255.0 - 13.0) / 255.0 * 12.0));
}

TEST_CASE("rig: soft limit zeroes outward commands - the cart stops before the hard limit", "[rig]") {
  RigConfig c = rigtest::quick_config();
  auto rig = rigtest::make(c);
  REQUIRE(rigtest::activate(*rig));
  Loop loop{*rig};
  double max_x = 0;
  for (int k = 0; k < 100; ++k) max_x = std::fmax(max_x, loop.tick(6.0).state.x);
  CHECK(rig->state() == BackendState::active);
  CHECK(max_x > rig->soft_limit());
  CHECK(max_x < rig->hard_limit());
  CHECK(rig->applied_voltage() == 0.0);
  CHECK(rig->statistics().soft_limit_zeroed > 0);
  loop.tick(-3.0);  // inward is allowed
  CHECK(rig->applied_voltage() == Approx(-3.0));
}

TEST_CASE("rig: hard limit: latched FAULT, enable low, state still published - cleared by re-homing", "[rig]") {
  RigConfig c = rigtest::quick_config();
  c.soft_margin = 0.0;  // let the command through so the hard limit is reached
  auto rig = rigtest::make(c);
  REQUIRE(rigtest::activate(*rig));
  SimRig& sim = *rig->simulated_rig();
  Loop loop{*rig};
  for (int k = 0; k < 100 && rig->state() == BackendState::active; ++k) loop.tick(6.0);
  REQUIRE(rig->state() == BackendState::fault);
  CHECK_THAT(rig->fault_reason(), Catch::Contains("hard limit"));
  CHECK_FALSE(sim.enable().level());
  // Latched: commands are ignored, the state keeps coming.
  double x_before = loop.tick(6.0).state.x;
  for (int k = 0; k < 20; ++k) loop.tick(6.0);
  CHECK(rig->state() == BackendState::fault);
  CHECK_FALSE(sim.enable().level());
  CHECK(sim.motor_voltage() == 0.0);
  CHECK(std::isfinite(x_before));
  CHECK(rig->activate().code == pendulum::lli::Status::Code::fault);  // activate does not clear it
  CHECK(rig->clear_fault().ok());  // starts re-homing, which the ticks then drive
  CHECK(rig->homing());
  CHECK(rig->statistics().homings == 1);
  REQUIRE(rigtest::drive_procedure(*rig));
  CHECK(rig->state() == BackendState::active);
  CHECK(rig->statistics().homings == 2);
  CHECK(std::fabs(sim.true_state().x) < 0.01);

  // Again, cleared this time by the client's reset request (the protocol's way).
  for (int k = 0; k < 100 && rig->state() == BackendState::active; ++k) loop.tick(6.0);
  REQUIRE(rig->state() == BackendState::fault);
  ResetProgress progress;
  Sample reached;
  CHECK(rig->start_reset(ResetRequest{}, progress, reached).ok());
  CHECK(progress == ResetProgress::in_progress);
  CHECK(rig->homing());
  REQUIRE(rigtest::drive_procedure(*rig));
  CHECK(rig->state() == BackendState::active);
  CHECK(rig->statistics().homings == 3);
}

TEST_CASE("rig: a limit switch closing while active latches FAULT", "[rig]") {
  RigConfig c = rigtest::quick_config();
  auto rig = rigtest::make(c);
  REQUIRE(rigtest::activate(*rig));
  SimRig& sim = *rig->simulated_rig();
  sim.set_state({-0.43, 0.0, 0.0, 0.0});  // e.g. the belt slipped: the encoder did not see it
  Loop loop{*rig};
  loop.tick(0.0);
  CHECK(rig->state() == BackendState::fault);
  CHECK_THAT(rig->fault_reason(), Catch::Contains("left limit switch"));
  CHECK_FALSE(sim.enable().level());
}

TEST_CASE("rig: motor watchdog: a stalled control thread leaves the motor disabled", "[rig]") {
  RigConfig c = rigtest::quick_config();
  c.motor_timeout_s = 0.25;
  auto rig = rigtest::make(c);
  REQUIRE(rigtest::activate(*rig));
  SimRig& sim = *rig->simulated_rig();
  Loop loop{*rig};
  loop.tick(3.0);
  const std::int64_t t = sim.now_ns();
  rig->check_motor_watchdog(t + 200'000'000);  // within the timeout: nothing happens
  CHECK(rig->state() == BackendState::active);
  CHECK(sim.enable().level());
  rig->check_motor_watchdog(t + 300'000'000);
  CHECK(rig->state() == BackendState::fault);
  CHECK_THAT(rig->fault_reason(), Catch::Contains("motor watchdog"));
  CHECK_FALSE(sim.enable().level());
}

TEST_CASE("rig: reset between episodes: back to x ~ 0, pendulum at rest, then ready", "[rig]") {
  RigConfig c = rigtest::quick_config();
  auto rig = rigtest::make(c);
  REQUIRE(rigtest::activate(*rig));
  Loop loop{*rig};
  for (int k = 0; k < 40; ++k) loop.tick(k % 10 < 5 ? 7.1 : -7.1);  // shake it
  ResetProgress progress;
  Sample reached;
  REQUIRE(rig->start_reset(ResetRequest{}, progress, reached).ok());
  REQUIRE(progress == ResetProgress::in_progress);
  int periods = 0;
  double v = 0.0;
  for (; periods < 5000; ++periods) {
    const Sample s = rig->read(Tick{0, loop.seq++, 1});
    if (rig->reset_tick(s, v) == ResetProgress::done) break;
    rig->write(v);
  }
  CHECK(periods < 5000);
  const auto& truth = rig->simulated_rig()->true_state();
  CHECK(std::fabs(truth.x) < c.reset.x_tolerance);
  CHECK(std::fabs(truth.theta) < c.reset.theta_tolerance + 0.01);
  CHECK(std::fabs(truth.thetadot) < c.reset.thetadot_tolerance + 0.05);
  CHECK(rig->statistics().reset_timeouts == 0);
}

TEST_CASE("rig: a bang-bang policy runs a full 800-step episode on the simulated rig", "[rig]") {
  RigConfig c = rigtest::quick_config();
  c.simulated.model.k_nu = pendulum::sim::Parameters{}.k_nu;  // the paper's pendulum
  c.homing.max_wait_s = 300.0;  // which takes a while to hang still (simulated time: cheap)
  auto rig = rigtest::make(c);
  REQUIRE(rigtest::activate(*rig));
  Loop loop{*rig};
  Sample s = loop.tick(0.0);
  double max_abs_theta = 0.0;
  int k = 0;
  for (; k < 800 && rig->state() == BackendState::active; ++k) {
    // Pump energy: push along the pendulum's swing, and keep the cart near the middle.
    double a = s.state.thetadot * std::cos(s.state.theta) > 0 ? -1.0 : 1.0;
    if (std::fabs(s.state.x) > 0.25) a = s.state.x > 0 ? -1.0 : 1.0;
    s = loop.tick(a * rig->info().amplitude);
    max_abs_theta = std::fmax(max_abs_theta, std::fabs(s.state.theta));
  }
  CHECK(k == 800);
  CHECK(rig->state() == BackendState::active);
  CHECK(max_abs_theta > 1.0);  // the measured angle really swings up through the encoder path
  const auto st = rig->statistics();
  CHECK(st.pendulum.edges > 1000);
  CHECK(st.pendulum.healthy());
  CHECK(st.cart.healthy());
  CHECK(rig->simulated_rig()->end_stop_hits() == 0);
}

TEST_CASE("rig: lost edges are reported, and fault when configured to", "[rig]") {
  RigConfig c = rigtest::quick_config();
  c.fault_on_encoder_error = true;
  auto rig = rigtest::make(c);
  REQUIRE(rigtest::activate(*rig));
  Loop loop{*rig};
  rig->simulated_rig()->drop_next_edges(false, 1);
  for (int k = 0; k < 20 && rig->state() == BackendState::active; ++k) loop.tick(k < 10 ? 4.0 : -4.0);
  CHECK(rig->statistics().cart.redundant >= 1);
  CHECK(rig->state() == BackendState::fault);
  CHECK_THAT(rig->fault_reason(), Catch::Contains("encoder"));
}

TEST_CASE("rig: filter: raw and filtered both available - published per config", "[rig]") {
  RigConfig c = rigtest::quick_config();
  c.dt = 0.02;  // the original rig's 50 Hz loop, where the 12.5 Hz cut-off is valid
  c.filter.enabled = true;
  auto rig = rigtest::make(c);
  REQUIRE(rigtest::activate(*rig));
  Loop loop{*rig};
  Sample s;
  double max_diff = 0.0;
  for (int k = 0; k < 50; ++k) {
    s = loop.tick(k < 25 ? 5.0 : -5.0);
    CHECK(s.state.xdot == rig->filtered_state().xdot);
    max_diff = std::fmax(max_diff, std::fabs(rig->raw_state().xdot - rig->filtered_state().xdot));
  }
  CHECK(max_diff > 1e-3);  // the filter does something to the finite differences
}

namespace {
// A pin whose level lives in memory shared with the parent, so the parent can look at it after
// the child died. It also drives the simulated rig's enable so the child really runs the motor.
struct SharedOut final : DigitalOut {
  volatile int* level_ptr;
  DigitalOut& inner;
  SharedOut(volatile int* p, DigitalOut& in) : level_ptr(p), inner(in) {}
  void write(bool high) override {
    inner.write(high);
    *level_ptr = high ? 1 : 0;
  }
  bool level() const override { return *level_ptr != 0; }
};

int run_child_and_kill(int sig, volatile int* level) {
  const pid_t pid = fork();
  if (pid == 0) {
    // A plain process: no test framework's handlers.
    for (int s : {SIGSEGV, SIGABRT, SIGTERM, SIGINT}) std::signal(s, SIG_DFL);
    RigConfig c = rigtest::quick_config();
    RigHardware hw = make_simulated_hardware(c);
    auto shared = std::make_shared<SharedOut>(level, *hw.enable);
    hw.enable = shared.get();
    hw.owned.insert(hw.owned.begin(), shared);
    RigBackend rig(c, std::move(hw));
    if (!rig.activate().ok()) _exit(3);
    rig.read(Tick{0, 0, 1});
    rig.write(5.0);
    if (*level != 1) _exit(4);  // the motor is really enabled before the "crash"
    if (sig == 0) std::exit(0);  // exit() without destructors of locals
    raise(sig);
    _exit(5);
  }
  int status = 0;
  waitpid(pid, &status, 0);
  return status;
}
}  // namespace

TEST_CASE("rig: fatal signals, termination without a handler and exit() drive the enable line low", "[rig]") {
  auto* level = static_cast<volatile int*>(
      mmap(nullptr, sizeof(int), PROT_READ | PROT_WRITE, MAP_SHARED | MAP_ANONYMOUS, -1, 0));
  REQUIRE(level != MAP_FAILED);
  for (int sig : {SIGSEGV, SIGABRT, SIGTERM, 0}) {
    *level = 7;
    const int status = run_child_and_kill(sig, level);
    INFO("signal " << sig << " status " << status);
    if (sig != 0) {
      REQUIRE(WIFSIGNALED(status));
      CHECK(WTERMSIG(status) == sig);  // still reported as the crash it was
    } else {
      REQUIRE(WIFEXITED(status));
      CHECK(WEXITSTATUS(status) == 0);
    }
    CHECK(*level == 0);
  }
  munmap(const_cast<int*>(level), sizeof(int));
}
