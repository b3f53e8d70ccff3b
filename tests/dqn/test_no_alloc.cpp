// The training step allocates nothing: Eigen's own check (EIGEN_RUNTIME_NO_MALLOC, this target
// compiles the NN and learner sources itself with it defined) plus a count of operator new.
#include <catch2/catch.hpp>

#include <atomic>
#include <cstdlib>
#include <new>
#include <random>

#include "pendulum/dqn/learner.hpp"
#include "pendulum/dqn/replay_buffer.hpp"

namespace {
std::atomic<bool> g_counting{false};
std::atomic<long> g_news{0};
}  // namespace

void* operator new(std::size_t n) {
  if (g_counting.load()) ++g_news;
  if (void* p = std::malloc(n ? n : 1)) return p;
  throw std::bad_alloc();
}
void operator delete(void* p) noexcept { std::free(p); }
void operator delete(void* p, std::size_t) noexcept { std::free(p); }

using namespace pendulum;

TEST_CASE("Learner::update and update_target do not allocate") {
  dqn::ReplayBuffer buffer(5000, 5);
  std::mt19937_64 rng(1);
  std::normal_distribution<float> n(0.0f, 1.0f);
  for (int i = 0; i < 5000; ++i) {
    float o[5], o2[5];
    for (int j = 0; j < 5; ++j) o[j] = n(rng), o2[j] = n(rng);
    buffer.add(o, i % 3, n(rng), o2, i % 50 == 0);
  }
  struct Case {
    int batch, threads;
    bool cache, double_dqn;
  };
  for (const Case c : {Case{64, 1, false, false}, Case{1024, 2, false, false}, Case{256, 2, true, false},
                       Case{128, 1, true, true}, Case{1024, 2, false, true}}) {
    dqn::LearnerConfig lc;
    lc.batch_size = c.batch;
    lc.threads = c.threads;
    lc.target_cache = c.cache;
    lc.double_dqn = c.double_dqn;
    lc.replay_capacity = buffer.capacity();
    dqn::Learner learner(lc, 1);
    std::vector<std::int32_t> idx(c.batch);
    float obs[5] = {0.1f, 0.0f, 1.0f, 0.0f, 0.0f};
    learner.greedy_action(obs);  // sizes its buffers once
    INFO("batch " << c.batch << ", threads " << c.threads << ", cache " << c.cache << ", double " << c.double_dqn);
    g_news = 0;
    g_counting = true;
    Eigen::internal::set_is_malloc_allowed(false);
    for (int s = 0; s < 5; ++s) {
      buffer.sample(rng, idx.data(), c.batch);
      learner.update(buffer, idx.data());
      if (s == 2) learner.update_target(1.0);
      learner.greedy_action(obs);
    }
    Eigen::internal::set_is_malloc_allowed(true);
    g_counting = false;
    CHECK(g_news.load() == 0);
    CHECK(learner.gradient_steps() == 5);
  }
}
