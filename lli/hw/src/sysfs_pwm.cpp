#include "pendulum/lli/hw/sysfs_pwm.hpp"

#include <fcntl.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <charconv>
#include <chrono>
#include <cmath>
#include <cstring>
#include <stdexcept>
#include <system_error>
#include <thread>

namespace pendulum::lli::hw {
namespace {

// One open-truncate-write-close per value: sysfs parses each write() on its own, and O_TRUNC
// keeps a regular file (the tests' stand-in) holding exactly the last value too.
bool write_value(const char* path, std::int64_t value, int* err) {
  char buf[24];
  auto [end, ec] = std::to_chars(buf, buf + sizeof buf - 1, value);
  *end++ = '\n';
  const int fd = ::open(path, O_WRONLY | O_TRUNC | O_CLOEXEC);
  if (fd < 0) {
    *err = errno;
    return false;
  }
  const ssize_t n = ::write(fd, buf, static_cast<size_t>(end - buf));
  const int write_errno = errno;
  ::close(fd);
  if (n != end - buf) {
    *err = n < 0 ? write_errno : EIO;
    return false;
  }
  return true;
}

void write_or_throw(const std::filesystem::path& p, std::int64_t value) {
  int err = 0;
  if (!write_value(p.c_str(), value, &err))
    throw std::runtime_error("sysfs PWM: cannot write " + std::to_string(value) + " to " +
                             p.string() + ": " + std::strerror(err));
}

void write_text_or_throw(const std::filesystem::path& p, const char* text) {
  const int fd = ::open(p.c_str(), O_WRONLY | O_TRUNC | O_CLOEXEC);
  if (fd < 0 || ::write(fd, text, std::strlen(text)) < 0) {
    const int err = errno;
    if (fd >= 0) ::close(fd);
    throw std::runtime_error("sysfs PWM: cannot write '" + std::string(text) + "' to " +
                             p.string() + ": " + std::strerror(err));
  }
  ::close(fd);
}

std::filesystem::path chip_dir(const SysfsPwmConfig& c) {
  return c.root / ("pwmchip" + std::to_string(c.chip));
}
std::filesystem::path channel_path(const SysfsPwmConfig& c) {
  return chip_dir(c) / ("pwm" + std::to_string(c.channel));
}

}  // namespace

SysfsPwm::SysfsPwm(const SysfsPwmConfig& c) : dir_(channel_path(c)) {
  if (!(c.frequency_hz > 0.0) || c.frequency_hz > 1e8)
    throw std::invalid_argument("sysfs PWM: frequency_hz must be in (0, 1e8], got " +
                                std::to_string(c.frequency_hz));
  const auto chip = chip_dir(c);
  if (!std::filesystem::exists(chip))
    throw std::runtime_error("sysfs PWM: " + chip.string() +
                             " does not exist (is the pwm overlay enabled in config.txt?)");
  if (!std::filesystem::exists(dir_)) {
    write_or_throw(chip / "export", c.channel);
    // The kernel creates the folder at once; udev then fixes group permissions a little later.
    const auto deadline = std::chrono::steady_clock::now() + std::chrono::milliseconds(c.export_wait_ms);
    while (access((dir_ / "enable").c_str(), W_OK) != 0) {
      if (std::chrono::steady_clock::now() >= deadline)
        throw std::runtime_error("sysfs PWM: exported channel " + std::to_string(c.channel) +
                                 " but " + (dir_ / "enable").string() + " is not writable after " +
                                 std::to_string(c.export_wait_ms) + " ms");
      std::this_thread::sleep_for(std::chrono::milliseconds(10));
    }
  }
  duty_path_ = (dir_ / "duty_cycle").string();
  enable_path_ = (dir_ / "enable").string();
  period_ns_ = std::llround(1e9 / c.frequency_hz);
  // Disable and zero the duty first: the kernel refuses a period shorter than the current duty.
  write_or_throw(enable_path_, 0);
  write_or_throw(duty_path_, 0);
  write_or_throw(dir_ / "period", period_ns_);
  if (std::filesystem::exists(dir_ / "polarity")) write_text_or_throw(dir_ / "polarity", "normal\n");
}

SysfsPwm::~SysfsPwm() {
  int err = 0;
  write_value(duty_path_.c_str(), 0, &err);
  write_value(enable_path_.c_str(), 0, &err);
}

void SysfsPwm::set_duty(double fraction) {
  const double f = std::isfinite(fraction) ? std::clamp(fraction, 0.0, 1.0) : 0.0;
  const auto ns = static_cast<std::int64_t>(std::llround(f * static_cast<double>(period_ns_)));
  int err = 0;
  if (!write_value(duty_path_.c_str(), ns, &err))
    throw std::runtime_error("sysfs PWM: cannot write duty_cycle " + duty_path_ + ": " +
                             std::strerror(err));
  duty_ = f;
}

void SysfsPwm::set_enabled(bool on) {
  int err = 0;
  if (!write_value(enable_path_.c_str(), on ? 1 : 0, &err))
    throw std::runtime_error("sysfs PWM: cannot write " + enable_path_ + ": " + std::strerror(err));
  enabled_ = on;
}

bool SysfsPwm::force_safe(const SysfsPwmConfig& c, std::string* error) {
  const auto dir = channel_path(c);
  if (!std::filesystem::exists(dir)) return true;  // never exported: the pin is not driven
  int err = 0;
  const bool ok = write_value((dir / "duty_cycle").c_str(), 0, &err) &&
                  write_value((dir / "enable").c_str(), 0, &err);
  if (!ok && error) *error = dir.string() + ": " + std::strerror(err);
  return ok;
}

}  // namespace pendulum::lli::hw
