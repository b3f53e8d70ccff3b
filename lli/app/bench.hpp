#pragma once
#include <string>

namespace pendulum::lli {

struct BenchOptions {
  int steps = 20000;     // measured round trips per case (after a warm-up)
  std::string endpoint;  // empty: in-process daemons on tcp loopback and ipc://
};

// Prints median, 99th percentile and steps/s of lockstep step round trips; returns 0.
int run_bench(const BenchOptions& options);

}  // namespace pendulum::lli
