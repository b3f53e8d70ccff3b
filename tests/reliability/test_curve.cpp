// CURVE between two processes: the real pendulum-lli with a ZAP allow-list, driven by the agents'
// C++ client (agents/env). Allowed controller keys drive the twin, observe-only keys never take the
// lease, unknown keys and plain clients are refused at the handshake, and plain TCP does not
// listen off loopback unless the configuration says so.
#include <catch2/catch.hpp>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>

#include <zmq.hpp>

#include "daemon_process.hpp"
#include "pendulum/env/lli_client.hpp"
#include "pendulum/env/make_environment.hpp"
#include "pendulum/v1/lli.pb.h"

using namespace pendulum;
using pendulum::lli::testing::DaemonProcess;
namespace fs = std::filesystem;

namespace {

const std::string kSim = std::string(PENDULUM_SOURCE_ROOT) + "/config/lli-sim.yaml";

struct Keys {
  fs::path dir;
  Keys() {
    dir = fs::temp_directory_path() / ("pendulum-curve-" + std::to_string(::getpid()));
    fs::remove_all(dir);
    fs::create_directories(dir);
    for (const char* who : {"server", "alice", "bob", "mallory"}) {
      const std::string cmd = std::string(PENDULUM_LLI_BIN) + " keygen " + (dir / who).string() + " >/dev/null";
      REQUIRE(std::system(cmd.c_str()) == 0);
    }
    // alice controls, bob only observes; mallory has a valid key pair nobody listed.
    std::ofstream(dir / "controllers.txt") << "# controller keys\n" << read(dir / "alice.pub");
    std::ofstream(dir / "observers.txt") << read(dir / "bob.pub");
  }
  ~Keys() { fs::remove_all(dir); }
  static std::string read(const fs::path& f) {
    std::ifstream in(f);
    std::stringstream s;
    s << in.rdbuf();
    return s.str();
  }
  std::vector<std::string> daemon_args() const {
    return {"--set", "security.curve=true",
            "--set", "security.server_key_file=" + (dir / "server.key").string(),
            "--set", "security.controller_keys_file=" + (dir / "controllers.txt").string(),
            "--set", "security.observer_keys_file=" + (dir / "observers.txt").string()};
  }
  env::CurveKeys of(const char* who) const {
    return env::CurveKeys::from_files((dir / "server.pub").string(), (dir / (std::string(who) + ".key")).string());
  }
};

// Runs pendulum-lli to completion (it must refuse to start) or for `seconds`: exit code, output.
std::pair<int, std::string> run_refused(const std::string& args, int seconds = 20) {
  const fs::path out = fs::temp_directory_path() / ("pendulum-curve-out-" + std::to_string(::getpid()));
  const std::string cmd = "timeout " + std::to_string(seconds) + " " + std::string(PENDULUM_LLI_BIN) + " --config " + kSim + " " + args +
                          " >" + out.string() + " 2>&1";
  const int status = std::system(cmd.c_str());
  const std::string text = Keys::read(out);
  fs::remove(out);
  return {WIFEXITED(status) ? WEXITSTATUS(status) : -1, text};
}

}  // namespace

TEST_CASE("reliability: CURVE: an allowed controller key drives the twin and observers see the telemetry",
          "[curve]") {
  Keys keys;
  DaemonProcess daemon(kSim, keys.daemon_args());
  env::LliClient alice(daemon.control, 3000, "alice", keys.of("alice"));
  const auto info = alice.hello();
  CHECK(info.dt() == Approx(0.05));
  env::LliObserver alice_view(daemon.telemetry, keys.of("alice"));
  env::LliObserver bob_view(daemon.telemetry, keys.of("bob"));
  alice.reset_from_rest();
  bool seen_a = false, seen_b = false;
  for (int k = 0; k < 200 && !(seen_a && seen_b); ++k) {  // subscriptions take a moment
    CHECK(alice.step(2).applied_voltage() == 12.0);
    if (!seen_a) seen_a = alice_view.next(5) != nullptr;
    if (!seen_b) seen_b = bob_view.next(5) != nullptr;
  }
  CHECK(seen_a);
  CHECK(seen_b);
  CHECK(daemon.stop() == 0);
}

TEST_CASE("reliability: CURVE: an observe-only key reads but cannot take the lease", "[curve]") {
  Keys keys;
  DaemonProcess daemon(kSim, keys.daemon_args());
  env::LliClient bob(daemon.control, 3000, "bob", keys.of("bob"));
  CHECK(bob.hello().dt() == Approx(0.05));
  CHECK(bob.observe().applied_voltage() == 0.0);
  try {
    bob.reset_from_rest();
    FAIL("an observe-only key took the lease");
  } catch (const env::LliError& e) {
    CHECK(e.code_name() == "ERROR_CODE_PERMISSION_DENIED");
  }
  CHECK_THROWS_AS(bob.step(2), env::LliError);
  CHECK(bob.stats().permission_denied() == 2);
  // The controller is not blocked by it.
  env::LliClient alice(daemon.control, 3000, "alice", keys.of("alice"));
  alice.reset_from_rest();
  CHECK(alice.step(0).applied_voltage() == -12.0);
  CHECK(daemon.stop() == 0);
}

TEST_CASE("reliability: CURVE: unknown keys and plain clients are refused at the handshake", "[curve]") {
  Keys keys;
  DaemonProcess daemon(kSim, keys.daemon_args());
  const auto refused = [&](env::CurveKeys k, const char* what) {
    INFO(what);
    env::LliClient c(daemon.control, 3000, what, std::move(k));
    try {
      c.hello();
      FAIL("the daemon answered");
    } catch (const env::LliError& e) {
      // A refused key is reported as such, not as a timeout; a plain client may see either.
      CHECK((e.code_name() == "AUTH_FAILED" || e.code_name() == "TIMEOUT"));
      if (std::string(what) == "mallory") CHECK(e.code_name() == "AUTH_FAILED");
    }
  };
  refused(keys.of("mallory"), "mallory");
  refused(env::CurveKeys{}, "plain");
  env::CurveKeys wrong_server = keys.of("alice");
  wrong_server.server_public_key = keys.of("mallory").public_key;  // a man in the middle's key
  refused(wrong_server, "wrong server key");
  // None of them reached the daemon's request handling; alice still can.
  env::LliClient alice(daemon.control, 3000, "alice", keys.of("alice"));
  CHECK(alice.stats().requests() == 1);
  CHECK(daemon.stop() == 0);
}

TEST_CASE("reliability: CURVE: agents pick the keys up from PENDULUM_LLI_SERVER_KEY / PENDULUM_LLI_CLIENT_KEY",
          "[curve]") {
  Keys keys;
  DaemonProcess daemon(kSim, keys.daemon_args());
  ::setenv("PENDULUM_LLI_SERVER_KEY", (keys.dir / "server.pub").c_str(), 1);
  ::setenv("PENDULUM_LLI_CLIENT_KEY", (keys.dir / "alice.key").c_str(), 1);
  env::EnvironmentSpec spec;
  spec.endpoint = daemon.control;
  auto e = env::make_environment(spec);  // the same call the agents make for --env tcp://...
  e->reset();
  const auto t = e->step(2);
  CHECK(t.applied_voltage == 12.0);
  ::setenv("PENDULUM_LLI_CLIENT_KEY", "", 1);
  CHECK_THROWS_WITH(env::CurveKeys::from_environment(), Catch::Contains("set both"));
  ::unsetenv("PENDULUM_LLI_SERVER_KEY");
  ::unsetenv("PENDULUM_LLI_CLIENT_KEY");
  e.reset();
  CHECK(daemon.stop() == 0);
}

TEST_CASE("reliability: plain TCP listens only on loopback unless allow_insecure_network, and bad key files are refused",
          "[curve]") {
  // "lo" is an interface name, so the rule (which reads the address) treats it as non-loopback
  // while the socket, if bound, would still only be reachable from this machine.
  auto [rc, out] = run_refused("--control 'tcp://lo:*' --telemetry 'tcp://127.0.0.1:*'");
  CHECK(rc == 2);
  CHECK_THAT(out, Catch::Contains("control.endpoint") && Catch::Contains("not loopback"));
  std::tie(rc, out) = run_refused("--control 'tcp://127.0.0.1:*' --telemetry 'tcp://lo:*'");
  CHECK(rc == 2);
  CHECK_THAT(out, Catch::Contains("telemetry.endpoint"));
  std::tie(rc, out) = run_refused("--set security.curve=true --control 'tcp://127.0.0.1:*'");
  CHECK(rc == 2);
  CHECK_THAT(out, Catch::Contains("security.server_key_file") && Catch::Contains("required"));

  Keys keys;
  fs::permissions(keys.dir / "server.key", fs::perms::others_read, fs::perm_options::add);
  std::string args;
  for (const auto& a : keys.daemon_args()) args += " '" + a + "'";
  std::tie(rc, out) = run_refused(args + " --control 'tcp://127.0.0.1:*' --telemetry 'tcp://127.0.0.1:*'");
  CHECK(rc == 2);
  CHECK_THAT(out, Catch::Contains("server.key") && Catch::Contains("readable by others"));

  // Allowed explicitly: it serves (until `timeout` stops it) and says INSECURE in the log.
  const fs::path ready = keys.dir / "ready";
  std::tie(rc, out) = run_refused("--control 'tcp://lo:*' --telemetry 'tcp://127.0.0.1:*' --set "
                                  "security.allow_insecure_network=true --ready-file " +
                                  ready.string(), 3);
  CHECK(rc == 124);  // still serving when timeout(1) stopped it
  CHECK_THAT(out, Catch::Contains("INSECURE") && Catch::Contains("tcp://lo:"));
  CHECK_THAT(Keys::read(ready), Catch::Contains("control_endpoint=tcp://127.0.0.1:"));
}

namespace {
int free_port_pair() {
  // Two consecutive free ports on loopback, found by binding port 0.
  for (int attempt = 0; attempt < 50; ++attempt) {
    zmq::context_t ctx(1);
    zmq::socket_t a(ctx, zmq::socket_type::pair), b(ctx, zmq::socket_type::pair);
    a.set(zmq::sockopt::linger, 0);
    b.set(zmq::sockopt::linger, 0);
    a.bind("tcp://127.0.0.1:*");
    const std::string ep = a.get(zmq::sockopt::last_endpoint);
    const int port = std::stoi(ep.substr(ep.rfind(':') + 1));
    try {
      b.bind("tcp://127.0.0.1:" + std::to_string(port + 1));
      return port;
    } catch (const zmq::error_t&) {
    }
  }
  throw std::runtime_error("no two consecutive free ports");
}
}  // namespace

TEST_CASE("reliability: the C++ client reports a dead daemon as TIMEOUT, and after a restart reconnect() and a "
          "reset carry on", "[restart]") {
  const int port = free_port_pair();
  const std::string endpoint = "tcp://127.0.0.1:" + std::to_string(port);
  auto daemon = std::make_unique<DaemonProcess>(kSim, std::vector<std::string>{}, endpoint);
  env::LliClient c(daemon->control, 500, "restart", env::CurveKeys{});
  c.reset_from_rest();
  for (int k = 0; k < 20; ++k) c.step(2);
  CHECK(c.holds_lease());
  daemon.reset();  // SIGKILL
  try {
    c.step(2);
    FAIL("a dead daemon answered");
  } catch (const env::LliError& e) {
    CHECK(e.code_name() == "TIMEOUT");
    CHECK_THAT(e.what(), Catch::Contains(endpoint) && Catch::Contains("is the daemon running"));
  }
  daemon = std::make_unique<DaemonProcess>(kSim, std::vector<std::string>{}, endpoint);
  c.reconnect();
  CHECK_FALSE(c.holds_lease());
  // The new daemon knows nothing of the old episode: stepping on would be refused ...
  try {
    c.step(2);
    FAIL("a step without reset was applied after the restart");
  } catch (const env::LliError& e) {
    CHECK(e.code_name() == "ERROR_CODE_NOT_LEASE_HOLDER");
  }
  // ... a reset starts a fresh one.
  CHECK(c.reset_from_rest().sequence() == 0);
  CHECK(c.step(2).applied_voltage() == 12.0);
  CHECK(daemon->stop() == 0);
}
