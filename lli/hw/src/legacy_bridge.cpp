#include "pendulum/lli/hw/legacy_bridge.hpp"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstdio>

namespace pendulum::lli::hw {

std::optional<int> parse_legacy_pwm(std::string_view t) {
  auto blank = [](char c) { return c == ' ' || c == '\t' || c == '\n' || c == '\r' || c == '\0'; };
  while (!t.empty() && blank(t.front())) t.remove_prefix(1);
  while (!t.empty() && blank(t.back())) t.remove_suffix(1);
  if (t.empty() || t.size() > 32) return std::nullopt;
  if (t.front() == '+') t.remove_prefix(1);
  double v = 0.0;
  const auto [end, ec] = std::from_chars(t.data(), t.data() + t.size(), v);
  if (ec != std::errc() || end != t.data() + t.size() || !std::isfinite(v)) return std::nullopt;
  v = std::trunc(v);
  if (std::fabs(v) > 1e6) return std::nullopt;
  return static_cast<int>(v);
}

void format_legacy_state(double t_s, const sim::State& s, std::string& out) {
  char buf[160];
  const int n = std::snprintf(buf, sizeof buf, "%f %f %f %f %f", t_s, s.x, s.theta, s.xdot, s.thetadot);
  out.assign(buf, static_cast<std::size_t>(std::max(0, std::min<int>(n, sizeof buf - 1))));
}

LegacyBridge::LegacyBridge(zmq::context_t& context, const LegacyBridgeConfig& config,
                           const DutyMapConfig& map)
    : config_(config), map_(map), pub_(context, zmq::socket_type::pub),
      sub_(context, zmq::socket_type::sub) {
  pub_.set(zmq::sockopt::linger, 0);
  sub_.set(zmq::sockopt::linger, 0);
  sub_.set(zmq::sockopt::conflate, 1);  // only the newest command matters
  sub_.set(zmq::sockopt::subscribe, "");
  pub_.bind(state_endpoint());
  sub_.bind(command_endpoint());
  buffer_.reserve(160);
}

std::string LegacyBridge::state_endpoint() const {
  return "tcp://" + config_.host + ":" + std::to_string(config_.state_port);
}
std::string LegacyBridge::command_endpoint() const {
  return "tcp://" + config_.host + ":" + std::to_string(config_.command_port);
}

void LegacyBridge::publish(double t_s, const sim::State& s) {
  format_legacy_state(t_s, s, buffer_);
  pub_.send(zmq::buffer(buffer_), zmq::send_flags::dontwait);
}

double LegacyBridge::command_voltage(std::int64_t now_ns) {
  zmq::message_t msg;
  while (sub_.recv(msg, zmq::recv_flags::dontwait)) {
    ++received_;
    const auto pwm = parse_legacy_pwm(std::string_view(static_cast<const char*>(msg.data()), msg.size()));
    if (!pwm) {
      ++malformed_;
      continue;
    }
    pwm_ = std::clamp(*pwm, -static_cast<int>(map_.pwm_range), static_cast<int>(map_.pwm_range));
    have_command_ = true;
    last_command_ns_ = now_ns;
  }
  if (!client_active(now_ns)) return 0.0;
  return legacy_pwm_to_voltage(map_, pwm_);
}

bool LegacyBridge::client_active(std::int64_t now_ns) const {
  return have_command_ &&
         static_cast<double>(now_ns - last_command_ns_) <= config_.max_idle_s * 1e9;
}

}  // namespace pendulum::lli::hw
