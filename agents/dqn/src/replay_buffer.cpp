#include "pendulum/dqn/replay_buffer.hpp"

#include <algorithm>
#include <stdexcept>

namespace pendulum::dqn {

ReplayBuffer::ReplayBuffer(int capacity, int observation_size)
    : capacity_(capacity), obs_size_(observation_size),
      obs_(std::size_t(capacity) * observation_size), next_obs_(obs_.size()), reward_(capacity),
      action_(capacity), done_(capacity), serial_(capacity) {
  if (capacity <= 0 || observation_size <= 0)
    throw std::invalid_argument("replay buffer capacity and observation size must be positive");
}

void ReplayBuffer::add(const float* o, int a, float r, const float* o2, bool done) {
  const std::size_t at = std::size_t(position_) * obs_size_;
  std::copy(o, o + obs_size_, obs_.begin() + at);
  std::copy(o2, o2 + obs_size_, next_obs_.begin() + at);
  action_[position_] = std::uint8_t(a);
  reward_[position_] = r;
  done_[position_] = done ? 1 : 0;
  serial_[position_] = ++added_;
  if (++position_ == capacity_) {
    position_ = 0;
    full_ = true;
  }
}

void ReplayBuffer::sample(std::mt19937_64& rng, std::int32_t* indices, int n) const {
  if (size() == 0) throw std::logic_error("sampling from an empty replay buffer");
  std::uniform_int_distribution<std::int32_t> pick(0, size() - 1);
  for (int i = 0; i < n; ++i) indices[i] = pick(rng);
}

void ReplayBuffer::restore_counters(int position, bool full, std::uint64_t added) {
  if (position < 0 || position >= capacity_) throw std::invalid_argument("replay position out of range");
  position_ = position;
  full_ = full;
  added_ = added;
}

}  // namespace pendulum::dqn
