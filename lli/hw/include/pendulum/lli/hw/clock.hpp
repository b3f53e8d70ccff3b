#pragma once
// Monotonic time for the real-time loop. The loop only ever asks "what time is it" and "wake me
// at t", so the simulated rig can stand in for the clock and advance its physics instead of
// sleeping: tests then run the whole hardware path faster than real time and deterministically.
#include <cstdint>

namespace pendulum::lli::hw {

class Clock {
 public:
  virtual ~Clock() = default;
  virtual std::int64_t now_ns() = 0;                   // monotonic, arbitrary origin
  virtual void sleep_until_ns(std::int64_t t_ns) = 0;  // returns at or after t_ns
};

// CLOCK_MONOTONIC with absolute-deadline sleeps (no drift from accumulated relative sleeps).
class MonotonicClock final : public Clock {
 public:
  std::int64_t now_ns() override;
  void sleep_until_ns(std::int64_t t_ns) override;
};

// For tests: time moves only when told to (or when slept through).
class ManualClock final : public Clock {
 public:
  explicit ManualClock(std::int64_t start_ns = 0) : now_(start_ns) {}
  std::int64_t now_ns() override { return now_; }
  void sleep_until_ns(std::int64_t t_ns) override {
    if (t_ns > now_) now_ = t_ns;
  }
  void advance_ns(std::int64_t d) { now_ += d; }

 private:
  std::int64_t now_;
};

inline constexpr std::int64_t kNsPerS = 1'000'000'000;
inline constexpr std::int64_t seconds_to_ns(double s) { return static_cast<std::int64_t>(s * 1e9); }

}  // namespace pendulum::lli::hw
