#include <catch2/catch.hpp>

#include "pendulum/lli/hw/sysfs_pwm.hpp"
#include "temp_dir.hpp"

using namespace pendulum::lli::hw;

namespace {
// The files the kernel creates after "echo 0 > pwmchip0/export", with non-zero leftovers.
void make_exported_channel(const std::filesystem::path& root) {
  touch(root / "pwmchip0/export");
  touch(root / "pwmchip0/npwm", "2\n");
  touch(root / "pwmchip0/pwm0/period", "1000000\n");
  touch(root / "pwmchip0/pwm0/duty_cycle", "777777\n");
  touch(root / "pwmchip0/pwm0/enable", "1\n");
  touch(root / "pwmchip0/pwm0/polarity", "inversed\n");
}
}  // namespace

TEST_CASE("rig: sysfs PWM: start-up writes duty 0 before the period, leaves it disabled", "[sysfs]") {
  TempDir tmp;
  make_exported_channel(tmp.path);
  SysfsPwmConfig c;
  c.root = tmp.path;
  c.frequency_hz = 20000.0;
  {
    SysfsPwm pwm(c);
    const auto dir = tmp.path / "pwmchip0/pwm0";
    CHECK(slurp(dir / "period") == "50000\n");
    CHECK(slurp(dir / "duty_cycle") == "0\n");
    CHECK(slurp(dir / "enable") == "0\n");
    CHECK(slurp(dir / "polarity") == "normal\n");
    CHECK(slurp(tmp.path / "pwmchip0/export").empty());  // already exported: not again

    pwm.set_enabled(true);
    pwm.set_duty(0.25);
    CHECK(slurp(dir / "duty_cycle") == "12500\n");
    CHECK(slurp(dir / "enable") == "1\n");
    pwm.set_duty(1.7);  // clamped
    CHECK(slurp(dir / "duty_cycle") == "50000\n");
    pwm.set_duty(0.001);  // a shorter value must not leave digits of the longer one behind
    CHECK(slurp(dir / "duty_cycle") == "50\n");
  }
  // The destructor leaves the pin idle.
  CHECK(slurp(tmp.path / "pwmchip0/pwm0/duty_cycle") == "0\n");
  CHECK(slurp(tmp.path / "pwmchip0/pwm0/enable") == "0\n");
}

TEST_CASE("rig: sysfs PWM: exports a missing channel and names the file it waited for", "[sysfs]") {
  TempDir tmp;
  touch(tmp.path / "pwmchip0/export");
  SysfsPwmConfig c;
  c.root = tmp.path;
  c.channel = 1;
  c.export_wait_ms = 0;  // nothing will create the files here
  CHECK_THROWS_WITH(SysfsPwm(c), Catch::Contains("pwmchip0/pwm1/enable"));
  CHECK(slurp(tmp.path / "pwmchip0/export") == "1\n");
}

TEST_CASE("rig: sysfs PWM: a missing chip says to enable the overlay", "[sysfs]") {
  TempDir tmp;
  SysfsPwmConfig c;
  c.root = tmp.path;
  CHECK_THROWS_WITH(SysfsPwm(c), Catch::Contains("pwmchip0") && Catch::Contains("overlay"));
}

TEST_CASE("rig: sysfs PWM: force_safe zeroes a channel left running by a dead process", "[sysfs]") {
  TempDir tmp;
  make_exported_channel(tmp.path);
  SysfsPwmConfig c;
  c.root = tmp.path;
  std::string err;
  CHECK(SysfsPwm::force_safe(c, &err));
  CHECK(slurp(tmp.path / "pwmchip0/pwm0/duty_cycle") == "0\n");
  CHECK(slurp(tmp.path / "pwmchip0/pwm0/enable") == "0\n");
}
