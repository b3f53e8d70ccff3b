#pragma once
// The backend of pendulum-lli: the only part that differs between the simulated twin (twin.hpp)
// and the Raspberry Pi rig (lli/hw, target pendulum_lli_rig). The daemon (daemon.hpp) owns the
// protocol, the lease, the watchdog, the soft track limit and the clock; a backend only reads the
// state and drives the motor. Explicit states as in ros2_control's hardware components:
//
//     inactive --activate()--> active --(limit switch, driver error)--> fault
//        ^                       |                                        |
//        +---- deactivate() -----+------------- clear_fault() -> active --+
//
// Threading: the daemon calls every method from its one thread; nothing is called concurrently.
// Safety contract (every backend): the motor is at 0 V in `inactive` and `fault`, after
// deactivate() returns, and after the destructor; a fault latches until clear_fault() succeeds.
//
// Per control period the daemon calls read() then write() (real time), or write() then read()
// (lockstep: one request = one dt). Either way read() returns the state at tick.now_ns, having
// held the last written voltage since the previous read.
#include <yaml-cpp/yaml.h>

#include <cstdint>
#include <limits>
#include <memory>
#include <optional>
#include <string>

#include "pendulum/sim/parameters.hpp"
#include "pendulum/sim/state.hpp"

namespace pendulum::lli {

enum class BackendState { inactive, active, fault };
const char* to_string(BackendState s);

// Outcome of a non-real-time call. Codes map one-to-one onto pendulum.v1.ErrorCode.
struct Status {
  enum class Code {
    ok,
    invalid_argument,  // the request is wrong (e.g. a NaN start state)
    unsupported,       // this backend cannot do it (the rig: reset to an arbitrary state)
    fault,             // a latched fault prevents it; the message says which
    unavailable,       // temporarily impossible (e.g. the rig is still homing)
  };
  Code code = Code::ok;
  std::string message;
  bool ok() const { return code == Code::ok; }
  static Status success() { return {}; }
  static Status error(Code c, std::string m) { return {c, std::move(m)}; }
};

// What a backend is, reported to clients in pendulum.v1.Info. Constant after construction.
struct BackendInfo {
  std::string kind;         // "twin" | "rig"
  std::string description;  // one line for the start-up log
  double dt = 0.05;         // s, the control period: one read()/write() pair per dt
  double amplitude = 12.0;  // V, U: action index 0/1/2 = -U/0/+U
  double max_voltage = 12.0;  // V, the daemon clips |voltage| commands to this before write()
  // m, |x| at which the backend's own protection stops the motor (the rig's e-stop margin before
  // the switches). The daemon's soft limit must be inside it. Infinite for the twin.
  double track_limit = std::numeric_limits<double>::infinity();
  bool lockstep = false;         // can advance exactly one dt per request (the twin only)
  bool arbitrary_reset = false;  // reset to any state (twin); the rig: only ResetRequest::from_rest
  std::optional<sim::Parameters> model;  // the simulated model (twin only)
  double action_noise_percent = 0.0;     // twin: docs/task.md action noise
  double action_delay_s = 0.0;           // twin: a written voltage reaches the plant this much later
};

// One control instant.
struct Tick {
  std::int64_t now_ns = 0;      // CLOCK_MONOTONIC in real time; simulated time in lockstep
  std::uint64_t sequence = 0;   // counts ticks since the daemon started
  std::uint32_t periods = 1;    // dt periods since the previous read (> 1 after an overrun)
};

struct Sample {
  sim::State state;            // measured (rig, filtered) or exact (twin); theta in (-pi, pi]
  bool limit_switch = false;   // rig: a limit switch or the hard margin is engaged
};

struct ResetRequest {
  enum class Kind {
    from_rest,  // hanging at rest, cart at x = 0 (the rig: re-centre and wait until still)
    state,      // exactly `start` (twin only; the rig returns Status::Code::unsupported)
  };
  Kind kind = Kind::from_rest;
  sim::State start{};
  std::optional<std::uint64_t> noise_seed;  // twin: reseed the action noise (ignored by the rig)
};

enum class ResetProgress { done, in_progress };

class Backend {
 public:
  virtual ~Backend() = default;  // implementations: drive the motor to 0 V here too

  virtual const BackendInfo& info() const = 0;
  virtual BackendState state() const = 0;
  virtual std::string fault_reason() const = 0;  // empty unless state() == fault

  // Lifecycle. activate() never blocks: a backend that must prepare first (the rig homes) starts
  // that as a multi-period procedure (reset_phase() below), which the daemon then drives.
  virtual Status activate() = 0;           // inactive -> active
  virtual void deactivate() noexcept = 0;  // any -> inactive, motor at 0 V on return
  virtual Status clear_fault() = 0;        // fault -> active if the cause is gone

  // Resets are requested by the lease holder with the motor already at 0 V. A backend that needs
  // several periods (the rig re-centring the cart) sets `progress = in_progress`; the daemon then
  // calls reset_tick() after every read() instead of applying client commands, writes the voltage
  // it chooses, and answers the client when it returns done. When start_reset() sets done,
  // `reached` is the state the plant is in now.
  virtual Status start_reset(const ResetRequest& request, ResetProgress& progress,
                             Sample& reached) = 0;
  virtual ResetProgress reset_tick(const Sample& /*latest*/, double& voltage) noexcept {
    voltage = 0.0;
    return ResetProgress::done;
  }
  // While a multi-period procedure runs (a reset in progress, or homing that activate() started),
  // what it is doing, e.g. "homing: seek_left_fast" (a static string, for the log and the service
  // status); nullptr otherwise. After activate() a non-null phase makes the daemon drive
  // reset_tick() every period as for a reset, serve observers meanwhile and refuse control
  // requests with ERROR_CODE_UNAVAILABLE; it becomes ready when reset_tick() returns done.
  virtual const char* reset_phase() const noexcept { return nullptr; }

  // A command that reached the backend outside the protocol (the rig's legacy pendule_pi port),
  // fetched by the daemon once per real-time tick. The daemon treats its source as one more
  // controller: it takes the lease only when the lease is free, its commands are subject to the
  // watchdog and the lease timeout, and they are ignored while anyone else holds the lease.
  // `serial` grows with every new command. Real-time safe (no allocation, no blocking).
  struct ExternalCommand {
    std::uint64_t serial = 0;
    double voltage = 0.0;
  };
  virtual bool poll_external_command(ExternalCommand& /*out*/) noexcept { return false; }

  // The real-time part: no allocation, no blocking, bounded time (well under dt/10).
  // read(): the twin integrates the held voltage over tick.periods * dt; the rig samples.
  // It may switch state() to fault (and then holds 0 V itself).
  virtual Sample read(const Tick& tick) noexcept = 0;
  // write(): hold `voltage` (already clipped to ±max_voltage) until the next write. Ignored, and
  // 0 V held, unless state() == active.
  virtual void write(double voltage) noexcept = 0;
  // What the plant actually got for the last write(`written`): the rig reports its own soft-limit
  // zeroing and the driver's dead-zone saturation here. Default: what was written.
  virtual double applied_voltage(double written) const noexcept { return written; }
};

// How the daemon creates a backend. The app calls the factory for the configured `backend:` kind
// with that kind's YAML section. Errors: throw ConfigError (config.hpp: strict keys, message names
// file and key) for bad configuration, std::runtime_error for hardware that cannot be opened.
struct BackendContext {
  std::string config_file;  // for error messages
  std::string section;      // the YAML path of the section passed in, e.g. "rig"
  bool real_time = true;    // the daemon's mode (lockstep requires info().lockstep)
};

// The twin (twin.hpp), always available.
std::unique_ptr<Backend> make_twin_backend(const YAML::Node& section, const BackendContext& ctx);

// The rig: declared here, DEFINED in lli/hw (library pendulum_lli_rig, built only when libgpiod is
// found). lli/app links pendulum_lli_rig and defines PENDULUM_HAVE_RIG if that target exists, and
// only then calls this; without it `backend: rig` is refused with a clear message. A plain
// function rather than a registry: there are exactly two backends and static-initialisation
// registries silently vanish when a static library is linked without --whole-archive.
std::unique_ptr<Backend> make_rig_backend(const YAML::Node& section, const BackendContext& ctx);

}  // namespace pendulum::lli
