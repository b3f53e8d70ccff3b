#pragma once
// A rig backend on the simulated rig, with settings that keep tests quick (a damped pendulum so
// homing's "hangs still" wait is short) but the same code paths as on the Pi.
#include <memory>

#include "pendulum/lli/hw/rig_backend.hpp"

namespace rigtest {

inline pendulum::lli::hw::RigConfig quick_config() {
  pendulum::lli::hw::RigConfig c;
  c.hardware = "simulated";
  c.simulated.model.k_nu = 0.7;  // 10x the paper's damping: settles in seconds
  c.simulated.switch_position = c.homing.expected_half_length;
  c.simulated.end_stop = c.simulated.switch_position + 0.017;
  c.simulated.start = {0.1, 0.0, 0.0, 0.0};
  c.homing.hold_s = 0.5;
  c.homing.max_wait_s = 30.0;
  c.homing.period_s = 0.001;
  c.reset.hold_s = 0.5;
  return c;
}

inline std::unique_ptr<pendulum::lli::hw::RigBackend> make(const pendulum::lli::hw::RigConfig& c) {
  return std::make_unique<pendulum::lli::hw::RigBackend>(c, pendulum::lli::hw::make_simulated_hardware(c));
}

}  // namespace rigtest
