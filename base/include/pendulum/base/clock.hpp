#pragma once
// The one notion of time of the daemon and the rig (lli/core, lli/hw), injectable so that
// time-dependent logic is tested without sleeping: the real clock, a hand-driven one for tests,
// and the simulated rig (lli/hw SimRig), which advances its physics instead of sleeping.
#include <cstdint>

namespace pendulum::base {

inline constexpr std::int64_t kNsPerS = 1'000'000'000;
inline constexpr std::int64_t seconds_to_ns(double s) { return static_cast<std::int64_t>(s * 1e9); }

// A loop only ever asks "what time is it" and "wake me at t".
class Clock {
 public:
  virtual ~Clock() = default;
  virtual std::int64_t now_ns() = 0;
  // Sleeps until the absolute time `deadline_ns` (monotonic, arbitrary origin); returns false if
  // interrupted by a signal before it.
  virtual bool sleep_until(std::int64_t deadline_ns) = 0;
};

// CLOCK_MONOTONIC with clock_nanosleep(TIMER_ABSTIME): absolute deadlines do not drift.
class MonotonicClock final : public Clock {
 public:
  std::int64_t now_ns() override;
  bool sleep_until(std::int64_t deadline_ns) override;
};

// Time moves only when told to: sleep_until() jumps to the deadline (plus an optional lateness).
class ManualClock final : public Clock {
 public:
  explicit ManualClock(std::int64_t start_ns = 0) : now_(start_ns) {}
  std::int64_t now_ns() override { return now_; }
  bool sleep_until(std::int64_t deadline_ns) override {
    if (deadline_ns > now_) now_ = deadline_ns;
    now_ += lateness_ns;
    return true;
  }
  void advance(std::int64_t ns) { now_ += ns; }
  std::int64_t lateness_ns = 0;

 private:
  std::int64_t now_;
};

}  // namespace pendulum::base
