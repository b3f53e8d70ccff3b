#pragma once
// Hardware PWM through the kernel's sysfs interface (on the Pi: dtoverlay=pwm or pwm-2chan).
// <root>/pwmchipN/export creates <root>/pwmchipN/pwmM/{period,duty_cycle,enable,polarity}; the
// root is configurable so tests point it at a temporary folder holding the same files.
#include <cstdint>
#include <filesystem>
#include <string>

#include "pendulum/lli/hw/io.hpp"

namespace pendulum::lli::hw {

struct SysfsPwmConfig {
  std::filesystem::path root = "/sys/class/pwm";
  int chip = 0;
  int channel = 0;
  double frequency_hz = 20000.0;  // above hearing; the driver's maximum bounds it
  int export_wait_ms = 2000;      // udev may take a moment to make new files writable
};

class SysfsPwm final : public PwmOut {
 public:
  // Exports the channel if needed, sets duty 0, the period, normal polarity, and leaves the output
  // disabled. Throws std::runtime_error naming the file on any failure.
  explicit SysfsPwm(const SysfsPwmConfig& c);
  ~SysfsPwm() override;  // duty 0, disabled (the channel stays exported)
  SysfsPwm(const SysfsPwm&) = delete;
  SysfsPwm& operator=(const SysfsPwm&) = delete;

  void set_duty(double fraction) override;  // allocation-free
  double duty() const override { return duty_; }
  void set_enabled(bool on) override;
  bool enabled() const override { return enabled_; }
  std::int64_t period_ns() const { return period_ns_; }
  const std::filesystem::path& channel_dir() const { return dir_; }

  // Best effort, never throws: duty 0 and disable, for the safe-pins helper and error paths.
  static bool force_safe(const SysfsPwmConfig& c, std::string* error = nullptr);

 private:
  std::filesystem::path dir_;
  std::string duty_path_, enable_path_;
  std::int64_t period_ns_ = 0;
  double duty_ = 0.0;
  bool enabled_ = false;
};

}  // namespace pendulum::lli::hw
