#pragma once
// The Raspberry Pi's pins through libgpiod 1.6 (the C API, gpiod.h: Debian bookworm and Raspberry
// Pi OS bookworm ship it; its C++ binding exists too but adds nothing we need, and the C calls are
// the ones we reason about for signal safety). Built only where libgpiod is found.
#include <array>
#include <cstdint>
#include <memory>
#include <string>

#include "pendulum/lli/hw/edge_merge.hpp"
#include "pendulum/lli/hw/io.hpp"

struct gpiod_chip;
struct gpiod_line;

namespace pendulum::lli::hw {

enum class Bias { as_is, disabled, pull_up, pull_down };
Bias parse_bias(const std::string& name);  // throws std::invalid_argument

class GpiodChip {
 public:
  // `name`: "gpiochip0", "/dev/gpiochip0", a label or a number (gpiod_chip_open_lookup).
  explicit GpiodChip(const std::string& name);
  ~GpiodChip();
  GpiodChip(const GpiodChip&) = delete;
  GpiodChip& operator=(const GpiodChip&) = delete;
  gpiod_line* line(unsigned offset);  // throws naming the chip and offset
  const std::string& name() const { return name_; }

 private:
  std::string name_;
  gpiod_chip* chip_;
};

class GpiodOutput final : public DigitalOut {
 public:
  // Requested with `initial` as its value: for the enable line, the request itself drives it low.
  GpiodOutput(GpiodChip& chip, unsigned offset, bool initial, const std::string& consumer);
  ~GpiodOutput() override;
  void write(bool high) override;
  bool level() const override { return level_; }
  // Async-signal-safe: gpiod_line_set_value in libgpiod 1.6 fills a struct on the stack and
  // issues one ioctl on the request's fd, without allocation or locks.
  void force_low() noexcept override;

 private:
  gpiod_line* line_;
  bool level_;
};

class GpiodInput final : public DigitalIn {
 public:
  GpiodInput(GpiodChip& chip, unsigned offset, bool active_low, Bias bias, const std::string& consumer);
  ~GpiodInput() override;
  bool read() override;

 private:
  gpiod_line* line_;
};

// Both lines of one encoder with both-edge events. The kernel keeps a separate event queue per line
// (16 events each), so events are merged by their kernel time stamps; events newer than
// `holdback_ns` before the read are held for the next read, because an older event of the other
// line may not have been queued yet.
class GpiodEncoderSource final : public EdgeSource {
 public:
  GpiodEncoderSource(GpiodChip& chip, unsigned line_a, unsigned line_b, Bias bias,
                     const std::string& consumer, std::int64_t holdback_ns = 200'000);
  ~GpiodEncoderSource() override;
  std::uint8_t levels() override;
  std::size_t read_edges(std::span<EdgeEvent> out) override;
  bool wait_edges(std::int64_t timeout_ns) override;
  std::uint64_t dropped() const override { return dropped_; }

 private:
  void fill(int i);
  std::array<gpiod_line*, 2> lines_{};
  std::array<int, 2> fds_{-1, -1};
  EdgeMerger merger_;
  std::int64_t holdback_ns_;
  std::uint64_t dropped_ = 0;
};

}  // namespace pendulum::lli::hw
