// What a hostile client can do to the daemon, tested without timing: the connection table that
// ties the lease to a connection (every interleaving of monitor events and requests), the log
// that stays quiet under a loop of Hellos, start states that are refused naming the field, and
// the telemetry publisher's bounds (queue, subscriptions) against real sockets, judged by counts.
#include <catch2/catch.hpp>
#include <spdlog/sinks/ostream_sink.h>
#include <spdlog/spdlog.h>

#include <chrono>
#include <sstream>
#include <thread>

#include "pendulum/lli/daemon.hpp"
#include "pendulum/lli/server.hpp"
#include "pendulum/lli/telemetry.hpp"
#include "pendulum/lli/twin.hpp"

using namespace pendulum;
using namespace pendulum::lli;
namespace v1 = pendulum::v1;

namespace {

// libzmq's own routing ids: 0x00 + a 32-bit counter, big endian.
std::string router_id(std::uint32_t n) {
  std::string s(5, '\0');
  for (int i = 0; i < 4; ++i) s[4 - i] = char((n >> (8 * i)) & 0xff);
  return s;
}

std::string request(std::uint64_t id, const std::function<void(v1::Envelope&)>& fill) {
  v1::Envelope e;
  e.set_protocol_version(1);
  e.set_request_id(id);
  fill(e);
  return e.SerializeAsString();
}

v1::Envelope send(Daemon& d, const std::string& peer, const std::string& bytes, std::int64_t now = 0) {
  std::string reply;
  v1::Envelope r;
  if (d.handle(peer, bytes, now, reply)) REQUIRE(r.ParseFromString(reply));
  return r;
}

// Captures the daemon's log lines.
struct LogCapture {
  std::ostringstream out;
  std::shared_ptr<spdlog::logger> previous = spdlog::default_logger();
  LogCapture() {
    auto sink = std::make_shared<spdlog::sinks::ostream_sink_mt>(out);
    auto logger = std::make_shared<spdlog::logger>("capture", sink);
    logger->set_level(spdlog::level::info);
    spdlog::set_default_logger(logger);
  }
  ~LogCapture() { spdlog::set_default_logger(previous); }
  std::size_t count(const std::string& what) const {
    const std::string s = out.str();
    std::size_t n = 0;
    for (auto p = s.find(what); p != std::string::npos; p = s.find(what, p + 1)) ++n;
    return n;
  }
};

}  // namespace

TEST_CASE("lli: connections: a disconnect read after a newcomer's request on the same descriptor "
          "ends the closed client's lease, not the newcomer's",
          "[hostile][lease]") {
  // The defect: the old table mapped descriptor -> last routing id seen on it, so the newcomer's
  // request re-pointed fd 7 at itself and the late DISCONNECTED(7) was applied to it.
  ConnectionTable t;
  std::vector<std::string> closed;
  const std::string a = router_id(1), b = router_id(2);
  t.accepted(7, closed);
  REQUIRE(t.bind(7, a, closed));
  CHECK(t.bound(7, a));
  // a closes; b gets fd 7; b's request is read before the monitor is drained. The server sees
  // b unbound, drains the monitor (DISCONNECTED 7, ACCEPTED 7), then binds.
  CHECK_FALSE(t.bound(7, b));
  t.disconnected(7, closed);
  REQUIRE(closed == std::vector<std::string>{a});
  closed.clear();
  t.accepted(7, closed);
  CHECK(closed.empty());
  REQUIRE(t.bind(7, b, closed));
  CHECK(closed.empty());
  // b's own disconnect later ends b only.
  t.disconnected(7, closed);
  CHECK(closed == std::vector<std::string>{b});
}

TEST_CASE("lli: connections: requests still queued from a closed connection are stale", "[hostile][lease]") {
  ConnectionTable t;
  std::vector<std::string> closed;
  const std::string a = router_id(10), b = router_id(11);
  t.accepted(5, closed);
  REQUIRE(t.bind(5, a, closed));
  t.disconnected(5, closed);
  closed.clear();
  // fd 5 not reused yet: a's late request belongs to no open connection.
  CHECK_FALSE(t.bind(5, a, closed));
  // fd 5 reused by b: a's late request (an older routing id) is still stale, b's is live.
  t.accepted(5, closed);
  CHECK_FALSE(t.bind(5, a, closed));
  CHECK(t.bind(5, b, closed));
  CHECK(closed.empty());
}

TEST_CASE("lli: connections: a closed client's unread request bound to the newcomer's connection is "
          "ended as soon as the newcomer speaks",
          "[hostile][lease]") {
  // a never spoke before closing, so its DISCONNECTED named nobody; its late request is then
  // bound to b's connection on the same fd. b's first request (a newer routing id) ends it.
  ConnectionTable t;
  std::vector<std::string> closed;
  const std::string a = router_id(20), b = router_id(21);
  t.accepted(9, closed);
  t.disconnected(9, closed);
  t.accepted(9, closed);
  REQUIRE(t.bind(9, a, closed));
  REQUIRE(t.bind(9, b, closed));
  CHECK(closed == std::vector<std::string>{a});
  closed.clear();
  CHECK_FALSE(t.bind(9, a, closed));  // and a stays dead
  CHECK(t.bound(9, b));
}

TEST_CASE("lli: connections: a client-chosen routing id may come back on a new connection",
          "[hostile][lease]") {
  ConnectionTable t;
  std::vector<std::string> closed;
  t.accepted(4, closed);
  REQUIRE(t.bind(4, "agent-1", closed));
  t.disconnected(4, closed);
  CHECK(closed == std::vector<std::string>{"agent-1"});
  closed.clear();
  t.accepted(6, closed);
  CHECK(t.bind(6, "agent-1", closed));
  CHECK(t.open_connections() == 1);
}

TEST_CASE("lli: the lease follows the connection table: the newcomer on a reused descriptor takes a "
          "free lease",
          "[hostile][lease]") {
  // The daemon side of the scenario above: a's disconnect ends a's lease, b may reset.
  DaemonConfig c;
  c.lease_timeout_ns = 30'000'000'000;
  Daemon d(c, std::make_unique<TwinBackend>(TwinConfig{}));
  const std::string a = router_id(1), b = router_id(2);
  REQUIRE_FALSE(send(d, a, request(1, [](auto& e) { e.mutable_reset()->mutable_from_rest(); })).has_error());
  ConnectionTable t;
  std::vector<std::string> closed;
  t.accepted(7, closed);
  REQUIRE(t.bind(7, a, closed));
  t.disconnected(7, closed);
  t.accepted(7, closed);
  REQUIRE(t.bind(7, b, closed));
  for (const auto& p : closed) d.peer_disconnected(p);
  const auto r = send(d, b, request(1, [](auto& e) { e.mutable_reset()->mutable_from_rest(); }));
  CHECK_FALSE(r.has_error());
  CHECK(d.lease_holder() == b);
}

TEST_CASE("lli: a loop of Hellos with an empty or overlong name logs one line per connection",
          "[hostile][log]") {
  LogCapture log;
  Daemon d(DaemonConfig{}, std::make_unique<TwinBackend>(TwinConfig{}));
  const std::string overlong(200, 'n');
  std::uint64_t id = 1;
  for (int i = 0; i < 1000; ++i) {
    send(d, "empty", request(id, [](auto& e) { e.mutable_hello(); }), i);
    send(d, "long", request(id, [&](auto& e) { e.mutable_hello()->set_client_name(overlong); }), i);
    ++id;
  }
  CHECK(log.count("connected") == 2);
  // A name cannot forge log lines.
  send(d, "forger", request(1, [](auto& e) { e.mutable_hello()->set_client_name("x\nERROR fake"); }));
  CHECK(log.count("\nERROR fake") == 0);
}

TEST_CASE("lli: a churn of connecting clients is logged at a bounded rate (injected time)", "[hostile][log]") {
  LogCapture log;
  Daemon d(DaemonConfig{}, std::make_unique<TwinBackend>(TwinConfig{}));
  for (int i = 0; i < 1000; ++i) {
    const std::string peer = std::to_string(1000 + i);  // (GCC 12 warns wrongly on "p" + ...)
    send(d, peer, request(1, [](auto& e) { e.mutable_hello()->set_client_name("churn"); }),
         std::int64_t(i) * 1'000'000);  // 1000 clients in 1 s
    d.peer_disconnected(peer);
  }
  // A burst of 20 lines, then at most one per second of injected time.
  CHECK(log.count("'churn'") <= 22);
  CHECK(log.count("'churn'") >= 20);
}

TEST_CASE("lli: reset: absurd or non-finite start states are refused naming the field", "[hostile][input]") {
  Daemon d(DaemonConfig{}, std::make_unique<TwinBackend>(TwinConfig{}));
  std::uint64_t id = 1;
  const auto reset_to = [&](double x, double xdot, double theta, double thetadot) {
    return send(d, "a", request(id++, [&](auto& e) {
                  auto* s = e.mutable_reset()->mutable_state();
                  s->set_x(x);
                  s->set_xdot(xdot);
                  s->set_theta(theta);
                  s->set_thetadot(thetadot);
                }));
  };
  for (const auto& [theta, field] : {std::pair{1e300, "theta ="}, std::pair{-1e300, "theta ="},
                                     std::pair{1001.0, "theta ="},
                                     std::pair{std::numeric_limits<double>::infinity(), "theta is not finite"},
                                     std::pair{std::nan(""), "theta is not finite"}}) {
    INFO("theta " << theta);
    const auto r = reset_to(0, 0, theta, 0);
    REQUIRE(r.has_error());
    CHECK(r.error().code() == v1::ERROR_CODE_INVALID_ARGUMENT);
    CHECK_THAT(r.error().message(), Catch::Contains(field));
  }
  const auto nan_x = reset_to(std::nan(""), 0, 0, 0);
  REQUIRE(nan_x.has_error());
  CHECK_THAT(nan_x.error().message(), Catch::Contains("x is not finite"));
  // Several turns are fine and wrapped.
  const auto ok = reset_to(0, 0, 3 * M_PI + 0.25, 0);
  REQUIRE(ok.has_observation());
  CHECK(ok.observation().state().theta() == Approx(-M_PI + 0.25).margin(1e-12));
}

TEST_CASE("lli: telemetry: a full queue drops and counts, never blocks the caller", "[hostile][telemetry]") {
  zmq::context_t ctx(1);
  TelemetryPublisher pub(ctx, "inproc://hostile-queue", SecuritySettings{});
  // Far more than the queue holds, faster than the thread drains: some must be dropped, and
  // published + dropped accounts for every one.
  const std::string sample(100, 'o');
  std::uint64_t accepted = 0;
  for (int i = 0; i < 100000; ++i) accepted += pub.publish(sample);
  CHECK(pub.publish(std::string(TelemetryPublisher::kSlotBytes + 1, 'x')) == false);
  for (int i = 0; i < 200 && pub.published() < accepted; ++i)
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  CHECK(pub.published() == accepted);
  CHECK(pub.dropped() == 100000 - accepted + 1);
}

TEST_CASE("lli: telemetry: too many distinct subscriptions restart the socket and subscribers come back",
          "[hostile][telemetry]") {
  zmq::context_t ctx(1);
  TelemetryLimits limits;
  limits.max_subscriptions = 50;
  TelemetryPublisher pub(ctx, "tcp://127.0.0.1:*", SecuritySettings{}, limits);
  zmq::socket_t honest(ctx, zmq::socket_type::sub);
  honest.set(zmq::sockopt::subscribe, "");
  honest.set(zmq::sockopt::reconnect_ivl, 20);
  honest.connect(pub.endpoint());
  zmq::socket_t hostile(ctx, zmq::socket_type::sub);
  hostile.connect(pub.endpoint());
  for (int i = 0; i < 2000; ++i) hostile.set(zmq::sockopt::subscribe, "topic-" + std::to_string(i));
  for (int i = 0; i < 500 && pub.restarts() == 0; ++i)
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  CHECK(pub.restarts() >= 1);
  CHECK(pub.subscriptions() <= 2000);
  // The honest subscriber reconnects by itself and receives again.
  zmq::message_t m;
  honest.set(zmq::sockopt::rcvtimeo, 20);
  bool got = false;
  for (int i = 0; i < 500 && !got; ++i) {
    pub.publish("sample");
    got = bool(honest.recv(m));
  }
  CHECK(got);
}

TEST_CASE("lli: telemetry: an oversized subscription closes that connection, nothing is allocated for it",
          "[hostile][telemetry]") {
  zmq::context_t ctx(1);
  TelemetryPublisher pub(ctx, "tcp://127.0.0.1:*", SecuritySettings{});
  // An XSUB that forwards a 1 MB subscription frame without keeping it itself: with
  // ZMQ_ONLY_FIRST_SUBSCRIBE only a first frame would count on this side, but the XPUB reads
  // the second one as a subscription. (A SUB socket given a 1 MB topic overflows its own stack
  // in libzmq's recursive trie when it is closed.)
  zmq::socket_t hostile(ctx, zmq::socket_type::xsub);
  const int only_first = 1;
  REQUIRE(zmq_setsockopt(hostile.handle(), 108 /* ZMQ_ONLY_FIRST_SUBSCRIBE */, &only_first,
                         sizeof only_first) == 0);
  hostile.connect(pub.endpoint());
  std::string topic(1 << 20, 's');
  topic[0] = 1;
  hostile.send(zmq::str_buffer("\x02"), zmq::send_flags::sndmore);
  hostile.send(zmq::buffer(topic), zmq::send_flags::none);
  zmq::socket_t honest(ctx, zmq::socket_type::sub);
  honest.set(zmq::sockopt::subscribe, "");
  honest.set(zmq::sockopt::rcvtimeo, 20);
  honest.connect(pub.endpoint());
  zmq::message_t m;
  bool got = false;
  for (int i = 0; i < 500 && !got; ++i) {
    pub.publish("sample");
    got = bool(honest.recv(m));
  }
  CHECK(got);
  CHECK(pub.subscriptions() <= 1);  // the 1 MB topic never reached the trie
}
