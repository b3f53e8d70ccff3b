#pragma once
// Quadrature decoding x4: every edge of A or B is one count. State bits: bit 0 = A, bit 1 = B.
// Forward (+1) runs 00 -> 01 -> 11 -> 10 -> 00 (A leads B). A change of both bits at once is an
// illegal transition: its direction is unknowable, so the count is left alone and the event is
// counted in illegal(), to be reported, never silently absorbed. An edge that does not change the
// state (a line "rising" while already high) means the source lost the edge in between; it is
// counted in redundant().
#include <array>
#include <atomic>
#include <cstdint>
#include <span>
#include <thread>

#include "pendulum/lli/hw/io.hpp"

namespace pendulum::lli::hw {

class QuadratureDecoder {
 public:
  explicit QuadratureDecoder(std::uint8_t initial_ab = 0) : state_(initial_ab & 3u) {}

  void on_state(std::uint8_t ab) {
    ab &= 3u;
    const std::int8_t d = kTable[(state_ << 2) | ab];
    if (d == kIllegal) {
      ++illegal_;
    } else if (d == 0) {
      ++redundant_;
    } else {
      count_ += d;
    }
    state_ = ab;
  }
  void on_edge(int line, bool level) {
    const std::uint8_t bit = static_cast<std::uint8_t>(1u << line);
    on_state(level ? (state_ | bit) : (state_ & ~bit));
  }

  std::int64_t count() const { return count_; }
  std::uint64_t illegal() const { return illegal_; }
  std::uint64_t redundant() const { return redundant_; }
  std::uint8_t state() const { return state_; }

  // Gray code of a count, i.e. the AB state an encoder shows at that count (for the simulated rig).
  static constexpr std::uint8_t gray(std::int64_t count) {
    constexpr std::array<std::uint8_t, 4> seq{0b00, 0b01, 0b11, 0b10};
    return seq[static_cast<std::size_t>(((count % 4) + 4) % 4)];
  }

 private:
  static constexpr std::int8_t kIllegal = 2;
  // Index (previous << 2) | current.
  static constexpr std::array<std::int8_t, 16> kTable{
      0,  +1, -1, kIllegal,   // from 00
      -1, 0,  kIllegal, +1,   // from 01
      +1, kIllegal, 0,  -1,   // from 10
      kIllegal, -1, +1, 0};   // from 11
  std::uint8_t state_;
  std::int64_t count_ = 0;
  std::uint64_t illegal_ = 0;
  std::uint64_t redundant_ = 0;
};

// What the control loop reads of one encoder each tick.
struct EncoderReading {
  std::int64_t count = 0;
  std::uint64_t edges = 0;      // events decoded so far
  std::uint64_t illegal = 0;    // both lines changed at once
  std::uint64_t redundant = 0;  // an edge was lost (same level twice)
  std::uint64_t dropped = 0;    // the source's buffer overflowed
  bool healthy() const { return illegal == 0 && redundant == 0 && dropped == 0; }
};

// An edge source plus its decoder. poll() drains the source and decodes in the caller's thread
// (the simulated rig, pumped from the control loop). start_thread() instead decodes in a thread
// of its own that blocks on the source: the kernel's GPIO event buffer holds only 16 edges per
// line, which a 20 ms loop would overflow at a few hundred edges per second.
class Encoder {
 public:
  explicit Encoder(EdgeSource& source);
  ~Encoder();
  Encoder(const Encoder&) = delete;
  Encoder& operator=(const Encoder&) = delete;

  void poll();                   // no-op while the thread runs
  EncoderReading read() const;   // lock-free snapshot; safe from any thread
  void start_thread(int fifo_priority = 0);  // > 0: SCHED_FIFO (a failure is logged by the caller)
  bool thread_realtime() const { return thread_realtime_; }
  void stop_thread();

 private:
  void drain();
  EdgeSource& source_;
  QuadratureDecoder decoder_;
  std::uint64_t edges_ = 0;
  std::array<EdgeEvent, 256> buffer_{};
  std::atomic<std::int64_t> count_{0};
  std::atomic<std::uint64_t> edges_pub_{0}, illegal_{0}, redundant_{0};
  std::atomic<bool> running_{false};
  bool thread_realtime_ = false;
  std::thread thread_;
};

}  // namespace pendulum::lli::hw
