#include "pendulum/lli/hw/legacy_bridge.hpp"

#include <sys/eventfd.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <charconv>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <system_error>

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
    received_.fetch_add(1, std::memory_order_relaxed);
    const auto pwm = parse_legacy_pwm(std::string_view(static_cast<const char*>(msg.data()), msg.size()));
    if (!pwm) {
      malformed_.fetch_add(1, std::memory_order_relaxed);
      continue;
    }
    pwm_ = std::clamp(*pwm, -static_cast<int>(map_.pwm_range), static_cast<int>(map_.pwm_range));
    have_command_ = true;
    last_command_ns_ = now_ns;
    newest_pwm_.store(pwm_, std::memory_order_relaxed);
    command_serial_.fetch_add(1, std::memory_order_release);
  }
  if (!client_active(now_ns)) return 0.0;
  return legacy_pwm_to_voltage(map_, pwm_);
}

bool LegacyBridge::client_active(std::int64_t now_ns) const {
  return have_command_ &&
         static_cast<double>(now_ns - last_command_ns_) <= config_.max_idle_s * 1e9;
}

LegacyBridge::~LegacyBridge() { stop(); }

void LegacyBridge::start() {
  if (running_.load()) return;
  wake_fd_ = ::eventfd(0, EFD_NONBLOCK | EFD_CLOEXEC);
  if (wake_fd_ < 0) throw std::system_error(errno, std::generic_category(), "legacy bridge: eventfd");
  running_.store(true);
  thread_ = std::thread([this] { run(); });
}

void LegacyBridge::stop() noexcept {
  if (!running_.exchange(false)) return;
  if (wake_fd_ >= 0) {
    const std::uint64_t one = 1;
    (void)!::write(wake_fd_, &one, sizeof one);
  }
  if (thread_.joinable()) thread_.join();
  if (wake_fd_ >= 0) ::close(wake_fd_);
  wake_fd_ = -1;
}

void LegacyBridge::post_state(double t_s, const sim::State& s) noexcept {
  const std::size_t head = head_.load(std::memory_order_relaxed);
  const std::size_t next = (head + 1) % ring_.size();
  if (next == tail_.load(std::memory_order_acquire)) {
    states_dropped_.fetch_add(1, std::memory_order_relaxed);
    return;
  }
  ring_[head] = {t_s, s};
  head_.store(next, std::memory_order_release);
  const std::uint64_t one = 1;
  if (wake_fd_ >= 0) (void)!::write(wake_fd_, &one, sizeof one);  // non-blocking
}

std::uint64_t LegacyBridge::newest_command(int& pwm) const noexcept {
  const std::uint64_t serial = command_serial_.load(std::memory_order_acquire);
  pwm = newest_pwm_.load(std::memory_order_relaxed);
  return serial;
}

void LegacyBridge::run() noexcept {
  zmq::pollitem_t items[2] = {{sub_.handle(), 0, ZMQ_POLLIN, 0}, {nullptr, wake_fd_, ZMQ_POLLIN, 0}};
  while (running_.load(std::memory_order_relaxed)) {
    try {
      zmq::poll(items, 2, std::chrono::milliseconds(100));
      if (items[1].revents & ZMQ_POLLIN) {
        std::uint64_t n = 0;
        (void)!::read(wake_fd_, &n, sizeof n);
      }
      for (std::size_t tail = tail_.load(std::memory_order_relaxed);
           tail != head_.load(std::memory_order_acquire); tail = (tail + 1) % ring_.size()) {
        const Posted p = ring_[tail];
        tail_.store((tail + 1) % ring_.size(), std::memory_order_release);
        publish(p.t_s, p.state);
      }
      (void)command_voltage(0);  // parses and counts; newest_command() carries the result
    } catch (...) {  // a broken socket must not end the bridge: back off and try again
      std::this_thread::sleep_for(std::chrono::milliseconds(10));
    }
  }
}

}  // namespace pendulum::lli::hw
