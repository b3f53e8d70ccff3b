#include <catch2/catch.hpp>

#include <zmq.hpp>

#include <chrono>
#include <sstream>
#include <thread>

#include "pendulum/lli/hw/legacy_bridge.hpp"

using namespace pendulum::lli::hw;

TEST_CASE("rig: legacy PWM commands: integers and decimals parse - garbage does not", "[legacy]") {
  CHECK(parse_legacy_pwm("120") == 120);
  CHECK(parse_legacy_pwm("  -255\n") == -255);
  CHECK(parse_legacy_pwm("+17") == 17);
  CHECK(parse_legacy_pwm("12.9") == 12);  // truncated, as std::stoi did
  CHECK_FALSE(parse_legacy_pwm("").has_value());
  CHECK_FALSE(parse_legacy_pwm("abc").has_value());  // the original crashed here
  CHECK_FALSE(parse_legacy_pwm("12 13").has_value());
  CHECK_FALSE(parse_legacy_pwm("nan").has_value());
  CHECK_FALSE(parse_legacy_pwm("1e300").has_value());
}

TEST_CASE("rig: legacy state text is 't x theta xdot thetadot'", "[legacy]") {
  std::string out;
  format_legacy_state(1.5, {0.1, -0.2, 3.0, 4.25}, out);
  CHECK(out == "1.500000 0.100000 3.000000 -0.200000 4.250000");
}

namespace {
int free_port_base() {
  // Distinct per process so parallel test runs do not collide.
  return 20000 + static_cast<int>(::getpid() % 20000);
}
}  // namespace

TEST_CASE("rig: a pendule_pi-style client gets the state and drives the command", "[legacy]") {
  zmq::context_t ctx(1);
  LegacyBridgeConfig cfg;
  cfg.enabled = true;
  cfg.state_port = free_port_base();
  cfg.command_port = cfg.state_port + 1;
  DutyMapConfig map;
  LegacyBridge bridge(ctx, cfg, map);

  // The authors' client: SUB (conflated) connected to 10001, PUB connected to 10002.
  zmq::socket_t sub(ctx, zmq::socket_type::sub), pub(ctx, zmq::socket_type::pub);
  sub.set(zmq::sockopt::conflate, 1);
  sub.set(zmq::sockopt::subscribe, "");
  sub.set(zmq::sockopt::rcvtimeo, 50);
  sub.set(zmq::sockopt::linger, 0);
  pub.set(zmq::sockopt::linger, 0);
  sub.connect(bridge.state_endpoint());
  pub.connect(bridge.command_endpoint());

  // PUB/SUB drop messages until connected, so both sides retry for a bounded time.
  std::string got;
  double volts = 0.0;
  std::int64_t now = 0;
  for (int i = 0; i < 200 && (got.empty() || volts == 0.0); ++i) {
    bridge.publish(0.02 * i, {0.05, 0.0, 3.14, 0.0});
    zmq::message_t m;
    if (sub.recv(m)) got = m.to_string();
    pub.send(zmq::str_buffer("-127"), zmq::send_flags::dontwait);
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
    volts = bridge.command_voltage(now);
  }
  REQUIRE_FALSE(got.empty());
  std::istringstream in(got);
  double t, x, th, xd, thd;
  REQUIRE(in >> t >> x >> th >> xd >> thd);
  CHECK(x == Approx(0.05));
  CHECK(th == Approx(3.14));
  CHECK(volts == Approx(-127.0 / 255.0 * 12.0));
  CHECK(bridge.client_active(now));

  // A malformed command is counted and ignored; the last valid one stays.
  const auto before = bridge.malformed();
  for (int i = 0; i < 100 && bridge.malformed() == before; ++i) {
    pub.send(zmq::str_buffer("full speed!"), zmq::send_flags::dontwait);
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
    bridge.command_voltage(now);
  }
  CHECK(bridge.malformed() > before);
  CHECK(bridge.last_pwm() == -127);
  // Older than max_idle_s: replaced by 0 V.
  CHECK(bridge.command_voltage(now + 1'100'000'000) == 0.0);
  CHECK_FALSE(bridge.client_active(now + 1'100'000'000));
}
