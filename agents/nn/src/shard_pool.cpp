#include "pendulum/nn/shard_pool.hpp"

#include <sched.h>

#include <algorithm>
#include <stdexcept>

namespace pendulum::nn {

int usable_cpus() {
  cpu_set_t set;
  CPU_ZERO(&set);
  if (::sched_getaffinity(0, sizeof set, &set) == 0) return std::max(1, CPU_COUNT(&set));
  return int(std::max(1u, std::thread::hardware_concurrency()));  // no affinity interface
}

ShardPool::ShardPool(int shards) : shards_(shards) {
  if (shards < 1) throw std::invalid_argument("a shard pool needs at least one shard");
  for (int k = 1; k < shards; ++k) threads_.emplace_back([this, k] { worker(k); });
}

ShardPool::~ShardPool() {
  {
    std::lock_guard lock(mutex_);
    stop_ = true;
  }
  start_.notify_all();
  for (auto& t : threads_) t.join();
}

void ShardPool::run(Job job, void* context) {
  if (shards_ == 1) {
    job(context, 0);
    return;
  }
  {
    std::lock_guard lock(mutex_);
    job_ = job;
    context_ = context;
    running_ = shards_ - 1;
    ++generation_;
  }
  start_.notify_all();
  job(context, 0);
  std::unique_lock lock(mutex_);
  done_.wait(lock, [this] { return running_ == 0; });
}

void ShardPool::worker(int shard) {
  std::uint64_t seen = 0;
  for (;;) {
    Job job;
    void* context;
    {
      std::unique_lock lock(mutex_);
      start_.wait(lock, [&] { return stop_ || generation_ != seen; });
      if (stop_) return;
      seen = generation_;
      job = job_;
      context = context_;
    }
    job(context, shard);
    {
      std::lock_guard lock(mutex_);
      if (--running_ == 0) done_.notify_one();
    }
  }
}

}  // namespace pendulum::nn
