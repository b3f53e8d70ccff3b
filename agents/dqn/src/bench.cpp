#include "pendulum/dqn/bench.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <chrono>
#include <ctime>
#include <cstdio>
#include <cstdlib>
#include <functional>
#include <memory>
#include <random>

#include "pendulum/dqn/config.hpp"
#include "pendulum/dqn/learner.hpp"
#include "pendulum/nn/kernel.hpp"
#include "pendulum/nn/shard_pool.hpp"

namespace pendulum::dqn {
namespace {

using clock = std::chrono::steady_clock;

// One figure: `work` does `unit` operations per call. Figures are measured in turns, one slice
// of each per round, so that a change of load on the shared machine hits all of them alike.
struct Figure {
  std::string name;
  double unit = 1.0;
  std::function<void()> work;
  std::vector<double> rates;      // per second of wall time
  std::vector<double> cpu_rates;  // per second of this process's CPU time (all threads)
  static double median_of(std::vector<double> r) {
    std::nth_element(r.begin(), r.begin() + r.size() / 2, r.end());
    return r[r.size() / 2];
  }
  double median() const { return median_of(rates); }
  double cpu_median() const { return median_of(cpu_rates); }
};

// CPU time of the process: on a shared machine the wall time includes the time other programs
// had the cores; CPU time counts only ours (the shard threads wait on a condition variable, so
// waiting costs none).
double cpu_seconds() {
  timespec t{};
  ::clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &t);
  return double(t.tv_sec) + 1e-9 * double(t.tv_nsec);
}

void measure(std::vector<Figure*>& figures, double seconds_each) {
  const int rounds = 10;
  for (auto* f : figures)
    for (int i = 0; i < 3; ++i) f->work();  // warm caches, page in buffers, OpenBLAS's buffers
  for (int r = 0; r < rounds; ++r)
    for (auto* f : figures) {
      const auto t0 = clock::now();
      const double c0 = cpu_seconds();
      int calls = 0;
      do {
        f->work();
        ++calls;
      } while (std::chrono::duration<double>(clock::now() - t0).count() < seconds_each / rounds);
      f->rates.push_back(calls * f->unit / std::chrono::duration<double>(clock::now() - t0).count());
      f->cpu_rates.push_back(calls * f->unit / std::max(1e-9, cpu_seconds() - c0));
    }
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

// The paper's update on random transitions (the networks' kernel is fixed at construction).
struct UpdateLoop {
  std::unique_ptr<Learner> learner;
  std::mt19937_64 rng{2};
  std::vector<std::int32_t> idx;
  int steps = 0;
  UpdateLoop(int batch, int threads, bool cache, int capacity, nn::Kernel kernel) : idx(batch) {
    LearnerConfig lc;
    lc.batch_size = batch;
    lc.threads = threads;
    lc.target_cache = cache;
    lc.replay_capacity = capacity;
    nn::set_kernel(kernel);
    learner = std::make_unique<Learner>(lc, 1);
  }
  void step(const ReplayBuffer& buffer) {
    buffer.sample(rng, idx.data(), int(idx.size()));
    learner->update(buffer, idx.data());
    // The paper's target interval, so that the cache pays what it would in training.
    if (++steps % 1000 == 0) learner->update_target(1.0);
  }
};

// The update's big products as the update runs them: 256x256 weights, the batch's 1024 columns
// split over `threads` concurrent shards; `type` 0: W X, 1: dW = D Xᵀ, 2: Wᵀ D.
struct GemmLoop {
  int threads, type;
  nn::Kernel kernel;
  std::vector<nn::Matrix> w, x, y;
  std::unique_ptr<nn::ShardPool> pool;
  GemmLoop(int threads_, int type_, nn::Kernel kernel_) : threads(threads_), type(type_), kernel(kernel_) {
    const int cols = 1024 / threads;
    for (int s = 0; s < threads; ++s) {
      w.push_back(nn::Matrix::Random(256, 256));
      x.push_back(nn::Matrix::Random(256, cols));
      y.push_back(nn::Matrix::Random(256, cols));
    }
    pool = std::make_unique<nn::ShardPool>(threads);
  }
  static void job(void* p, int s) {
    auto& g = *static_cast<GemmLoop*>(p);
    const int n = int(g.x[s].cols());
    float* W = g.w[s].data();
    float* X = g.x[s].data();
    float* Y = g.y[s].data();
    if (g.type == 0) nn::gemm(g.kernel, false, false, 256, n, 256, W, 256, X, 256, 0.0f, Y, 256);
    if (g.type == 1) nn::gemm(g.kernel, false, true, 256, 256, n, Y, 256, X, 256, 0.0f, W, 256);
    if (g.type == 2) nn::gemm(g.kernel, true, false, 256, n, 256, W, 256, Y, 256, 0.0f, X, 256);
  }
  void run() { pool->run(&GemmLoop::job, this); }
};

constexpr const char* kProducts[3] = {"W*X", "dW=D*X^T", "W^T*D"};

// Floating-point operations of one update without the target cache: forward of the target and the
// online network, backward (dW everywhere, dX except at the input layer). 5-256-256-3.
double update_gflop(int batch) {
  const double macs = 5.0 * 256 + 256.0 * 256 + 256.0 * 3;
  return (2 * macs * batch * 4 - 2 * 5.0 * 256 * batch) * 1e-9;
}

std::string env_or(const char* name, const char* fallback) {
  const char* v = std::getenv(name);
  return v ? std::string(v) : std::string(fallback);
}

}  // namespace

std::string run_bench(const BenchOptions& o) {
  const nn::Kernel training_kernel = nn::current_kernel();
  std::vector<nn::Kernel> kernels = {nn::Kernel::reference, nn::Kernel::eigen};
  if (nn::blas_ok()) kernels.push_back(nn::Kernel::blas);
  std::vector<nn::Kernel> gemm_kernels = {nn::Kernel::eigen};
  if (nn::blas_ok()) gemm_kernels.push_back(nn::Kernel::blas);
  // The opt-in bf16 kernel is measured beside them, but the yardstick ("the machine's best GEMM
  // rate") stays the best fp32 GEMM: bf16 figures are reported as ratios to it.
  const bool bf16 = nn::bf16_ok();
  if (bf16) kernels.push_back(nn::Kernel::bf16);
  std::vector<nn::Kernel> measured_gemm_kernels = gemm_kernels;
  if (bf16) measured_gemm_kernels.push_back(nn::Kernel::bf16);

  ReplayBuffer buffer(50000, 5);
  std::mt19937_64 rng(1);
  fill_random(buffer, rng);

  // The update for every kernel x batch (x cache), and the GEMMs for every library x threads x
  // product, all measured in turns.
  std::vector<std::unique_ptr<UpdateLoop>> loops;
  std::vector<std::unique_ptr<GemmLoop>> gemms;
  std::vector<std::unique_ptr<Figure>> figures;
  std::vector<Figure*> all;
  struct UpdateKey {
    nn::Kernel kernel;
    int batch, threads;
    bool cache;
    Figure* figure;
  };
  std::vector<UpdateKey> updates;
  for (int batch : o.batches) {
    DqnConfig c;
    c.batch_size = batch;
    c.threads = o.threads;
    const int t = c.resolved_threads();
    for (nn::Kernel k : kernels)
      for (bool cache : {false, true}) {
        if (cache && !o.target_cache) continue;
        loops.push_back(std::make_unique<UpdateLoop>(batch, t, cache, buffer.capacity(), k));
        UpdateLoop* loop = loops.back().get();
        figures.push_back(std::make_unique<Figure>(
            Figure{fmt::format("update {} b{} c{}", to_string(k), batch, cache), 1.0,
                   [loop, &buffer] { loop->step(buffer); }, {}, {}}));
        updates.push_back({k, batch, t, cache, figures.back().get()});
        all.push_back(figures.back().get());
      }
  }
  struct GemmKey {
    nn::Kernel kernel;
    int threads, type;
    Figure* figure;
  };
  std::vector<GemmKey> gemm_keys;
  for (nn::Kernel k : measured_gemm_kernels)
    for (int threads : {1, 2})
      for (int type = 0; type < 3; ++type) {
        gemms.push_back(std::make_unique<GemmLoop>(threads, type, k));
        GemmLoop* g = gemms.back().get();
        figures.push_back(std::make_unique<Figure>(
            Figure{"gemm", 2.0 * 256 * 256 * 1024 * 1e-9, [g] { g->run(); }, {}, {}}));
        gemm_keys.push_back({k, threads, type, figures.back().get()});
        all.push_back(figures.back().get());
      }
  // Greedy actions: one observation through the network, as in `run` and the evaluation.
  nn::set_kernel(training_kernel);
  LearnerConfig glc;
  glc.batch_size = 1;
  Learner greedy_learner(glc, 3);
  float obs[5] = {0.01f, -0.2f, 0.9f, 0.43f, 1.5f};
  volatile int sink = 0;
  Figure greedy{"greedy", 100.0, [&] {
                  for (int i = 0; i < 100; ++i) {
                    obs[4] = float(i) * 0.01f;
                    sink = sink + greedy_learner.greedy_action(obs);
                  }
                }, {}, {}};
  all.push_back(&greedy);

  measure(all, o.seconds);

  // The machine's best GEMM rate for the update's shapes, per thread count: the fastest library
  // on the fastest of the three products (the strictest yardstick).
  auto best_gemm = [&](int threads, nn::Kernel* which) {
    double best = 0.0;
    for (const auto& g : gemm_keys)
      if (g.kernel != nn::Kernel::bf16 && g.threads == threads && g.figure->median() > best) {
        best = g.figure->median();
        if (which) *which = g.kernel;
      }
    return best;
  };
  auto best_gemm_cpu = [&](int threads) {
    double best = 0.0;
    for (const auto& g : gemm_keys)
      if (g.kernel != nn::Kernel::bf16 && g.threads == threads) best = std::max(best, g.figure->cpu_median());
    return best;
  };
  // Harmonic mean of the three products = the rate of running each once.
  auto mean_gemm = [&](int threads, nn::Kernel k) {
    double inv = 0.0;
    int count = 0;
    for (const auto& g : gemm_keys)
      if (g.kernel == k && g.threads == threads) inv += 1.0 / g.figure->median(), ++count;
    return count ? count / inv : 0.0;
  };
  auto best_mean_gemm = [&](int threads) {
    double best = 0.0;
    for (nn::Kernel k : gemm_kernels) best = std::max(best, mean_gemm(threads, k));
    return best;
  };

  std::string gemm_json;
  for (nn::Kernel k : measured_gemm_kernels) {
    std::string per;
    for (int threads : {1, 2}) {
      std::string prods;
      for (const auto& g : gemm_keys)
        if (g.kernel == k && g.threads == threads)
          prods += fmt::format("{}\"{}\": {:.1f}", prods.empty() ? "" : ", ", kProducts[g.type], g.figure->median());
      double cpu_best = 0.0;
      for (const auto& g : gemm_keys)
        if (g.kernel == k && g.threads == threads) cpu_best = std::max(cpu_best, g.figure->cpu_median());
      prods += fmt::format(", \"best per CPU-second\": {:.1f}", cpu_best);
      per += fmt::format("{}\"{}\": {{{}, \"all three\": {:.1f}}}", per.empty() ? "" : ", ", threads, prods,
                         mean_gemm(threads, k));
    }
    gemm_json += fmt::format("{}\"{}\": {{{}}}", gemm_json.empty() ? "" : ", ", to_string(k), per);
  }

  // Per kernel: steps/s, effective GFLOP/s of the update (no cache: its flop count is exact) and
  // its ratio to the machine's best GEMM rate at the same thread count.
  std::string kernels_json;
  for (nn::Kernel k : kernels) {
    std::string rates, cached, eff, ratio, ratio_mix, ratio_cpu, eff_cpu;
    for (const auto& u : updates) {
      if (u.kernel != k) continue;
      if (u.cache) {
        cached += fmt::format("{}\"{}\": {:.1f}", cached.empty() ? "" : ", ", u.batch, u.figure->median());
        continue;
      }
      const double r = u.figure->median();
      const double g = r * update_gflop(u.batch);
      const double best = best_gemm(std::min(u.threads, 2), nullptr);
      const double mix = best_mean_gemm(std::min(u.threads, 2));
      rates += fmt::format("{}\"{}\": {:.1f}", rates.empty() ? "" : ", ", u.batch, r);
      eff += fmt::format("{}\"{}\": {:.1f}", eff.empty() ? "" : ", ", u.batch, g);
      ratio += fmt::format("{}\"{}\": {:.3f}", ratio.empty() ? "" : ", ", u.batch, best > 0 ? g / best : 0.0);
      ratio_mix += fmt::format("{}\"{}\": {:.3f}", ratio_mix.empty() ? "" : ", ", u.batch, mix > 0 ? g / mix : 0.0);
      const double gc = u.figure->cpu_median() * update_gflop(u.batch);
      const double bc = best_gemm_cpu(std::min(u.threads, 2));
      eff_cpu += fmt::format("{}\"{}\": {:.1f}", eff_cpu.empty() ? "" : ", ", u.batch, gc);
      ratio_cpu += fmt::format("{}\"{}\": {:.3f}", ratio_cpu.empty() ? "" : ", ", u.batch, bc > 0 ? gc / bc : 0.0);
    }
    kernels_json += fmt::format("{}\"{}\": {{\"grad_steps_per_s\": {{{}}}", kernels_json.empty() ? "" : ", ",
                                to_string(k), rates);
    if (o.target_cache) kernels_json += fmt::format(", \"grad_steps_per_s_target_cache\": {{{}}}", cached);
    kernels_json += fmt::format(", \"update_gflops\": {{{}}}, \"ratio_to_best_gemm\": {{{}}}, "
                                "\"ratio_to_best_gemm_mix\": {{{}}}, \"update_gflop_per_cpu_s\": {{{}}}, "
                                "\"ratio_to_best_gemm_cpu_time\": {{{}}}}}",
                                eff, ratio, ratio_mix, eff_cpu, ratio_cpu);
  }

  // bf16: its products' rate against the best fp32 GEMM, and which library and ISA ran them.
  std::string bf16_json = fmt::format("\"linked\": {}, \"ok\": {}", nn::bf16_linked() ? "true" : "false",
                                      bf16 ? "true" : "false");
  if (!bf16) bf16_json += fmt::format(", \"reason\": \"{}\"", nn::bf16_reason());
  if (bf16) {
    bf16_json += fmt::format(", \"library\": \"{}\", \"isa\": \"{}\", \"implementation\": \"{}\"",
                             nn::bf16_library(), nn::bf16_isa(), nn::bf16_implementation());
    for (int threads : {1, 2}) {
      std::string prods;
      for (const auto& g : gemm_keys)
        if (g.kernel == nn::Kernel::bf16 && g.threads == threads)
          prods += fmt::format("{}\"{}\": {:.3f}", prods.empty() ? "" : ", ", kProducts[g.type],
                               g.figure->median() / best_gemm(threads, nullptr));
      const double mine = mean_gemm(threads, nn::Kernel::bf16), fp32 = best_mean_gemm(threads);
      bf16_json += fmt::format(", \"gemm_ratio_to_best_fp32_{}\": {{{}, \"all three\": {:.3f}}}", threads,
                               prods, fp32 > 0 ? mine / fp32 : 0.0);
    }
  }

  // The kernel training uses, in the top-level fields (the figures before kernels existed).
  std::string rates, cached, threads_used, flops;
  for (const auto& u : updates) {
    if (u.kernel != training_kernel) continue;
    if (u.cache) {
      cached += fmt::format("{}\"{}\": {:.1f}", cached.empty() ? "" : ", ", u.batch, u.figure->median());
      continue;
    }
    const auto sep = rates.empty() ? "" : ", ";
    rates += fmt::format("{}\"{}\": {:.1f}", sep, u.batch, u.figure->median());
    threads_used += fmt::format("{}\"{}\": {}", sep, u.batch, u.threads);
    flops += fmt::format("{}\"{}\": {:.4f}", sep, u.batch, update_gflop(u.batch));
  }
  nn::Kernel best1_k = nn::Kernel::eigen, best2_k = nn::Kernel::eigen;
  const double best1 = best_gemm(1, &best1_k), best2 = best_gemm(2, &best2_k);
  std::string out = fmt::format("{{\"kernel\": \"{}\", \"grad_steps_per_s\": {{{}}}, \"threads\": {{{}}}",
                                to_string(training_kernel), rates, threads_used);
  if (o.target_cache) out += fmt::format(", \"grad_steps_per_s_target_cache\": {{{}}}", cached);
  out += fmt::format(
      ", \"update_gflop\": {{{}}}, \"greedy_actions_per_s\": {:.0f}, "
      "\"gemm_gflops\": {{\"1\": {:.1f}, \"2\": {:.1f}}}, \"gemm_best_library\": {{\"1\": \"{}\", \"2\": \"{}\"}}, "
      "\"best_gemm_all_three\": {{\"1\": {:.1f}, \"2\": {:.1f}}}, "
      "\"gemm_shape\": \"256x256 weights, 1024 columns over the threads, float32\", "
      "\"gemm\": {{{}}}, \"kernels\": {{{}}}, "
      "\"bf16\": {{{}}}, \"openblas\": {{\"linked\": {}, \"ok\": {}, \"core\": \"{}\", \"config\": \"{}\", "
      "\"OPENBLAS_CORETYPE\": \"{}\", \"OPENBLAS_L2_SIZE\": \"{}\"}}, \"usable_cpus\": {}}}",
      flops, greedy.median(), best1, best2, to_string(best1_k), to_string(best2_k), best_mean_gemm(1),
      best_mean_gemm(2), gemm_json, kernels_json, bf16_json, nn::blas_linked() ? "true" : "false",
      nn::blas_ok() ? "true" : "false", nn::blas_core(), nn::blas_config(), env_or("OPENBLAS_CORETYPE", "(unset)"),
      env_or("OPENBLAS_L2_SIZE", "(unset)"), nn::usable_cpus());
  nn::set_kernel(training_kernel);
  return out;
}

}  // namespace pendulum::dqn
