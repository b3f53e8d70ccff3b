#include "pendulum/dqn/learner.hpp"

#include "pendulum/nn/denormals.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace pendulum::dqn {

struct Learner::Shard {
  int begin = 0, end = 0;  // batch columns
  nn::MlpWorkspace online_ws, target_ws;
  nn::Mlp grad;
  std::vector<float> y;    // TD targets
  double loss_sum = 0.0;
};

Learner::Learner(const LearnerConfig& c, std::uint64_t init_seed)
    : config_(c), online_(c.sizes), target_(c.sizes), pool_(std::max(1, std::min(c.threads, c.batch_size))) {
  if (c.batch_size <= 0) throw std::invalid_argument("batch size must be positive");
  std::mt19937_64 rng(init_seed);
  nn::initialise(online_, c.init, rng);
  target_.flat() = online_.flat();
  adam_ = nn::Adam(online_.parameter_count(), c.adam);
  const int k = pool_.shards();
  for (int s = 0; s < k; ++s) {
    auto sh = std::make_unique<Shard>();
    sh->begin = int(std::int64_t(c.batch_size) * s / k);
    sh->end = int(std::int64_t(c.batch_size) * (s + 1) / k);
    const int m = sh->end - sh->begin;
    sh->online_ws = nn::MlpWorkspace(c.sizes, m);
    sh->target_ws = nn::MlpWorkspace(c.sizes, m);
    sh->grad = nn::Mlp(c.sizes);
    sh->y.resize(m);
    shards_.push_back(std::move(sh));
  }
  if (c.target_cache) {
    if (c.replay_capacity <= 0) throw std::invalid_argument("the target cache needs the replay capacity");
    cache_.q.assign(std::size_t(c.replay_capacity) * online_.output_size(), 0.0f);
    cache_.serial.assign(c.replay_capacity, 0);
    cache_.version.assign(c.replay_capacity, 0);
    cache_ws_ = nn::MlpWorkspace(c.sizes, c.batch_size);
    stale_.resize(c.batch_size);
  }
}

Learner::~Learner() = default;

void Learner::update_target(double tau) {
  if (tau >= 1.0)
    target_.flat() = online_.flat();
  else
    target_.flat() = float(1.0 - tau) * target_.flat() + float(tau) * online_.flat();
  ++cache_.target_version;
}

int Learner::greedy_action(const float* observation) {
  return nn::argmax_action(online_, observation, greedy_a_, greedy_b_);
}

void Learner::q_values(const float* observation, float* out) {
  nn::MlpWorkspace ws(online_.sizes(), 1);
  ws.input(1) = nn::ConstMatrixMap(observation, online_.input_size(), 1);
  const auto q = ws.forward(online_, 1);
  for (int a = 0; a < online_.output_size(); ++a) out[a] = q(a, 0);
}

void Learner::refresh_cache() {
  const ReplayBuffer& buf = *buffer_;
  const int na = online_.output_size();
  int stale = 0;
  for (int i = 0; i < config_.batch_size; ++i) {
    const int slot = indices_[i];
    if (cache_.serial[slot] == buf.serial(slot) && cache_.version[slot] == cache_.target_version)
      continue;
    cache_.serial[slot] = buf.serial(slot);  // marks it, so a repeated index is computed once
    cache_.version[slot] = cache_.target_version;
    stale_[stale++] = slot;
  }
  if (stale == 0) return;
  auto in = cache_ws_.input(stale);
  for (int j = 0; j < stale; ++j)
    in.col(j) = nn::ConstVectorMap(buf.next_observation(stale_[j]), in.rows());
  const auto q = cache_ws_.forward(target_, stale);
  for (int j = 0; j < stale; ++j)
    for (int a = 0; a < na; ++a) cache_.q[std::size_t(stale_[j]) * na + a] = q(a, j);
}

void Learner::shard_job(void* self, int shard) {
  const nn::FlushDenormals ftz;  // per thread; see denormals.hpp
  static_cast<Learner*>(self)->run_shard(shard);
}

void Learner::run_shard(int k) {
  Shard& sh = *shards_[k];
  const ReplayBuffer& buf = *buffer_;
  const std::int32_t* idx = indices_ + sh.begin;
  const int m = sh.end - sh.begin;
  const int na = online_.output_size();
  const int obs = online_.input_size();
  const float gamma = config_.gamma;

  // 1. TD targets y = r + γ (1 - done) Q_target(s', a*), with a* = argmax of the target network
  //    (DQN) or of the online network (double DQN). No gradient flows through y.
  const float* cached = nullptr;
  if (config_.target_cache) {
    cached = cache_.q.data();
  } else {
    auto in = sh.target_ws.input(m);
    for (int j = 0; j < m; ++j) in.col(j) = nn::ConstVectorMap(buf.next_observation(idx[j]), obs);
    sh.target_ws.forward(target_, m);
  }
  const auto q_target = sh.target_ws.output(m);
  auto target_q = [&](int j, int a) {
    return cached ? cached[std::size_t(idx[j]) * na + a] : q_target(a, j);
  };
  if (config_.double_dqn) {
    auto in = sh.online_ws.input(m);
    for (int j = 0; j < m; ++j) in.col(j) = nn::ConstVectorMap(buf.next_observation(idx[j]), obs);
    const auto q_online_next = sh.online_ws.forward(online_, m);
    for (int j = 0; j < m; ++j) {
      Eigen::Index best;
      q_online_next.col(j).maxCoeff(&best);
      sh.y[j] = buf.reward(idx[j]) + (buf.done(idx[j]) ? 0.0f : 1.0f) * gamma * target_q(j, int(best));
    }
  } else {
    for (int j = 0; j < m; ++j) {
      float best = target_q(j, 0);
      for (int a = 1; a < na; ++a) best = std::max(best, target_q(j, a));
      sh.y[j] = buf.reward(idx[j]) + (buf.done(idx[j]) ? 0.0f : 1.0f) * gamma * best;
    }
  }

  // 2. Q(s, a) of the actions taken, Huber loss (mean over the whole batch), its gradient.
  auto in = sh.online_ws.input(m);
  for (int j = 0; j < m; ++j) in.col(j) = nn::ConstVectorMap(buf.observation(idx[j]), obs);
  const auto q = sh.online_ws.forward(online_, m);
  auto dq = sh.online_ws.output_gradient(m);
  dq.setZero();
  const float inv_batch = 1.0f / float(config_.batch_size);
  double loss = 0.0;
  for (int j = 0; j < m; ++j) {
    const int a = buf.action(idx[j]);
    float g;
    loss += nn::huber_term(q(a, j) - sh.y[j], &g);
    dq(a, j) = g * inv_batch;
  }
  sh.loss_sum = loss;

  // 3. Backpropagation into this shard's gradient.
  sh.online_ws.backward(online_, m, sh.grad);
}

UpdateStats Learner::update(const ReplayBuffer& buffer, const std::int32_t* indices) {
  const nn::FlushDenormals ftz;
  buffer_ = &buffer;
  indices_ = indices;
  if (config_.target_cache) refresh_cache();
  pool_.run(&Learner::shard_job, this);

  nn::Vector& g = shards_[0]->grad.flat();
  double loss = shards_[0]->loss_sum;
  for (size_t k = 1; k < shards_.size(); ++k) {
    g += shards_[k]->grad.flat();
    loss += shards_[k]->loss_sum;
  }
  UpdateStats stats;
  stats.loss = float(loss / config_.batch_size);
  stats.grad_norm = nn::clip_grad_norm(g, config_.max_grad_norm);
  adam_.step(online_.flat(), g);
  buffer_ = nullptr;
  indices_ = nullptr;
  return stats;
}

}  // namespace pendulum::dqn
