#pragma once
// Tests of a cross build run under an emulator (qemu user mode; tests/emulation.cmake sets
// PENDULUM_EMULATED and PENDULUM_TIME_SCALE for them). Waits scale by time_scale(); a test whose
// premise is wall-clock timing that emulation cannot hold calls skip_if_emulated(reason), which
// prints the reason and exits 77 (ctest: skipped). Natively both are no-ops (scale 1).
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <string>

namespace pendulum::testing {

inline double time_scale() {
  const char* s = std::getenv("PENDULUM_TIME_SCALE");
  const double v = s ? std::atof(s) : 1.0;
  return v >= 1.0 ? v : 1.0;
}

template <class Rep, class Period>
std::chrono::steady_clock::duration scaled(std::chrono::duration<Rep, Period> d) {
  return std::chrono::duration_cast<std::chrono::steady_clock::duration>(d * time_scale());
}

inline bool emulated() {
  const char* e = std::getenv("PENDULUM_EMULATED");
  return e && *e;
}

inline void skip_if_emulated(const std::string& reason) {
  if (!emulated()) return;
  std::printf("SKIPPED: under emulation (%s): %s\n", std::getenv("PENDULUM_EMULATED"), reason.c_str());
  std::fflush(stdout);
  std::_Exit(77);
}

}  // namespace pendulum::testing
