#pragma once
// A fixed set of threads that run the same function on K shards of a batch (data parallel: the
// batch-1024 DQN update splits its columns in two). The caller runs shard 0 itself. No allocation
// per run: the job is a plain function pointer and a context pointer.
#include <condition_variable>
#include <cstdint>
#include <mutex>
#include <thread>
#include <vector>

namespace pendulum::nn {

// The CPUs this process may run on (sched_getaffinity: a Slurm job's, taskset's or a cgroup
// cpuset's share of the machine), at least 1. Not std::thread::hardware_concurrency(), which counts
// the machine's cores: a 1-CPU job that starts two busy threads only makes them take turns.
int usable_cpus();

class ShardPool {
 public:
  using Job = void (*)(void* context, int shard);
  explicit ShardPool(int shards);
  ~ShardPool();
  ShardPool(const ShardPool&) = delete;
  ShardPool& operator=(const ShardPool&) = delete;

  int shards() const { return shards_; }
  // Runs job(context, k) for k = 0 .. shards-1 and returns when all have finished.
  void run(Job job, void* context);

 private:
  void worker(int shard);
  int shards_;
  std::vector<std::thread> threads_;
  std::mutex mutex_;
  std::condition_variable start_;
  std::condition_variable done_;
  Job job_ = nullptr;
  void* context_ = nullptr;
  std::uint64_t generation_ = 0;
  int running_ = 0;
  bool stop_ = false;
};

}  // namespace pendulum::nn
