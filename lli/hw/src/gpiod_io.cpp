#include "pendulum/lli/hw/gpiod_io.hpp"

#include <fcntl.h>
#include <gpiod.h>
#include <poll.h>

#include <cerrno>
#include <cstring>
#include <stdexcept>

#include "pendulum/base/clock.hpp"

namespace pendulum::lli::hw {
namespace {

int bias_flags(Bias b) {
  switch (b) {
    case Bias::disabled: return GPIOD_LINE_REQUEST_FLAG_BIAS_DISABLE;
    case Bias::pull_up: return GPIOD_LINE_REQUEST_FLAG_BIAS_PULL_UP;
    case Bias::pull_down: return GPIOD_LINE_REQUEST_FLAG_BIAS_PULL_DOWN;
    case Bias::as_is: break;
  }
  return 0;
}

[[noreturn]] void fail(const std::string& what, unsigned offset) {
  throw std::runtime_error("gpiod: " + what + " line " + std::to_string(offset) + ": " +
                           std::strerror(errno) +
                           " (is the user in group gpio, is the line used by another program?)");
}

}  // namespace

Bias parse_bias(const std::string& name) {
  if (name == "as-is") return Bias::as_is;
  if (name == "disabled") return Bias::disabled;
  if (name == "pull-up") return Bias::pull_up;
  if (name == "pull-down") return Bias::pull_down;
  throw std::invalid_argument("bias '" + name + "' is not one of as-is, disabled, pull-up, pull-down");
}

GpiodChip::GpiodChip(const std::string& name) : name_(name), chip_(gpiod_chip_open_lookup(name.c_str())) {
  if (!chip_)
    throw std::runtime_error("gpiod: cannot open GPIO chip '" + name + "': " + std::strerror(errno));
}

GpiodChip::~GpiodChip() { gpiod_chip_close(chip_); }

gpiod_line* GpiodChip::line(unsigned offset) {
  gpiod_line* l = gpiod_chip_get_line(chip_, offset);
  if (!l) fail("chip " + name_ + " has no", offset);
  return l;
}

GpiodOutput::GpiodOutput(GpiodChip& chip, unsigned offset, bool initial, const std::string& consumer)
    : line_(chip.line(offset)), level_(initial) {
  if (gpiod_line_request_output(line_, consumer.c_str(), initial ? 1 : 0) < 0)
    fail("cannot request output", offset);
}

GpiodOutput::~GpiodOutput() { gpiod_line_release(line_); }  // the Pi keeps the last level

void GpiodOutput::write(bool high) {
  if (gpiod_line_set_value(line_, high ? 1 : 0) < 0) fail("cannot set", gpiod_line_offset(line_));
  level_ = high;
}

void GpiodOutput::force_low() noexcept {
  gpiod_line_set_value(line_, 0);
  level_ = false;
}

GpiodInput::GpiodInput(GpiodChip& chip, unsigned offset, bool active_low, Bias bias,
                       const std::string& consumer)
    : line_(chip.line(offset)) {
  const int flags = bias_flags(bias) | (active_low ? GPIOD_LINE_REQUEST_FLAG_ACTIVE_LOW : 0);
  if (gpiod_line_request_input_flags(line_, consumer.c_str(), flags) < 0)
    fail("cannot request input", offset);
}

GpiodInput::~GpiodInput() { gpiod_line_release(line_); }

bool GpiodInput::read() {
  const int v = gpiod_line_get_value(line_);
  if (v < 0) fail("cannot read", gpiod_line_offset(line_));
  return v != 0;
}

GpiodEncoderSource::GpiodEncoderSource(GpiodChip& chip, unsigned line_a, unsigned line_b, Bias bias,
                                       const std::string& consumer, std::int64_t holdback_ns)
    : holdback_ns_(holdback_ns) {
  const unsigned offsets[2] = {line_a, line_b};
  for (int i = 0; i < 2; ++i) {
    lines_[i] = chip.line(offsets[i]);
    if (gpiod_line_request_both_edges_events_flags(lines_[i], consumer.c_str(), bias_flags(bias)) < 0)
      fail("cannot request edge events on", offsets[i]);
    fds_[i] = gpiod_line_event_get_fd(lines_[i]);
    // Reads in the loop must never block: the kernel queue may be empty.
    fcntl(fds_[i], F_SETFL, fcntl(fds_[i], F_GETFL) | O_NONBLOCK);
  }
}

GpiodEncoderSource::~GpiodEncoderSource() {
  for (auto* l : lines_)
    if (l) gpiod_line_release(l);
}

std::uint8_t GpiodEncoderSource::levels() {
  std::uint8_t ab = 0;
  for (int i = 0; i < 2; ++i)
    if (gpiod_line_get_value(lines_[i]) > 0) ab |= static_cast<std::uint8_t>(1u << i);
  return ab;
}

void GpiodEncoderSource::fill(int i) {
  gpiod_line_event buf[16];
  for (;;) {
    const int n = gpiod_line_event_read_fd_multiple(fds_[i], buf, 16);
    if (n <= 0) return;  // EAGAIN: empty
    for (int k = 0; k < n; ++k) {
      EdgeEvent e;
      e.t_ns = static_cast<std::int64_t>(buf[k].ts.tv_sec) * base::kNsPerS + buf[k].ts.tv_nsec;
      e.line = static_cast<std::uint8_t>(i);
      e.level = buf[k].event_type == GPIOD_LINE_EVENT_RISING_EDGE;
      if (!merger_.push(e)) ++dropped_;
    }
    if (n < 16) return;
  }
}

std::size_t GpiodEncoderSource::read_edges(std::span<EdgeEvent> out) {
  // Kernel time stamps are CLOCK_MONOTONIC since Linux 5.7 (Raspberry Pi OS bookworm: 6.x).
  base::MonotonicClock clock;
  const std::int64_t cut = clock.now_ns() - holdback_ns_;
  fill(0);
  fill(1);
  return merger_.pop_until(cut, out);
}

bool GpiodEncoderSource::wait_edges(std::int64_t timeout_ns) {
  pollfd p[2] = {{fds_[0], POLLIN, 0}, {fds_[1], POLLIN, 0}};
  // Held-back events become readable by time alone: do not sleep past them.
  const bool held = merger_.pending() > 0;
  const int ms = held ? 1 : static_cast<int>(timeout_ns / 1'000'000);
  return ::poll(p, 2, ms) > 0 || held;
}

}  // namespace pendulum::lli::hw
