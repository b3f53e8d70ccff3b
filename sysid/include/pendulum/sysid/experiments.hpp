#pragma once
// The identification experiments, run through pendulum-lli like any controller (lease, soft
// limit, watchdog), each from a reset: the protocol lives here and nowhere else.
#include <filesystem>
#include <functional>
#include <stdexcept>
#include <string>
#include <vector>

#include "pendulum/env/lli_client.hpp"

namespace pendulum::sysid {

struct ExperimentPlan {
  // Free swing, cart held at 0 V: from theta = swing_angle at rest (the twin resets there; on the
  // rig the user lifts the pendulum by hand and lets go), recorded for swing_seconds.
  double swing_angle = 0.6;        // rad
  double swing_seconds = 20.0;
  double release_wait_s = 60.0;    // rig: how long to wait for the pendulum to be lifted
  // Cart voltage steps and reversals, one segment per amplitude, each from a reset from rest:
  // +U until x >= +D, -U until x <= -D, +U back to x >= 0, 0 V for settle_s, then the same
  // mirrored (x judged 0.1 s ahead at the measured speed). D = distance, or half the daemon's
  // soft limit (at most 0.15 m) when 0.
  std::vector<double> step_voltages{3.0, 6.0, 9.0, 12.0};  // V
  double distance = 0.0;           // m
  double phase_timeout_s = 4.0;    // a phase that has not reached its target by then ends
  double settle_s = 1.0;
  // Asked before every period: true (Ctrl-C) ends the experiment with Interrupted.
  std::function<bool()> stop;
};

// An experiment ended by its plan's stop request; the recording holds the periods before it.
class Interrupted : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// What an experiment tells its user (the rig's instructions, progress); may be empty.
using Say = std::function<void(const std::string&)>;

// Each writes one recording (sysid/README.md) and returns its number of rows. Throws
// env::LliError for what the daemon refused, std::runtime_error for a plant that did not do
// what the protocol needs (e.g. the pendulum was never lifted on the rig).
std::size_t run_swing(env::LliClient& client, const ExperimentPlan& plan,
                      const std::filesystem::path& out, const Say& say = {});
std::size_t run_cart_steps(env::LliClient& client, const ExperimentPlan& plan,
                           const std::filesystem::path& out, const Say& say = {});

// Telemetry of any controller, to a recording, until `seconds` have passed (0: until `stop`
// returns true). Segments start where the daemon ends a reset.
std::size_t record_telemetry(env::LliClient& client, const std::filesystem::path& out, double seconds,
                             const std::function<bool()>& stop);

}  // namespace pendulum::sysid
