// The daemon's rules without sockets: time is an argument, so the watchdog and the lease are
// tested with exact, injected times.
#include <catch2/catch.hpp>

#include <cmath>
#include <random>

#include "fake_backend.hpp"
#include "pendulum/base/clock.hpp"
#include "pendulum/lli/tick_scheduler.hpp"
#include "pendulum/lli/daemon.hpp"
#include "pendulum/lli/twin.hpp"

using namespace pendulum;
using namespace pendulum::lli;
using testing::FakeBackend;
namespace v1 = pendulum::v1;

namespace {

constexpr std::int64_t kDt = 50'000'000;  // ns

struct Harness {
  explicit Harness(DaemonConfig c = {}, std::unique_ptr<Backend> b = nullptr)
      : daemon(c, b ? std::move(b) : std::make_unique<TwinBackend>(TwinConfig{})) {}
  Daemon daemon;
  std::uint64_t ids[4] = {1, 1, 1, 1};
  std::string reply;

  std::string peer(int p) { return "peer" + std::to_string(p); }
  v1::Envelope envelope(int p) {
    v1::Envelope e;
    e.set_protocol_version(1);
    e.set_request_id(ids[p]++);
    return e;
  }
  // Sends; returns the decoded reply (an empty Envelope if deferred).
  v1::Envelope send(int p, const v1::Envelope& e, std::int64_t now = 0) {
    v1::Envelope r;
    if (daemon.handle(peer(p), e.SerializeAsString(), now, reply)) {
      REQUIRE(r.ParseFromString(reply));
      REQUIRE(r.protocol_version() == 1);
      if (!r.has_error()) REQUIRE(r.request_id() == e.request_id());
    }
    return r;
  }
  v1::Envelope reset(int p, std::int64_t now = 0) {
    auto e = envelope(p);
    e.mutable_reset()->mutable_from_rest();
    return send(p, e, now);
  }
  v1::Envelope reset_to(int p, sim::State s, std::int64_t now = 0) {
    auto e = envelope(p);
    auto* st = e.mutable_reset()->mutable_state();
    st->set_x(s.x); st->set_xdot(s.xdot); st->set_theta(s.theta); st->set_thetadot(s.thetadot);
    return send(p, e, now);
  }
  v1::Envelope step(int p, int action, std::int64_t now = 0) {
    auto e = envelope(p);
    e.mutable_step()->set_action_index(action);
    return send(p, e, now);
  }
  v1::Envelope step_voltage(int p, double v, std::int64_t now = 0) {
    auto e = envelope(p);
    e.mutable_step()->set_voltage(v);
    return send(p, e, now);
  }
  v1::ErrorCode error_of(const v1::Envelope& r) {
    REQUIRE(r.has_error());
    return r.error().code();
  }
};

}  // namespace

TEST_CASE("lli: lockstep steps through the daemon equal sim::TwinPlant bit for bit", "[daemon]") {
  TwinConfig tc;
  tc.action_noise_percent = 1.0;
  tc.seed = 99;
  Harness h(DaemonConfig{}, std::make_unique<TwinBackend>(tc));
  sim::TwinPlant plant(tc.model, tc.action_noise_percent, 1234);
  auto e = h.envelope(0);
  e.mutable_reset()->mutable_state()->set_theta(0.3);
  e.mutable_reset()->set_noise_seed(1234);
  auto r = h.send(0, e);
  REQUIRE(r.has_observation());
  sim::State expected = plant.reset({0, 0, 0.3, 0});
  CHECK(r.observation().state().theta() == expected.theta);
  for (int i = 0; i < 300; ++i) {
    const int a = (i / 7) % 3;
    r = h.step(0, a);
    REQUIRE(r.has_observation());
    const auto ps = plant.step(a);
    REQUIRE(r.observation().state().x() == ps.state.x);
    REQUIRE(r.observation().state().xdot() == ps.state.xdot);
    REQUIRE(r.observation().state().theta() == ps.state.theta);
    REQUIRE(r.observation().state().thetadot() == ps.state.thetadot);
    REQUIRE(r.observation().applied_voltage() == ps.applied_voltage);
    REQUIRE(r.observation().sequence() == std::uint64_t(i));
    REQUIRE(r.observation().timestamp_ns() == std::uint64_t(i + 1) * std::uint64_t(kDt));
  }
}

TEST_CASE("lli: the lease: one controller, others busy but may observe, and release and disconnect end it",
          "[daemon][lease]") {
  Harness h;
  CHECK(h.error_of(h.step(0, 2)) == v1::ERROR_CODE_NOT_LEASE_HOLDER);
  REQUIRE(h.reset(0).has_observation());
  CHECK(h.daemon.lease_held());
  CHECK(h.error_of(h.reset(1)) == v1::ERROR_CODE_BUSY);
  CHECK(h.error_of(h.step(1, 2)) == v1::ERROR_CODE_BUSY);
  auto obs = h.envelope(1);
  obs.mutable_observe();
  CHECK(h.send(1, obs).has_observation());
  auto hello = h.envelope(1);
  hello.mutable_hello()->set_client_name("observer");
  const auto info = h.send(1, hello);
  REQUIRE(info.has_info());
  CHECK(info.info().lease_held_by_other());
  CHECK_FALSE(info.info().lease_held_by_you());
  CHECK(info.info().mode() == v1::MODE_LOCKSTEP);
  CHECK(info.info().model().u() == 12.0);

  SECTION("release") {
    auto rel = h.envelope(0);
    rel.mutable_release();
    CHECK(h.send(0, rel).has_released());
    CHECK_FALSE(h.daemon.lease_held());
    CHECK(h.reset(1).has_observation());
    CHECK(h.error_of(h.step(0, 2)) == v1::ERROR_CODE_BUSY);
  }
  SECTION("disconnect") {
    h.daemon.peer_disconnected(h.peer(0));
    CHECK_FALSE(h.daemon.lease_held());
    CHECK(h.reset(1).has_observation());
    CHECK(h.daemon.stats().leases_lost == 1);
  }
}

TEST_CASE("lli: the lease ends after lease_timeout without requests (injected time)", "[daemon][lease]") {
  DaemonConfig c;
  c.lease_timeout_ns = 1'000'000'000;
  Harness h(c);
  REQUIRE(h.reset(0, 0).has_observation());
  REQUIRE(h.step(0, 2, 900'000'000).has_observation());           // refreshes the lease
  CHECK(h.error_of(h.reset(1, 1'900'000'000)) == v1::ERROR_CODE_BUSY);  // 1.0 s after: still held
  CHECK(h.reset(1, 1'900'000'001).has_observation());                // just over: taken over
  CHECK(h.daemon.stats().leases_lost == 1);
  CHECK(h.error_of(h.step(0, 2, 1'900'000'002)) == v1::ERROR_CODE_BUSY);
}

TEST_CASE("lli: bad input gets an error reply, is counted, and the daemon keeps serving", "[daemon][input]") {
  DaemonConfig c;
  c.max_request_bytes = 256;
  Harness h(c);
  std::mt19937_64 rng(7);
  std::uniform_int_distribution<int> len(0, 200), byte(0, 255);
  v1::Envelope r;
  for (int i = 0; i < 2000; ++i) {
    std::string garbage(std::size_t(len(rng)), '\0');
    for (auto& ch : garbage) ch = char(byte(rng));
    REQUIRE(h.daemon.handle("garbage", garbage, 0, h.reply));
    REQUIRE(r.ParseFromString(h.reply));
    // Random bytes that happen to decode as a valid request are answered as such; all others
    // get an Error. Either way the reply is a well-formed v1 envelope.
    REQUIRE(r.protocol_version() == 1);
    REQUIRE((r.has_error() || r.has_info() || r.has_observation() || r.has_released() || r.has_stats()));
  }
  h.daemon.peer_disconnected("garbage");  // in case random bytes decoded as a reset
  // Every strict prefix of a valid step request is refused.
  auto step = h.envelope(2);
  step.mutable_step()->set_action_index(2);
  const std::string full = step.SerializeAsString();
  for (std::size_t n = 0; n < full.size(); ++n) {
    REQUIRE(h.daemon.handle("truncated", full.substr(0, n), 0, h.reply));
    REQUIRE(r.ParseFromString(h.reply));
    REQUIRE(r.has_error());
  }
  const auto before = h.daemon.stats();
  auto wrong = h.envelope(0);
  wrong.set_protocol_version(2);
  wrong.mutable_observe();
  CHECK(h.error_of(h.send(0, wrong)) == v1::ERROR_CODE_UNSUPPORTED_VERSION);
  CHECK(h.daemon.stats().unsupported_version == before.unsupported_version + 1);
  REQUIRE(h.daemon.handle("big", std::string(257, 'x'), 0, h.reply));
  REQUIRE(r.ParseFromString(h.reply));
  CHECK(r.error().code() == v1::ERROR_CODE_OVERSIZED);
  CHECK(h.daemon.stats().oversized == before.oversized + 1);
  // Out of order: the same request id twice.
  auto a = h.envelope(0);
  a.mutable_observe();
  CHECK(h.send(0, a).has_observation());
  CHECK(h.error_of(h.send(0, a)) == v1::ERROR_CODE_OUT_OF_ORDER);
  CHECK(h.daemon.stats().out_of_order == before.out_of_order + 1);
  // A reply body sent as a request.
  auto b = h.envelope(0);
  b.mutable_info();
  CHECK(h.error_of(h.send(0, b)) == v1::ERROR_CODE_NOT_A_REQUEST);
  // Still serving.
  REQUIRE(h.reset(0).has_observation());
  REQUIRE(h.step(0, 2).has_observation());
}

TEST_CASE("lli: invalid commands and start states are refused with INVALID_ARGUMENT", "[daemon][input]") {
  Harness h;
  REQUIRE(h.reset(0).has_observation());
  CHECK(h.error_of(h.step(0, 3)) == v1::ERROR_CODE_INVALID_ARGUMENT);
  CHECK(h.error_of(h.step(0, -1)) == v1::ERROR_CODE_INVALID_ARGUMENT);
  CHECK(h.error_of(h.step_voltage(0, std::nan(""))) == v1::ERROR_CODE_INVALID_ARGUMENT);
  CHECK(h.error_of(h.reset_to(0, {0, 0, INFINITY, 0})) == v1::ERROR_CODE_INVALID_ARGUMENT);
  auto empty = h.envelope(0);
  empty.mutable_step();
  CHECK(h.error_of(h.send(0, empty)) == v1::ERROR_CODE_INVALID_ARGUMENT);
  const auto r = h.step_voltage(0, 100.0);
  REQUIRE(r.has_observation());
  CHECK(r.observation().applied_voltage() == 12.0);
  CHECK(r.observation().flags().clipped_command());
}

TEST_CASE("lli: soft limit: beyond it outward commands are zeroed, inward ones pass", "[daemon][limit]") {
  DaemonConfig c;
  c.soft_limit = 0.3;
  Harness h(c);
  REQUIRE(h.reset_to(0, {0.35, 0, 0, 0}).has_observation());
  auto r = h.step(0, 2);  // +U pushes further out
  CHECK(r.observation().applied_voltage() == 0.0);
  CHECK(r.observation().flags().limit_reached());
  CHECK(r.observation().flags().clipped_command());
  REQUIRE(h.reset_to(0, {0.35, 0, 0, 0}).has_observation());
  r = h.step(0, 0);  // -U pulls back in
  CHECK(r.observation().applied_voltage() == -12.0);
  CHECK(r.observation().flags().limit_reached());
  CHECK_FALSE(r.observation().flags().clipped_command());
  REQUIRE(h.reset_to(0, {-0.35, 0, 0, 0}).has_observation());
  CHECK(h.step(0, 0).observation().applied_voltage() == 0.0);
  REQUIRE(h.reset_to(0, {0.1, 0, 0, 0}).has_observation());
  CHECK(h.step(0, 2).observation().applied_voltage() == 12.0);
}

TEST_CASE("lli: real time: a command applies from the next tick and the watchdog zeroes it after "
          "watchdog_ticks ticks (injected clock)", "[daemon][watchdog]") {
  const std::uint32_t ticks = GENERATE(1u, 2u, 5u);
  DaemonConfig c;
  c.mode = Mode::real_time;
  c.watchdog_ticks = ticks;
  auto fake = std::make_unique<FakeBackend>();
  FakeBackend& backend = *fake;
  Harness h(c, std::move(fake));
  std::int64_t t = 0;
  h.daemon.tick(t += kDt, 1);
  REQUIRE(h.reset(0, t + 1000).has_observation());
  h.daemon.tick(t += kDt, 1);
  CHECK(backend.held == 0.0);  // no command yet: 0 V, and not a watchdog event
  CHECK_FALSE(h.daemon.last_observation().flags.watchdog_fired);

  const std::uint64_t step_id = h.ids[0];
  const auto deferred = h.step(0, 2, t + 10'000'000);
  CHECK_FALSE(deferred.has_observation());  // answered at the next tick
  CHECK(backend.held == 0.0);               // not before it
  for (std::uint32_t k = 0; k < ticks; ++k) {
    h.daemon.tick(t += kDt, 1);
    INFO("tick " << k);
    CHECK(backend.held == 12.0);
    CHECK(h.daemon.last_observation().applied_voltage == 12.0);
    CHECK_FALSE(h.daemon.last_observation().flags.watchdog_fired);
    if (k == 0) {
      auto& replies = h.daemon.deferred_replies();
      REQUIRE(replies.size() == 1);
      CHECK(replies[0].peer == h.peer(0));
      v1::Envelope r;
      REQUIRE(r.ParseFromString(replies[0].bytes));
      CHECK(r.request_id() == step_id);
      CHECK(r.observation().applied_voltage() == 12.0);
      replies.clear();
    }
  }
  h.daemon.tick(t += kDt, 1);
  CHECK(backend.held == 0.0);
  CHECK(h.daemon.last_observation().flags.watchdog_fired);
  CHECK(h.daemon.last_observation().applied_voltage == 0.0);
  CHECK(h.daemon.stats().watchdog_fired == 1);
  h.daemon.tick(t += kDt, 1);
  CHECK(backend.held == 0.0);
  CHECK(h.daemon.stats().watchdog_fired == 1);  // one event, however long it lasts

  // A fresh command re-arms it.
  h.step(0, 0, t + 1);
  h.daemon.tick(t += kDt, 1);
  CHECK(backend.held == -12.0);
  CHECK_FALSE(h.daemon.last_observation().flags.watchdog_fired);
}

TEST_CASE("lli: real time: missed periods count towards the watchdog and the lease timeout zeroes the "
          "motor", "[daemon][watchdog]") {
  DaemonConfig c;
  c.mode = Mode::real_time;
  c.watchdog_ticks = 2;
  c.lease_timeout_ns = 200'000'000;
  auto fake = std::make_unique<FakeBackend>();
  FakeBackend& backend = *fake;
  Harness h(c, std::move(fake));
  std::int64_t t = 0;
  REQUIRE(h.reset(0, t).has_observation());
  h.step(0, 2, t + 1);
  h.daemon.tick(t += kDt, 1);
  CHECK(backend.held == 12.0);
  h.daemon.tick(t += 2 * kDt, 2);  // an overrun: this tick covers two periods
  CHECK(backend.held == 0.0);
  CHECK(h.daemon.last_observation().flags.watchdog_fired);
  CHECK(backend.reads.back().periods == 2);

  h.step(0, 2, t + 1);
  h.daemon.tick(t += kDt, 1);
  CHECK(backend.held == 12.0);
  // No requests for longer than the lease timeout: lease gone, 0 V, counted.
  t += 300'000'000;
  h.daemon.tick(t, 6);
  CHECK(backend.held == 0.0);
  CHECK_FALSE(h.daemon.lease_held());
  CHECK(h.daemon.stats().leases_lost == 1);
}

TEST_CASE("lli: faults latch 0 V, refuse steps, and a reset clears them when the cause is gone",
          "[daemon][fault]") {
  auto fake = std::make_unique<FakeBackend>();
  FakeBackend& backend = *fake;
  Harness h(DaemonConfig{}, std::move(fake));
  REQUIRE(h.reset(0).has_observation());
  backend.fault_next_read = true;
  auto r = h.step(0, 2);
  REQUIRE(r.has_observation());
  CHECK(r.observation().flags().fault_latched());
  CHECK(backend.held == 0.0);
  CHECK(h.error_of(h.step(0, 2)) == v1::ERROR_CODE_FAULT);
  backend.fault_sticky = true;
  CHECK(h.error_of(h.reset(0)) == v1::ERROR_CODE_FAULT);
  backend.fault_sticky = false;
  REQUIRE(h.reset(0).has_observation());
  CHECK(h.step(0, 2).observation().applied_voltage() == 12.0);
}

TEST_CASE("lli: a rig-like backend: real time only, reset only from rest, multi-period resets",
          "[daemon][rig]") {
  DaemonConfig lockstep;
  CHECK_THROWS_WITH(Daemon(lockstep, std::make_unique<FakeBackend>(true)),
                    Catch::Contains("real time only"));
  DaemonConfig c;
  c.mode = Mode::real_time;
  c.soft_limit = 0.4;
  auto fake = std::make_unique<FakeBackend>(true, 3);
  FakeBackend& backend = *fake;
  Harness h(c, std::move(fake));
  CHECK(h.error_of(h.reset_to(0, {0, 0, 0.1, 0})) == v1::ERROR_CODE_UNSUPPORTED);
  std::int64_t t = 0;
  const auto pending = h.reset(0, t);
  CHECK_FALSE((pending.has_observation() || pending.has_error()));  // deferred
  CHECK(h.error_of(h.step(0, 2, t + 1)) == v1::ERROR_CODE_UNAVAILABLE);
  h.daemon.tick(t += kDt, 1);
  CHECK(backend.held == 1.5);  // the backend's own reset command is applied
  CHECK(h.daemon.last_observation().flags.resetting);
  CHECK(h.daemon.deferred_replies().empty());
  h.daemon.tick(t += kDt, 1);
  h.daemon.tick(t += kDt, 1);  // the backend is done: one period at 0 V ...
  CHECK(backend.held == 0.0);
  CHECK(h.daemon.deferred_replies().empty());
  h.daemon.tick(t += kDt, 1);  // ... then the reply, with the first state after the reset
  REQUIRE(h.daemon.deferred_replies().size() == 1);
  CHECK(backend.held == 0.0);
  CHECK_FALSE(h.daemon.last_observation().flags.resetting);
  h.daemon.deferred_replies().clear();
  h.step(0, 2, t + 1);
  h.daemon.tick(t += kDt, 1);
  CHECK(backend.held == 12.0);
  // The soft limit must lie inside the rig's track limit.
  DaemonConfig outside = c;
  outside.soft_limit = 0.6;
  CHECK_THROWS_WITH(Daemon(outside, std::make_unique<FakeBackend>(true)),
                    Catch::Contains("soft_limit_m"));
}

TEST_CASE("lli: shutdown leaves the motor at 0 V", "[daemon][safety]") {
  DaemonConfig c;
  c.mode = Mode::real_time;
  auto fake = std::make_unique<FakeBackend>();
  FakeBackend& backend = *fake;
  Harness h(c, std::move(fake));
  h.reset(0, 0);
  h.step(0, 2, 1);
  h.daemon.tick(kDt, 1);
  REQUIRE(backend.held == 12.0);
  h.daemon.shutdown();
  CHECK(backend.held == 0.0);
  CHECK(backend.state() == BackendState::inactive);
}

TEST_CASE("lli: TickScheduler: absolute deadlines, missed ones skipped and counted", "[clock]") {
  base::ManualClock clock(1'000);
  TickScheduler s(kDt, clock.now_ns());
  CHECK(s.next_deadline() == 1'000 + kDt);
  clock.sleep_until(s.next_deadline());
  CHECK(s.on_wake(clock.now_ns()) == 1);
  s.after_tick(clock.now_ns() + 1'000'000);  // 1 ms of work: fine
  CHECK(s.next_deadline() == 1'000 + 2 * kDt);
  CHECK(s.overruns() == 0);
  clock.lateness_ns = 120'000'000;  // woken 120 ms late: 2 deadlines missed
  clock.sleep_until(s.next_deadline());
  CHECK(s.on_wake(clock.now_ns()) == 1);
  s.after_tick(clock.now_ns());
  CHECK(s.overruns() == 3 - 1);
  CHECK(s.next_deadline() == 1'000 + 5 * kDt);
  CHECK(s.max_lateness_ns() == 120'000'000);
  clock.lateness_ns = 0;
  clock.sleep_until(s.next_deadline());
  CHECK(s.on_wake(clock.now_ns()) == 3);  // this tick covers the skipped periods
  s.after_tick(clock.now_ns());
  clock.sleep_until(s.next_deadline());
  CHECK(s.on_wake(clock.now_ns()) == 1);
}

TEST_CASE("lli: the fuzzing entry point answers any bytes", "[daemon][input]") {
  DaemonConfig c;
  Daemon d(c, std::make_unique<TwinBackend>(TwinConfig{}));
  v1::Envelope r;
  for (const std::string& bytes : {std::string(), std::string("\x08\x01", 2), std::string(5000, '\xff')}) {
    const std::string reply = handle_request_bytes(d, bytes);
    REQUIRE(r.ParseFromString(reply));
    CHECK(r.has_error());
  }
}
