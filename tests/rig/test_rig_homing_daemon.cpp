// Homing and re-homing on the simulated rig as state machines driven by the daemon's ticks: the
// daemon keeps serving meanwhile. Time is the simulated rig's (one period per tick), so nothing
// here sleeps.
#include <catch2/catch.hpp>

#include <cmath>
#include <set>
#include <string>

#include "pendulum/lli/daemon.hpp"
#include "rig_fixture.hpp"

using namespace pendulum::lli;
using namespace pendulum::lli::hw;
namespace v1 = pendulum::v1;

namespace {

constexpr std::int64_t kDt = 50'000'000;

struct Client {
  Client(Daemon& d, std::string p) : daemon(d), peer(std::move(p)) {}
  Daemon& daemon;
  std::string peer;
  std::uint64_t id = 1;
  std::string reply;
  v1::Envelope envelope() {
    v1::Envelope e;
    e.set_protocol_version(1);
    e.set_request_id(id++);
    return e;
  }
  v1::Envelope send(const v1::Envelope& e, std::int64_t now) {
    v1::Envelope r;
    if (daemon.handle(peer, e.SerializeAsString(), now, reply)) REQUIRE(r.ParseFromString(reply));
    return r;
  }
  v1::Envelope observe(std::int64_t now) {
    auto e = envelope();
    e.mutable_observe();
    return send(e, now);
  }
  v1::Envelope reset(std::int64_t now) {
    auto e = envelope();
    e.mutable_reset()->mutable_from_rest();
    return send(e, now);
  }
};

DaemonConfig real_time() {
  DaemonConfig c;
  c.mode = Mode::real_time;
  c.soft_limit = 0.27;
  c.lease_timeout_ns = 1'000'000'000;
  return c;
}

}  // namespace

TEST_CASE("rig: homing is stepped by the ticks: activate() returns at once, each tick is one period",
          "[rig][homing]") {
  RigConfig c = rigtest::quick_config();
  auto rig = rigtest::make(c);
  SimRig& sim = *rig->simulated_rig();
  const std::int64_t t0 = sim.now_ns();
  REQUIRE(rig->activate().ok());
  CHECK(sim.now_ns() == t0);  // no (simulated) time passed inside activate(): it did not wait
  CHECK_FALSE(rig->homed());
  REQUIRE(rig->reset_phase() != nullptr);
  std::set<std::string> phases;
  int ticks = 0;
  double v = 0.0;
  while (rig->reset_phase() && ticks < 20000) {
    phases.insert(rig->reset_phase());
    const Sample s = rig->read(Tick{ticks * kDt, std::uint64_t(ticks), 1});
    ++ticks;
    REQUIRE(sim.now_ns() == t0 + ticks * kDt);  // exactly one period per tick, never more
    if (rig->reset_tick(s, v) == ResetProgress::done) v = 0.0;
    rig->write(v);
  }
  CHECK(rig->homed());
  CHECK(rig->state() == BackendState::active);
  CHECK(phases.count("homing: seeking the left switch"));
  CHECK(phases.count("homing: approaching the right switch slowly"));
  CHECK(phases.count("homing: waiting for the pendulum to hang still"));
  // The middle found at the control period's resolution is still within a millimetre.
  CHECK(std::fabs(sim.true_state().x) < 0.005);
  CHECK(rig->homing_result().half_length == Approx(c.simulated.switch_position).margin(0.003));
  INFO("homing took " << ticks << " ticks");
  CHECK(ticks < 2000);
}

TEST_CASE("rig: the daemon serves while the rig homes and re-homes, the Reset is answered when homing "
          "ends, competing requests get UNAVAILABLE", "[rig][homing][daemon]") {
  RigConfig c = rigtest::quick_config();
  auto backend = rigtest::make(c);
  RigBackend& rig = *backend;
  SimRig& sim = *rig.simulated_rig();
  Daemon d(real_time(), std::move(backend));
  REQUIRE(d.resetting());
  Client a{d, "a"}, b{d, "b"};
  std::int64_t now = 0;
  std::string telemetry;

  // Start-up homing: observers are served at once between ticks, and see it in the flags,
  // already before the first tick (a client that waits for the homing to end polls at once).
  const auto before_first_tick = a.observe(now);
  REQUIRE(before_first_tick.has_observation());
  CHECK(before_first_tick.observation().flags().resetting());
  d.tick(now += kDt, 1);
  REQUIRE(d.take_telemetry(telemetry));
  v1::Envelope t;
  REQUIRE(t.ParseFromString(telemetry));
  CHECK(t.observation().flags().resetting());
  const auto first = a.reset(now);  // from rest: waits for the homing, holds the lease
  CHECK(first.body_case() == v1::Envelope::BODY_NOT_SET);
  const auto busy = b.reset(now);
  REQUIRE(busy.has_error());
  CHECK(busy.error().code() == v1::ERROR_CODE_BUSY);
  int ticks = 1;
  bool answered = false;
  for (; !answered && ticks < 5000; ++ticks) {
    const auto o = b.observe(now);
    REQUIRE(o.has_observation());
    CHECK(o.observation().flags().resetting());
    d.tick(now += kDt, 1);
    for (const auto& r : d.deferred_replies()) {
      v1::Envelope e;
      REQUIRE(e.ParseFromString(r.bytes));
      REQUIRE(e.has_observation());
      CHECK(r.peer == "a");
      CHECK_FALSE(e.observation().flags().resetting());
      CHECK(std::fabs(e.observation().state().x()) < 0.01);
      answered = true;
    }
    d.deferred_replies().clear();
  }
  REQUIRE(answered);
  CHECK(rig.homed());
  CHECK(rig.statistics().homings == 1);
  CHECK(d.lease_held());  // kept through a homing far longer than lease.timeout

  // A fault (the belt slipped: the cart is on a switch the encoder did not see) ...
  sim.set_state({-0.43, 0.0, 0.0, 0.0});
  d.tick(now += kDt, 1);
  REQUIRE(rig.state() == BackendState::fault);
  // ... is cleared by a Reset, which re-homes over the next ticks and is answered at the end.
  const auto rehome_id = a.id;
  CHECK(a.reset(now).body_case() == v1::Envelope::BODY_NOT_SET);
  CHECK(rig.homing());
  const auto competing = a.reset(now);
  REQUIRE(competing.has_error());
  CHECK(competing.error().code() == v1::ERROR_CODE_UNAVAILABLE);
  answered = false;
  int rehoming_ticks = 0;
  for (; !answered && rehoming_ticks < 5000; ++rehoming_ticks) {
    d.tick(now += kDt, 1);
    if (d.deferred_replies().empty()) REQUIRE(b.observe(now).observation().flags().resetting());
    for (const auto& r : d.deferred_replies()) {
      v1::Envelope e;
      REQUIRE(e.ParseFromString(r.bytes));
      CHECK(e.request_id() == rehome_id);
      REQUIRE(e.has_observation());
      CHECK_FALSE(e.observation().flags().fault_latched());
      answered = true;
    }
    d.deferred_replies().clear();
  }
  REQUIRE(answered);
  CHECK(rehoming_ticks > 50);  // it really took periods, served one at a time
  CHECK(rig.state() == BackendState::active);
  CHECK(rig.statistics().homings == 2);
}

TEST_CASE("rig: a homing that fails latches FAULT with its reason and answers the Reset with it",
          "[rig][homing][daemon]") {
  RigConfig c = rigtest::quick_config();
  c.simulated.cart_direction = -1;  // miswired encoder: homing must refuse
  auto backend = rigtest::make(c);
  RigBackend& rig = *backend;
  Daemon d(real_time(), std::move(backend));
  Client a{d, "a"};
  std::int64_t now = 0;
  d.tick(now += kDt, 1);
  CHECK(a.reset(now).body_case() == v1::Envelope::BODY_NOT_SET);
  bool answered = false;
  for (int k = 0; !answered && k < 5000; ++k) {
    d.tick(now += kDt, 1);
    for (const auto& r : d.deferred_replies()) {
      v1::Envelope e;
      REQUIRE(e.ParseFromString(r.bytes));
      REQUIRE(e.has_error());
      CHECK(e.error().code() == v1::ERROR_CODE_FAULT);
      CHECK_THAT(e.error().message(), Catch::Contains("cart_direction"));
      answered = true;
    }
    d.deferred_replies().clear();
  }
  CHECK(answered);
  CHECK(rig.state() == BackendState::fault);
  CHECK_FALSE(rig.simulated_rig()->enable().level());
}
