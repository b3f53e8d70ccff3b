#include "pendulum/base/clock.hpp"

#include <time.h>

#include <cerrno>

namespace pendulum::base {

std::int64_t MonotonicClock::now_ns() {
  timespec ts{};
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return std::int64_t(ts.tv_sec) * 1'000'000'000 + ts.tv_nsec;
}

bool MonotonicClock::sleep_until(std::int64_t deadline_ns) {
  timespec ts{};
  ts.tv_sec = deadline_ns / 1'000'000'000;
  ts.tv_nsec = deadline_ns % 1'000'000'000;
  // clock_nanosleep returns the error number instead of setting errno.
  const int rc = clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &ts, nullptr);
  return rc == 0;
}

}  // namespace pendulum::base
