#pragma once
// The rig's pins behind the smallest interfaces the control loop needs. Implementations: libgpiod
// and sysfs PWM (gpiod_io.hpp, sysfs_pwm.hpp), the simulated rig (sim_rig.hpp), and fakes for tests
// (fake_io.hpp). Every call is allocation-free so it may run inside the real-time loop.
#include <cstddef>
#include <cstdint>
#include <span>

namespace pendulum::lli::hw {

// A level input (limit switch). read() is the logical level: true = active (switch pressed),
// whatever the electrical polarity; the implementation applies active-low.
class DigitalIn {
 public:
  virtual ~DigitalIn() = default;
  virtual bool read() = 0;
};

// A level output (motor direction, motor-driver enable). level() is the last level written, so a
// test can check what a pin was left at.
class DigitalOut {
 public:
  virtual ~DigitalOut() = default;
  virtual void write(bool high) = 0;
  virtual bool level() const = 0;
  // Drives the line low from anywhere, including a fatal-signal handler: must not throw, allocate
  // or lock. Implementations whose write() can throw override it.
  virtual void force_low() noexcept { write(false); }
};

// A PWM output with a fixed period; duty is a fraction in [0, 1] (clamped).
class PwmOut {
 public:
  virtual ~PwmOut() = default;
  virtual void set_duty(double fraction) = 0;
  virtual double duty() const = 0;
  virtual void set_enabled(bool on) = 0;
  virtual bool enabled() const = 0;
};

// One level change of one line of an edge source; `line` indexes the source's lines (for an
// encoder: 0 = A, 1 = B). `level` is the line's level after the edge.
struct EdgeEvent {
  std::int64_t t_ns = 0;
  std::uint8_t line = 0;
  bool level = false;
};

// Edge events of a group of lines (one quadrature encoder), delivered in time order.
class EdgeSource {
 public:
  virtual ~EdgeSource() = default;
  // Current levels, bit i = line i (used once, to seed the decoder).
  virtual std::uint8_t levels() = 0;
  // Moves pending events into `out` without blocking; returns how many.
  virtual std::size_t read_edges(std::span<EdgeEvent> out) = 0;
  // Blocks until events may be pending or the timeout passes. Sources that are pumped from the
  // control loop (the simulated rig) return immediately.
  virtual bool wait_edges(std::int64_t timeout_ns) = 0;
  // Events the source had to drop (a full buffer): they make the count wrong, so they are reported.
  virtual std::uint64_t dropped() const = 0;
};

}  // namespace pendulum::lli::hw
