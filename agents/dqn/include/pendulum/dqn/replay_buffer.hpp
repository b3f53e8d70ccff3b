#pragma once
// The replay buffer of the paper (§4) (SB3's ReplayBuffer without memory optimisation): a ring of
// (o, a, r, o', done) in structure-of-arrays form, sampled uniformly with replacement.
#include <cstdint>
#include <random>
#include <vector>

namespace pendulum::dqn {

class ReplayBuffer {
 public:
  ReplayBuffer(int capacity, int observation_size);

  void add(const float* observation, int action, float reward, const float* next_observation,
           bool done);
  int size() const { return full_ ? capacity_ : position_; }
  int capacity() const { return capacity_; }
  int position() const { return position_; }  // next slot to be written
  bool full() const { return full_; }
  int observation_size() const { return obs_size_; }

  // Uniform indices in [0, size()), with replacement (as SB3's np.random.randint).
  void sample(std::mt19937_64& rng, std::int32_t* indices, int n) const;

  const float* observation(int i) const { return &obs_[std::size_t(i) * obs_size_]; }
  const float* next_observation(int i) const { return &next_obs_[std::size_t(i) * obs_size_]; }
  int action(int i) const { return action_[i]; }
  float reward(int i) const { return reward_[i]; }
  bool done(int i) const { return done_[i] != 0; }
  // Which insertion filled slot i (1-based; 0 = empty): lets caches tell a rewritten slot.
  std::uint64_t serial(int i) const { return serial_[i]; }
  std::uint64_t added() const { return added_; }

  // Raw storage, for checkpoints.
  std::vector<float>& observations() { return obs_; }
  std::vector<float>& next_observations() { return next_obs_; }
  std::vector<std::uint8_t>& actions() { return action_; }
  std::vector<float>& rewards() { return reward_; }
  std::vector<std::uint8_t>& dones() { return done_; }
  std::vector<std::uint64_t>& serials() { return serial_; }
  const std::vector<float>& observations() const { return obs_; }
  const std::vector<float>& next_observations() const { return next_obs_; }
  const std::vector<std::uint8_t>& actions() const { return action_; }
  const std::vector<float>& rewards() const { return reward_; }
  const std::vector<std::uint8_t>& dones() const { return done_; }
  const std::vector<std::uint64_t>& serials() const { return serial_; }
  void restore_counters(int position, bool full, std::uint64_t added);

 private:
  int capacity_;
  int obs_size_;
  int position_ = 0;
  bool full_ = false;
  std::uint64_t added_ = 0;
  std::vector<float> obs_, next_obs_, reward_;
  std::vector<std::uint8_t> action_, done_;
  std::vector<std::uint64_t> serial_;
};

}  // namespace pendulum::dqn
