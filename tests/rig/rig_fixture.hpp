#pragma once
// A rig backend on the simulated rig, with settings that keep tests quick (a damped pendulum so
// homing's "hangs still" wait is short) but the same code paths as on the Pi.
#include <cstdint>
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
  c.reset.hold_s = 0.5;
  return c;
}

inline std::unique_ptr<pendulum::lli::hw::RigBackend> make(const pendulum::lli::hw::RigConfig& c) {
  return std::make_unique<pendulum::lli::hw::RigBackend>(c, pendulum::lli::hw::make_simulated_hardware(c));
}

// Drives the procedure that activate(), clear_fault() or start_reset() started (homing, reset)
// with control-loop ticks, as the daemon does: read, reset_tick, write, once per period.
inline bool drive_procedure(pendulum::lli::hw::RigBackend& rig, int max_periods = 100000) {
  using namespace pendulum::lli;
  static std::uint64_t seq = 1'000'000;
  double v = 0.0;
  for (int i = 0; i < max_periods && rig.reset_phase(); ++i) {
    const Sample s = rig.read(Tick{static_cast<std::int64_t>(seq) * 50'000'000, seq, 1});
    ++seq;
    if (rig.reset_tick(s, v) == ResetProgress::done) v = 0.0;
    rig.write(v);
  }
  return rig.reset_phase() == nullptr && rig.state() == BackendState::active && rig.homed();
}

// activate() and the homing it starts.
inline bool activate(pendulum::lli::hw::RigBackend& rig) {
  return rig.activate().ok() && drive_procedure(rig);
}

}  // namespace rigtest
