#include "pendulum/dqn/bench.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <chrono>
#include <functional>
#include <random>

#include "pendulum/dqn/config.hpp"
#include "pendulum/dqn/learner.hpp"

namespace pendulum::dqn {
namespace {

using clock = std::chrono::steady_clock;

// Runs `work` (which does `unit` operations per call) for ~seconds in 10 slices; median rate.
double median_rate(double seconds, double unit, const std::function<void()>& work) {
  for (int i = 0; i < 3; ++i) work();  // warm caches, page in buffers
  std::vector<double> rates;
  for (int s = 0; s < 10; ++s) {
    const auto t0 = clock::now();
    int calls = 0;
    do {
      work();
      ++calls;
    } while (std::chrono::duration<double>(clock::now() - t0).count() < seconds / 10);
    rates.push_back(calls * unit / std::chrono::duration<double>(clock::now() - t0).count());
  }
  std::nth_element(rates.begin(), rates.begin() + 5, rates.end());
  return rates[5];
}

void fill_random(ReplayBuffer& buffer, std::mt19937_64& rng) {
  std::normal_distribution<float> n(0.0f, 1.0f);
  std::uniform_int_distribution<int> a(0, 2);
  float o[5], o2[5];
  for (int i = 0; i < buffer.capacity(); ++i) {
    for (int j = 0; j < 5; ++j) o[j] = n(rng), o2[j] = n(rng);
    buffer.add(o, a(rng), n(rng), o2, i % 97 == 0);
  }
}

double update_rate(int batch, int threads, bool cache, double seconds, const ReplayBuffer& buffer) {
  LearnerConfig lc;
  lc.batch_size = batch;
  lc.threads = threads;
  lc.target_cache = cache;
  lc.replay_capacity = buffer.capacity();
  Learner learner(lc, 1);
  std::mt19937_64 rng(2);
  std::vector<std::int32_t> idx(batch);
  int steps = 0;
  return median_rate(seconds, 1.0, [&] {
    buffer.sample(rng, idx.data(), batch);
    learner.update(buffer, idx.data());
    // The paper's target interval, so that the cache pays what it would in training.
    if (++steps % 1000 == 0) learner.update_target(1.0);
  });
}

double gemm_gflops(int threads, double seconds) {
  const int n = 1024;
  nn::Matrix W = nn::Matrix::Random(256, 256), X = nn::Matrix::Random(256, n), Y(256, n);
  nn::ShardPool pool(threads);
  struct Ctx {
    nn::Matrix *W, *X, *Y;
    int n, k;
  } ctx{&W, &X, &Y, n, threads};
  auto job = [](void* p, int s) {
    auto& c = *static_cast<Ctx*>(p);
    const int b = c.n * s / c.k, e = c.n * (s + 1) / c.k;
    c.Y->middleCols(b, e - b).noalias() = *c.W * c.X->middleCols(b, e - b);
  };
  return median_rate(seconds, 2.0 * 256 * 256 * n * 1e-9, [&] { pool.run(job, &ctx); });
}

}  // namespace

std::string run_bench(const BenchOptions& o) {
  ReplayBuffer buffer(50000, 5);
  std::mt19937_64 rng(1);
  fill_random(buffer, rng);
  std::string rates, cached, threads_used, flops;
  for (int batch : o.batches) {
    DqnConfig c;
    c.batch_size = batch;
    c.threads = o.threads;
    const int t = c.resolved_threads();
    const auto sep = rates.empty() ? "" : ", ";
    rates += fmt::format("{}\"{}\": {:.1f}", sep, batch, update_rate(batch, t, false, o.seconds, buffer));
    if (o.target_cache)
      cached += fmt::format("{}\"{}\": {:.1f}", sep, batch, update_rate(batch, t, true, o.seconds, buffer));
    threads_used += fmt::format("{}\"{}\": {}", sep, batch, t);
    // Forward of target and online network, backward (dW and dX except at the input).
    const double macs = 5.0 * 256 + 256.0 * 256 + 256.0 * 3;
    flops += fmt::format("{}\"{}\": {:.4f}", sep, batch, (2 * macs * batch * 4 - 2 * 5.0 * 256 * batch) * 1e-9);
  }
  // Greedy actions: one observation through the network, as in `run` and the evaluation.
  LearnerConfig lc;
  lc.batch_size = 1;
  Learner learner(lc, 3);
  float obs[5] = {0.01f, -0.2f, 0.9f, 0.43f, 1.5f};
  volatile int sink = 0;
  const double greedy = median_rate(o.seconds, 100.0, [&] {
    for (int i = 0; i < 100; ++i) {
      obs[4] = float(i) * 0.01f;
      sink = sink + learner.greedy_action(obs);
    }
  });
  const double g1 = gemm_gflops(1, o.seconds), g2 = gemm_gflops(2, o.seconds);
  std::string out = fmt::format("{{\"grad_steps_per_s\": {{{}}}, \"threads\": {{{}}}", rates, threads_used);
  if (o.target_cache) out += fmt::format(", \"grad_steps_per_s_target_cache\": {{{}}}", cached);
  out += fmt::format(", \"update_gflop\": {{{}}}, \"greedy_actions_per_s\": {:.0f}, "
                     "\"gemm_gflops\": {{\"1\": {:.1f}, \"2\": {:.1f}}}, \"gemm_shape\": \"256x256x1024 float32\"}}",
                     flops, greedy, g1, g2);
  return out;
}

}  // namespace pendulum::dqn
