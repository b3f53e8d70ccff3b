// The daemon and its service manager (READY, STATUS, the watchdog), a backend's multi-period
// start-up procedure (the rig's homing) served around, and commands from a backend's legacy port
// under the lease and the watchdog. Time is injected: ticks and requests carry it.
#include <catch2/catch.hpp>

#include <sys/socket.h>
#include <sys/un.h>
#include <unistd.h>

#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <string>
#include <vector>

#include "fake_backend.hpp"
#include "pendulum/lli/daemon.hpp"
#include "pendulum/lli/supervisor.hpp"

using namespace pendulum;
using namespace pendulum::lli;
using testing::FakeBackend;
namespace v1 = pendulum::v1;

namespace {

constexpr std::int64_t kDt = 50'000'000;  // ns, FakeBackend's dt
constexpr std::int64_t kWatchdog = 2'000'000'000;

struct RecordingSupervisor final : Supervisor {
  std::vector<std::pair<std::int64_t, std::string>> messages;  // (time of the call, text)
  std::int64_t now = 0;
  std::int64_t watchdog = kWatchdog;
  void notify(std::string_view m) noexcept override { messages.emplace_back(now, std::string(m)); }
  std::int64_t watchdog_ns() const noexcept override { return watchdog; }
  int count(std::string_view what) const {
    int n = 0;
    for (const auto& m : messages) n += m.second.find(what) != std::string::npos;
    return n;
  }
  std::string last_status() const {
    for (auto it = messages.rbegin(); it != messages.rend(); ++it) {
      const auto p = it->second.find("STATUS=");
      if (p != std::string::npos) return it->second.substr(p + 7);
    }
    return {};
  }
};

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
  // The decoded reply, or an empty Envelope if the answer is deferred.
  v1::Envelope send(const v1::Envelope& e, std::int64_t now) {
    v1::Envelope r;
    if (daemon.handle(peer, e.SerializeAsString(), now, reply)) REQUIRE(r.ParseFromString(reply));
    return r;
  }
  v1::Envelope hello(std::int64_t now) {
    auto e = envelope();
    e.mutable_hello()->set_client_name(peer);
    return send(e, now);
  }
  v1::Envelope observe(std::int64_t now) {
    auto e = envelope();
    e.mutable_observe();
    return send(e, now);
  }
  v1::Envelope stats(std::int64_t now) {
    auto e = envelope();
    e.mutable_stats_request();
    return send(e, now);
  }
  v1::Envelope reset(std::int64_t now) {
    auto e = envelope();
    e.mutable_reset()->mutable_from_rest();
    return send(e, now);
  }
  v1::Envelope step(double volts, std::int64_t now) {
    auto e = envelope();
    e.mutable_step()->set_voltage(volts);
    return send(e, now);
  }
};

DaemonConfig real_time() {
  DaemonConfig c;
  c.mode = Mode::real_time;
  c.lease_timeout_ns = 1'000'000'000;
  return c;
}

}  // namespace

TEST_CASE("lli: watchdog: WATCHDOG=1 only while ticks progress in real time, every watchdog/4",
          "[daemon][supervisor]") {
  RecordingSupervisor sup;
  Daemon d(real_time(), std::make_unique<FakeBackend>(true));
  d.set_supervisor(&sup);
  std::int64_t now = 0;
  for (int k = 0; k < 80; ++k) {  // 4 s of ticks
    sup.now = now += kDt;
    d.tick(now, 1);
  }
  CHECK(d.ready());
  CHECK(sup.count("READY=1") == 1);
  const int pings = sup.count("WATCHDOG=1");
  CHECK(pings >= 8);  // every 0.5 s over 4 s
  CHECK(pings <= 9);
  std::int64_t previous = -kWatchdog;
  for (const auto& [t, m] : sup.messages)
    if (m == "WATCHDOG=1") {
      CHECK(t - previous >= kWatchdog / 4);
      previous = t;
    }
  // The loop stalls between ticks (requests still arrive, e.g. a flood starving the ticks): no
  // ping, so systemd's watchdog fires.
  Client c{d, "observer"};
  for (int k = 0; k < 100; ++k) REQUIRE(c.observe(sup.now = now += kDt).has_observation());
  CHECK(sup.count("WATCHDOG=1") == pings);
  d.tick(sup.now = now += kDt, 100);  // the loop comes back: pinging again
  CHECK(sup.count("WATCHDOG=1") == pings + 1);
}

TEST_CASE("lli: watchdog: in lockstep requests and idle turns of the loop are the progress",
          "[daemon][supervisor]") {
  RecordingSupervisor sup;
  Daemon d(DaemonConfig{}, std::make_unique<FakeBackend>());
  d.set_supervisor(&sup);
  std::int64_t now = 0;
  for (int k = 0; k < 20; ++k) d.expire_lease(sup.now = now += 100'000'000);  // idle, 2 s
  CHECK(d.ready());
  CHECK(sup.count("WATCHDOG=1") == 4);
  Client c{d, "ctl"};
  REQUIRE(c.reset(sup.now = now += 600'000'000).has_observation());
  CHECK(sup.count("WATCHDOG=1") == 5);
  d.expire_lease(sup.now = now += 100'000'000);  // the loop's next turn reports the new lease
  CHECK(sup.count("WATCHDOG=1") == 5);
  CHECK(sup.last_status().find("lease held by client") != std::string::npos);
  // Nothing calls the daemon (a stalled loop): nothing is sent.
  const auto before = sup.messages.size();
  sup.now = now += 10'000'000'000;
  CHECK(sup.messages.size() == before);
}

TEST_CASE("lli: STATUS says what the daemon does, on every change, READY after the start-up procedure",
          "[daemon][supervisor]") {
  RecordingSupervisor sup;
  auto backend = std::make_unique<FakeBackend>(true);
  backend->startup_periods = 40;  // 2 s of "homing"
  FakeBackend& fake = *backend;
  Daemon d(real_time(), std::move(backend));
  d.set_supervisor(&sup);
  CHECK(d.resetting());
  std::int64_t now = 0;
  for (int k = 0; k < 20; ++k) d.tick(sup.now = now += kDt, 1);
  CHECK_FALSE(d.ready());
  CHECK(sup.count("READY=1") == 0);
  CHECK(sup.last_status() == "homing: fake");
  CHECK(sup.count("EXTEND_TIMEOUT_USEC=") >= 2);  // start-up progress keeps systemd waiting
  const auto statuses = sup.count("STATUS=");
  for (int k = 0; k < 10; ++k) d.tick(sup.now = now += kDt, 1);
  CHECK(sup.count("STATUS=") == statuses);  // no change, no message
  for (int k = 0; k < 16; ++k) d.tick(sup.now = now += kDt, 1);
  CHECK(d.ready());
  CHECK(sup.count("READY=1") == 1);
  CHECK(sup.last_status() == "serving rig (real_time); lease free");

  Client c{d, "ctl"};
  REQUIRE(c.hello(now).has_info());
  CHECK_FALSE(c.reset(now).has_error());
  d.tick(sup.now = now += kDt, 1);  // the reset was immediate (no reset_periods)
  CHECK(sup.last_status() == "serving rig (real_time); lease held by 'ctl'");
  fake.fault_next_read = true;
  d.tick(sup.now = now += kDt, 1);
  CHECK(sup.last_status().rfind("fault: limit switch", 0) == 0);
  d.shutdown();
  CHECK(sup.messages.back().second.rfind("STOPPING=1", 0) == 0);
}

TEST_CASE("lli: during the start-up procedure the daemon serves within a period, the Reset is answered "
          "when it ends, competing requests get UNAVAILABLE", "[daemon][reset]") {
  auto backend = std::make_unique<FakeBackend>(true);
  backend->startup_periods = 100;
  Daemon d(real_time(), std::move(backend));
  Client a{d, "a"}, b{d, "b"};
  std::int64_t now = 0;
  d.tick(now += kDt, 1);
  // Observers are answered at once, and see what happens.
  REQUIRE(a.hello(now).has_info());
  const auto obs = a.observe(now);
  REQUIRE(obs.has_observation());
  CHECK(obs.observation().flags().resetting());
  REQUIRE(a.stats(now).has_stats());
  std::string telemetry;
  REQUIRE(d.take_telemetry(telemetry));
  v1::Envelope t;
  REQUIRE(t.ParseFromString(telemetry));
  CHECK(t.observation().flags().resetting());
  // A from-rest reset waits for the procedure (and takes the lease)...
  const auto first_reset_id = a.id;
  const auto deferred = a.reset(now);
  CHECK(deferred.body_case() == v1::Envelope::BODY_NOT_SET);
  CHECK(d.lease_held());
  // ...anything competing with it is refused.
  auto again = a.reset(now);
  REQUIRE(again.has_error());
  CHECK(again.error().code() == v1::ERROR_CODE_UNAVAILABLE);
  CHECK_THAT(again.error().message(), Catch::Contains("homing: fake"));
  auto step = a.step(1.0, now);
  REQUIRE(step.has_error());
  CHECK(step.error().code() == v1::ERROR_CODE_UNAVAILABLE);
  auto other = b.reset(now);
  REQUIRE(other.has_error());
  CHECK(other.error().code() == v1::ERROR_CODE_BUSY);
  // The reply comes with the tick that ends the procedure, and not before; the lease survives
  // the 5 s procedure although lease.timeout is 1 s (its holder is waiting for us).
  int ticks = 1;
  bool answered = false;
  while (!answered && ticks < 200) {
    d.tick(now += kDt, 1);
    ++ticks;
    for (const auto& r : d.deferred_replies()) {
      v1::Envelope e;
      REQUIRE(e.ParseFromString(r.bytes));
      CHECK(r.peer == "a");
      CHECK(e.request_id() == first_reset_id);
      REQUIRE(e.has_observation());
      CHECK_FALSE(e.observation().flags().resetting());
      answered = true;
    }
    d.deferred_replies().clear();
    if (!answered) {
      REQUIRE(a.observe(now).observation().flags().resetting());
    }
  }
  CHECK(answered);
  CHECK(ticks == 101);  // 100 periods of procedure, then the first state after it
  CHECK(d.lease_held());
  CHECK(a.step(1.0, now).body_case() == v1::Envelope::BODY_NOT_SET);  // a real-time step: deferred
}

TEST_CASE("lli: legacy-port commands are one more controller: lease when free, refused when held, "
          "watchdog", "[daemon][lease][legacy]") {
  auto backend = std::make_unique<FakeBackend>(true);
  FakeBackend& fake = *backend;
  Daemon d(real_time(), std::move(backend));
  std::int64_t now = 0;
  d.tick(now += kDt, 1);
  // A protocol client holds the lease: the legacy command does not move the motor.
  Client c{d, "ctl"};
  REQUIRE(c.reset(now).has_observation());
  fake.external = {1, 6.0};
  d.tick(now += kDt, 1);
  CHECK(fake.held == 0.0);
  CHECK(d.stats().external_ignored == 1);
  // Free lease: the legacy client takes it, its command applies, the watchdog ends it.
  v1::Envelope rel = c.envelope();
  rel.mutable_release();
  c.send(rel, now);
  REQUIRE_FALSE(d.lease_held());
  fake.external = {2, 6.0};
  d.tick(now += kDt, 1);
  CHECK(d.lease_held());
  CHECK(fake.held == 6.0);
  d.tick(now += kDt, 1);
  CHECK(fake.held == 6.0);
  d.tick(now += kDt, 1);  // watchdog.ticks = 2 without a new command
  CHECK(fake.held == 0.0);
  CHECK(d.last_observation().flags.watchdog_fired);
  // Meanwhile other clients are refused the lease...
  Client o{d, "other"};
  auto r = o.reset(now);
  REQUIRE(r.has_error());
  CHECK(r.error().code() == v1::ERROR_CODE_BUSY);
  CHECK_THAT(r.error().message(), Catch::Contains("pendule_pi legacy port"));
  // ...until the silent legacy client's lease times out (1 s).
  for (int k = 0; k < 25; ++k) d.tick(now += kDt, 1);
  CHECK_FALSE(d.lease_held());
  REQUIRE(o.reset(now).has_observation());
}

TEST_CASE("lli: SystemdNotifier speaks sd_notify's protocol on $NOTIFY_SOCKET, without blocking",
          "[supervisor]") {
  const auto dir = std::filesystem::temp_directory_path() /
                   ("pendulum-notify-" + std::to_string(::getpid()));
  std::filesystem::create_directories(dir);
  const std::string path = (dir / "notify").string();
  const int fd = ::socket(AF_UNIX, SOCK_DGRAM | SOCK_CLOEXEC, 0);
  REQUIRE(fd >= 0);
  sockaddr_un a{};
  a.sun_family = AF_UNIX;
  std::snprintf(a.sun_path, sizeof a.sun_path, "%s", path.c_str());
  REQUIRE(::bind(fd, reinterpret_cast<sockaddr*>(&a), sizeof a) == 0);
  timeval tv{1, 0};
  ::setsockopt(fd, SOL_SOCKET, SO_RCVTIMEO, &tv, sizeof tv);
  auto receive = [&] {
    char buf[512];
    const ssize_t n = ::recv(fd, buf, sizeof buf, 0);
    return n > 0 ? std::string(buf, std::size_t(n)) : std::string();
  };

  ::setenv("NOTIFY_SOCKET", path.c_str(), 1);
  ::setenv("WATCHDOG_USEC", "2000000", 1);
  ::setenv("WATCHDOG_PID", std::to_string(::getpid()).c_str(), 1);
  {
    SystemdNotifier n;
    REQUIRE(n.enabled());
    CHECK(n.watchdog_ns() == kWatchdog);
    // Through the daemon: READY with the status at the first tick, then the watchdog.
    Daemon d(real_time(), std::make_unique<FakeBackend>(true));
    d.set_supervisor(&n);
    d.tick(kDt, 1);
    CHECK(receive() == "READY=1\nSTATUS=serving rig (real_time); lease free");
    CHECK(receive() == "WATCHDOG=1");
    // Nobody reads: once the socket's queue is full messages are lost, the caller never waits.
    for (int k = 0; k < 100000; ++k) n.notify("WATCHDOG=1");
    CHECK(n.failed_sends() > 0);
  }
  ::setenv("WATCHDOG_PID", "1", 1);  // the watchdog is someone else's
  CHECK(SystemdNotifier().watchdog_ns() == 0);
  ::unsetenv("NOTIFY_SOCKET");
  ::unsetenv("WATCHDOG_USEC");
  ::unsetenv("WATCHDOG_PID");
  SystemdNotifier off;
  CHECK_FALSE(off.enabled());
  off.notify("READY=1");  // does nothing, and says nothing
  ::close(fd);
  std::filesystem::remove_all(dir);
}
