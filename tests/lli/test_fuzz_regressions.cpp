// Inputs the fuzzer (lli/fuzz) found, replayed as unit tests so that they stay fixed, plus the
// rules of authenticated access (observe-only access, superseded commands) checked with injected time.
#include <catch2/catch.hpp>

#include <cmath>
#include <tuple>

#include "pendulum/lli/daemon.hpp"
#include "pendulum/lli/twin.hpp"

using namespace pendulum;
using namespace pendulum::lli;
namespace v1 = pendulum::v1;

namespace {

constexpr std::int64_t kDt = 50'000'000;

struct Client {
  Client(Daemon& d, std::string p, Access a = Access::control) : daemon(d), peer(std::move(p)), access(a) {}
  Daemon& daemon;
  std::string peer;
  Access access;
  std::uint64_t id = 1;
  std::string reply;
  // The decoded reply, or an empty Envelope when it is deferred to the next tick.
  v1::Envelope send(v1::Envelope e, std::int64_t now = 0) {
    e.set_protocol_version(v1::PROTOCOL_VERSION_1);
    e.set_request_id(id++);
    v1::Envelope r;
    if (daemon.handle(peer, e.SerializeAsString(), now, reply, access)) REQUIRE(r.ParseFromString(reply));
    return r;
  }
  v1::Envelope reset_to(double x, double xdot) {
    v1::Envelope e;
    e.mutable_reset()->mutable_state()->set_x(x);
    e.mutable_reset()->mutable_state()->set_xdot(xdot);
    return send(e);
  }
  v1::Envelope step_voltage(double v, std::int64_t now = 0) {
    v1::Envelope e;
    e.mutable_step()->set_voltage(v);
    return send(e, now);
  }
};

DaemonConfig real_time() {
  DaemonConfig c;
  c.mode = Mode::real_time;
  return c;
}

}  // namespace

TEST_CASE("lli: fuzz regression: absurd start states are refused, the daemon goes on", "[fuzz]") {
  // Found by the fuzzer: (1) x = 3e223 overflowed during missed periods and Simulator::step's
  // exception escaped TwinBackend::read (noexcept): std::terminate; (2) thetadot = -4e71 kept
  // the adaptive integrator busy for minutes: one request froze the daemon. Starts are now
  // limited to the physical range and read() turns any integrator failure into a latched fault.
  Daemon daemon(real_time(), std::make_unique<TwinBackend>(TwinConfig{}));
  Client c{daemon, "a"};
  for (const auto& [x, xdot, thetadot] : {std::tuple{3.123e223, 0.0, 0.0}, std::tuple{0.0, 0.0, -4.25e71},
                                          std::tuple{0.0, 1e308, 0.0}, std::tuple{10.5, 0.0, 0.0},
                                          std::tuple{0.0, 0.0, 100.5}}) {
    INFO("x " << x << " xdot " << xdot << " thetadot " << thetadot);
    v1::Envelope e;
    auto* s = e.mutable_reset()->mutable_state();
    s->set_x(x);
    s->set_xdot(xdot);
    s->set_thetadot(thetadot);
    const auto r = c.send(e);
    REQUIRE(r.has_error());
    CHECK(r.error().code() == v1::ERROR_CODE_INVALID_ARGUMENT);
    CHECK_THAT(r.error().message(), Catch::Contains("physical range"));
  }
  // The edge of the range is accepted and integrates (three missed periods at once).
  v1::Envelope edge;
  auto* s = edge.mutable_reset()->mutable_state();
  s->set_x(-10.0);
  s->set_xdot(10.0);
  s->set_thetadot(-100.0);
  REQUIRE(c.send(edge).has_observation());
  c.step_voltage(6.0);
  daemon.tick(3 * kDt, 3);
  const Observation& o = daemon.last_observation();
  CHECK(std::isfinite(o.state.x));
  CHECK(std::isfinite(o.state.thetadot));
  CHECK_FALSE(o.flags.fault_latched);
  // Three periods without a new command exceed watchdog.ticks = 2: missed periods count too.
  CHECK(o.flags.watchdog_fired);
  CHECK(o.applied_voltage == 0.0);
  c.step_voltage(6.0, 3 * kDt);
  daemon.tick(4 * kDt, 1);
  CHECK(daemon.last_observation().applied_voltage == 6.0);
  CHECK_FALSE(daemon.last_observation().flags.fault_latched);
}

TEST_CASE("lli: an observe-only client can read everything but never takes the lease", "[security]") {
  const Mode mode = GENERATE(Mode::lockstep, Mode::real_time);
  DaemonConfig config;
  config.mode = mode;
  Daemon daemon(config, std::make_unique<TwinBackend>(TwinConfig{}));
  Client observer{daemon, "observer", Access::observe};
  v1::Envelope reset;
  reset.mutable_reset()->mutable_from_rest();
  const auto r = observer.send(reset);
  REQUIRE(r.has_error());
  CHECK(r.error().code() == v1::ERROR_CODE_PERMISSION_DENIED);
  CHECK_FALSE(daemon.lease_held());
  const auto s = observer.step_voltage(12.0);
  REQUIRE(s.has_error());
  CHECK(s.error().code() == v1::ERROR_CODE_PERMISSION_DENIED);
  v1::Envelope observe, stats, hello;
  observe.mutable_observe();
  stats.mutable_stats_request();
  hello.mutable_hello()->set_client_name("viewer");
  CHECK(observer.send(observe).has_observation());
  CHECK(observer.send(hello).has_info());
  const auto st = observer.send(stats);
  REQUIRE(st.has_stats());
  CHECK(st.stats().permission_denied() == 2);
  // A controller next to it is unaffected.
  Client controller{daemon, "controller"};
  CHECK(controller.send(reset).has_observation());
  CHECK(daemon.lease_holder() == "controller");
  CHECK(daemon.backend().state() == BackendState::active);
}

TEST_CASE("lli: real time: of several commands within one period the latest wins, and is counted",
          "[watchdog]") {
  Daemon daemon(real_time(), std::make_unique<TwinBackend>(TwinConfig{}));
  Client c{daemon, "fast"};
  v1::Envelope reset;
  reset.mutable_reset()->mutable_from_rest();
  REQUIRE(c.send(reset).has_observation());
  std::int64_t now = 0;
  for (int period = 1; period <= 5; ++period) {
    // 10x the tick rate: ten commands, then the tick. Voltages differ so the winner shows.
    for (int k = 0; k < 10; ++k) {
      const auto r = c.step_voltage(0.5 * k - period, now + k * kDt / 10);
      if (k < 4) CHECK_FALSE(r.has_error());  // deferred: answered by the tick
    }
    now += kDt;
    daemon.tick(now, 1);
    CHECK(daemon.last_observation().applied_voltage == Approx(0.5 * 9 - period));
    daemon.deferred_replies().clear();
  }
  // 9 of each 10 were replaced before any tick applied them; max_pending_replies (16) is not hit.
  CHECK(daemon.stats().commands_superseded == 5 * 9);
}
