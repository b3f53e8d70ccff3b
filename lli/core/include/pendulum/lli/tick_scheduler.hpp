#pragma once
// The real-time loop's schedule (lli/core Server), on the deadlines of a base::Clock.
#include <cstdint>

namespace pendulum::lli {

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
