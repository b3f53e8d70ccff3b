#pragma once
// Compatibility with the original pendule_pi clients (docs/pendule_pi.md), off by default: a PUB socket
// sending the ASCII state "t x theta xdot thetadot" every period (port 10001) and a conflated
// SUB socket receiving an ASCII PWM integer in ±255 (port 10002), both bound by the server as
// in the original. Unlike the original, a malformed command is counted and ignored instead of
// crashing the process, a command older than max_idle_s is replaced by 0, and the default
// address is loopback. In the rig backend the bridge runs on a thread of its own (start()): the
// control loop only posts states and reads the newest command, lock-free, and the daemon treats
// that command like any controller's (lease, watchdog; Backend::poll_external_command).
#include <zmq.hpp>

#include <array>
#include <atomic>
#include <cstdint>
#include <optional>
#include <string>
#include <string_view>
#include <thread>

#include "pendulum/lli/hw/motor.hpp"
#include "pendulum/sim/state.hpp"

namespace pendulum::lli::hw {

struct LegacyBridgeConfig {
  bool enabled = false;
  std::string host = "127.0.0.1";  // the original bound "*" (every interface, no authentication)
  int state_port = 10001;
  int command_port = 10002;
  double max_idle_s = 1.0;         // commands older than this are replaced by 0 (as the original)
};

// Parses one legacy command: optional blanks, an integer (or a decimal, truncated as std::stoi
// did), optional blanks. Returns nothing for anything else.
std::optional<int> parse_legacy_pwm(std::string_view text);
// "t x theta xdot thetadot" with 6 decimals (std::to_string, as the original). No allocation
// beyond `out`'s existing capacity.
void format_legacy_state(double t_s, const sim::State& s, std::string& out);

class LegacyBridge {
 public:
  // Binds tcp://host:state_port (PUB) and tcp://host:command_port (SUB, conflated). Throws
  // zmq::error_t if a port is taken.
  LegacyBridge(zmq::context_t& context, const LegacyBridgeConfig& config, const DutyMapConfig& map);
  ~LegacyBridge();

  // Threaded use. start() hands both sockets to the bridge's thread (throws std::system_error
  // if it cannot be created); from then on only the calls below, stop() and the counters may be
  // used. post_state() is for the control loop: a fixed ring and an eventfd write, no lock, no
  // allocation, never blocking (a state the thread has not taken yet is dropped and counted).
  void start();
  void stop() noexcept;
  void post_state(double t_s, const sim::State& s) noexcept;
  // The newest valid command (0: none yet) and its PWM counts; never blocks.
  std::uint64_t newest_command(int& pwm) const noexcept;
  std::uint64_t states_dropped() const { return states_dropped_.load(std::memory_order_relaxed); }

  // Single-threaded use (tests, and what the thread does).
  void publish(double t_s, const sim::State& s);
  // Drains the command socket at now_ns; returns the voltage of the newest valid command, or 0 V
  // if there is none younger than max_idle_s.
  double command_voltage(std::int64_t now_ns);
  bool client_active(std::int64_t now_ns) const;  // a valid command within max_idle_s
  std::uint64_t received() const { return received_.load(std::memory_order_relaxed); }
  std::uint64_t malformed() const { return malformed_.load(std::memory_order_relaxed); }
  int last_pwm() const { return pwm_; }
  std::string state_endpoint() const;
  std::string command_endpoint() const;

 private:
  LegacyBridgeConfig config_;
  DutyMapConfig map_;
  zmq::socket_t pub_, sub_;
  std::string buffer_;
  int pwm_ = 0;
  bool have_command_ = false;
  std::int64_t last_command_ns_ = 0;
  std::atomic<std::uint64_t> received_{0}, malformed_{0};

  void run() noexcept;
  struct Posted {
    double t_s;
    sim::State state;
  };
  std::array<Posted, 64> ring_{};
  std::atomic<std::size_t> head_{0}, tail_{0};  // single producer (the loop), single consumer
  std::atomic<std::uint64_t> states_dropped_{0};
  std::atomic<int> newest_pwm_{0};
  std::atomic<std::uint64_t> command_serial_{0};
  int wake_fd_ = -1;
  std::atomic<bool> running_{false};
  std::thread thread_;
};

}  // namespace pendulum::lli::hw
