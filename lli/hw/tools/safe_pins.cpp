// pendulum-lli-safe-pins: forces the motor pins safe (enable low, direction low, PWM duty 0 and
// off). The systemd unit runs it as ExecStopPost=, so whatever way pendulum-lli ended (even
// SIGKILL or a hang killed by the watchdog) the motor driver is left disabled; it is also the
// command to run by hand after unplugging anything. It reads only the pins from the daemon's YAML
// (rig.pins, rig.pwm) and tolerates everything else, because it must work with any config.
#include <CLI/CLI.hpp>
#include <gpiod.h>
#include <yaml-cpp/yaml.h>

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <string>

#include "pendulum/base/cli.hpp"
#include "pendulum/lli/hw/sysfs_pwm.hpp"

namespace {

template <class T>
T get(const YAML::Node& n, const char* key, T def) {
  try {
    return n && n[key] ? n[key].as<T>() : def;
  } catch (const YAML::Exception&) {
    std::fprintf(stderr, "pendulum-lli-safe-pins: ignoring bad value of %s\n", key);
    return def;
  }
}

bool drive_low(gpiod_chip* chip, unsigned offset, const char* what) {
  gpiod_line* line = gpiod_chip_get_line(chip, offset);
  if (!line || gpiod_line_request_output(line, "pendulum-lli-safe-pins", 0) < 0) {
    std::fprintf(stderr, "pendulum-lli-safe-pins: cannot drive %s (line %u) low: %s\n", what, offset,
                 std::strerror(errno));
    return false;
  }
  gpiod_line_release(line);  // the Pi keeps the level after release
  return true;
}

}  // namespace

int main(int argc, char** argv) {
  std::string file;
  bool dry = false;
  CLI::App app{"pendulum-lli-safe-pins: drives the rig's motor enable and direction lines low and stops the PWM"};
  app.add_option("--config", file,
                 "the daemon's YAML; only rig.pins and rig.pwm are read, anything else is tolerated (default: "
                 "none, the default pins: enable 23, direction 16 on gpiochip0, pwmchip0/pwm0)");
  app.add_flag("--print", dry, "print the pins that would be made safe and change nothing");
  app.footer("Exit codes: 0 pins safe (or none to make safe: backend twin, rig.hardware simulated), 1 a line or "
             "the PWM could not be made safe, 2 usage error.\n"
             "Example: pendulum-lli-safe-pins --config config/lli-rig.yaml --print");
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return pendulum::base::exit_for_parse_error(app, e, argc, argv);
  }
  YAML::Node rig;
  std::string backend = "rig", hardware = "gpio";
  if (!file.empty()) {
    try {
      const YAML::Node root = YAML::LoadFile(file);
      backend = get<std::string>(root, "backend", "twin");  // the daemon's default
      if (root["rig"]) {  // (assigning an absent node would throw)
        rig = root["rig"];
        hardware = get<std::string>(rig, "hardware", hardware);
      }
    } catch (const YAML::Exception& e) {
      std::fprintf(stderr, "pendulum-lli-safe-pins: %s: %s (using the default pins)\n", file.c_str(), e.what());
    }
  }
  // Only the real rig has pins. Anything but a readable "twin" or "simulated" (no file, an
  // unreadable one) is treated as the real rig: forcing pins that do not exist fails loudly,
  // which is safer than skipping pins that do.
  if (backend == "twin" || hardware == "simulated") {
    std::printf("pendulum-lli-safe-pins: %s: %s, no motor pins to make safe\n",
                file.empty() ? "(no config)" : file.c_str(),
                backend == "twin" ? "backend: twin" : "rig.hardware: simulated");
    return 0;
  }
  const YAML::Node pins = rig ? rig["pins"] : YAML::Node();
  const YAML::Node pwm = rig ? rig["pwm"] : YAML::Node();
  const std::string chip_name = get<std::string>(pins, "chip", "gpiochip0");
  const unsigned enable = get<unsigned>(pins, "enable", 23);
  const unsigned direction = get<unsigned>(pins, "direction", 16);
  pendulum::lli::hw::SysfsPwmConfig pc;
  pc.root = get<std::string>(pwm, "sysfs_root", pc.root.string());
  pc.chip = get<int>(pwm, "chip", pc.chip);
  pc.channel = get<int>(pwm, "channel", pc.channel);
  if (dry) {
    std::printf("chip %s: enable %u, direction %u; PWM %s/pwmchip%d/pwm%d\n", chip_name.c_str(), enable,
                direction, pc.root.c_str(), pc.chip, pc.channel);
    return 0;
  }
  bool ok = true;
  // The enable line first: it alone stops the motor whatever the PWM does.
  gpiod_chip* chip = gpiod_chip_open_lookup(chip_name.c_str());
  if (!chip) {
    std::fprintf(stderr, "pendulum-lli-safe-pins: cannot open %s: %s\n", chip_name.c_str(), std::strerror(errno));
    ok = false;
  } else {
    ok = drive_low(chip, enable, "the motor enable") && ok;
    ok = drive_low(chip, direction, "the direction") && ok;
    gpiod_chip_close(chip);
  }
  std::string err;
  if (!pendulum::lli::hw::SysfsPwm::force_safe(pc, &err)) {
    std::fprintf(stderr, "pendulum-lli-safe-pins: PWM: %s\n", err.c_str());
    ok = false;
  }
  std::fprintf(stderr, "pendulum-lli-safe-pins: %s\n", ok ? "motor pins safe" : "FAILED: check the motor by hand");
  return ok ? pendulum::base::kExitOk : pendulum::base::kExitFailure;
}
