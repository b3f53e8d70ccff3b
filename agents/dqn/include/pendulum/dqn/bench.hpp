#pragma once
// `pendulum-dqn bench`: learner speed on this machine, as one JSON line.
#include <string>
#include <vector>

namespace pendulum::dqn {

struct BenchOptions {
  std::vector<int> batches{64, 1024};
  int threads = 0;            // 0 = what training would use for that batch (DqnConfig::threads auto)
  double seconds = 2.0;       // per figure; the median of 10 slices is reported
  bool target_cache = false;  // also measure the update with the target cache (not PyTorch's update)
};

std::string run_bench(const BenchOptions& options);

}  // namespace pendulum::dqn
