#pragma once
// The DQN learner of the paper (§4): online and target networks, Adam, and one gradient step on a
// sampled batch (Huber loss on Q(s, a) - (r + γ (1 - done) max_a' Q_target(s', a')), gradient-norm
// clipping). Buffers are allocated once; update() does not allocate.
//
// Threads: the batch is split in `threads` column shards; each shard runs the whole target /
// forward / backward pipeline on its columns with its own workspace and gradient, and the caller
// sums the shard gradients in a fixed order (deterministic for a given thread count).
#include <cstdint>
#include <memory>
#include <vector>

#include "pendulum/dqn/replay_buffer.hpp"
#include "pendulum/nn/mlp.hpp"
#include "pendulum/nn/optim.hpp"
#include "pendulum/nn/shard_pool.hpp"

namespace pendulum::dqn {

struct LearnerConfig {
  std::vector<int> sizes{5, 256, 256, 3};
  nn::Init init = nn::Init::pytorch;
  nn::AdamConfig adam{};
  float gamma = 0.995f;
  float max_grad_norm = 10.0f;
  bool double_dqn = false;
  int batch_size = 1024;
  int threads = 1;
  // Keep Q_target(s') per replay slot until the next target update. Exact (the same numbers the
  // target network would give), and it removes one of the four big GEMMs of a step. Only for hard
  // target copies: with Polyak averaging the target changes at every update.
  bool target_cache = false;
  int replay_capacity = 0;  // needed by the cache
};

struct UpdateStats {
  float loss = 0.0f;
  float grad_norm = 0.0f;  // before clipping
};

// Q_target(s') for every replay slot, valid while (serial, version) match the buffer and target.
struct TargetCache {
  std::uint64_t target_version = 1;
  std::vector<float> q;                 // actions per slot
  std::vector<std::uint64_t> serial;    // ReplayBuffer::serial of the slot when computed
  std::vector<std::uint64_t> version;   // target_version when computed
};

class Learner {
 public:
  Learner(const LearnerConfig& config, std::uint64_t init_seed);
  ~Learner();
  Learner(const Learner&) = delete;
  Learner& operator=(const Learner&) = delete;

  // One gradient step on the transitions buffer[indices[0 .. batch_size-1]].
  UpdateStats update(const ReplayBuffer& buffer, const std::int32_t* indices);
  // tau = 1: target <- online; else target <- tau online + (1 - tau) target (SB3's polyak_update).
  void update_target(double tau);

  int greedy_action(const float* observation);
  void q_values(const float* observation, float* out);  // output_size() values

  const LearnerConfig& config() const { return config_; }
  nn::Mlp& online() { return online_; }
  nn::Mlp& target() { return target_; }
  const nn::Mlp& online() const { return online_; }
  const nn::Mlp& target() const { return target_; }
  nn::Adam& optimizer() { return adam_; }
  const nn::Adam& optimizer() const { return adam_; }
  std::int64_t gradient_steps() const { return adam_.steps; }
  bool caches_target() const { return config_.target_cache; }
  TargetCache& target_cache() { return cache_; }
  const TargetCache& target_cache() const { return cache_; }

 private:
  struct Shard;
  static void shard_job(void* self, int shard);
  void run_shard(int shard);
  void refresh_cache();

  LearnerConfig config_;
  nn::Mlp online_, target_;
  nn::Adam adam_;
  std::vector<std::unique_ptr<Shard>> shards_;
  nn::ShardPool pool_;
  TargetCache cache_;
  nn::MlpWorkspace cache_ws_;
  std::vector<std::int32_t> stale_;
  nn::Vector greedy_a_, greedy_b_;
  // The batch being processed (set by update()).
  const ReplayBuffer* buffer_ = nullptr;
  const std::int32_t* indices_ = nullptr;
};

}  // namespace pendulum::dqn
