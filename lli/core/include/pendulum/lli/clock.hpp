#pragma once
// The daemon's notion of time, injectable so that real-time logic is tested without sleeping.
#include <cstdint>

namespace pendulum::lli {

inline constexpr std::int64_t kNsPerS = 1'000'000'000;
inline constexpr std::int64_t seconds_to_ns(double s) { return static_cast<std::int64_t>(s * 1e9); }

// The loop only ever asks "what time is it" and "wake me at t": the simulated rig stands in for
// the clock and advances its physics instead of sleeping, and tests drive time by hand.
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

// Absolute-deadline tick scheduling: after each tick, where the next deadline is and how many
// periods it spans (deadlines that have already passed are skipped and counted as overruns, so
// the twin's plant time keeps pace with the wall clock).
class TickScheduler {
 public:
  TickScheduler(std::int64_t period_ns, std::int64_t start_ns)
      : period_(period_ns), next_(start_ns + period_ns) {}
  std::int64_t next_deadline() const { return next_; }
  // Call when woken for next_deadline() at time `now`. Returns the periods this tick covers
  // (1 unless ticks were missed) and moves the deadline on.
  std::uint32_t on_wake(std::int64_t now) {
    std::uint32_t periods = pending_periods_;
    pending_periods_ = 1;
    const std::int64_t late = now - next_;
    if (late > max_lateness_) max_lateness_ = late;
    next_ += period_;
    return periods;
  }
  // Call after the tick's work: if the next deadline has already passed, skip it.
  void after_tick(std::int64_t now) {
    if (now < next_) return;
    const std::int64_t missed = (now - next_) / period_ + 1;
    overruns_ += std::uint64_t(missed);
    next_ += missed * period_;
    pending_periods_ += std::uint32_t(missed);
  }
  std::uint64_t overruns() const { return overruns_; }
  std::int64_t max_lateness_ns() const { return max_lateness_; }

 private:
  std::int64_t period_;
  std::int64_t next_;
  std::uint32_t pending_periods_ = 1;
  std::uint64_t overruns_ = 0;
  std::int64_t max_lateness_ = 0;
};

}  // namespace pendulum::lli
