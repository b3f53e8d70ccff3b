// The training step allocates nothing: Eigen's own check (EIGEN_RUNTIME_NO_MALLOC, this target
// compiles the NN and learner sources itself with it defined) plus a count of operator new, of
// malloc/calloc/realloc and of mmap (OpenBLAS takes its buffers with mmap), for every kernel.
// OpenBLAS may take its buffers at its first products: one update runs before the count starts.
// The opt-in bf16 kernel (oneDNN) is the exception, with its own weaker check (see below).
#include <catch2/catch.hpp>
#include <sys/mman.h>
#include <sys/syscall.h>
#include <unistd.h>

#include <atomic>
#include <cstdlib>
#include <new>
#include <random>

#include "pendulum/nn/kernel.hpp"

#include "pendulum/dqn/learner.hpp"
#include "pendulum/dqn/replay_buffer.hpp"

namespace {
std::atomic<bool> g_counting{false};
std::atomic<long> g_news{0};
std::atomic<long> g_mallocs{0};
std::atomic<long> g_mmaps{0};
}  // namespace

// glibc lets a program replace malloc; these forward to glibc's allocator and count.
extern "C" {
void* __libc_malloc(std::size_t);
void* __libc_calloc(std::size_t, std::size_t);
void* __libc_realloc(void*, std::size_t);
void __libc_free(void*);
void* malloc(std::size_t n) {
  if (g_counting.load()) ++g_mallocs;
  return __libc_malloc(n);
}
void* calloc(std::size_t n, std::size_t m) {
  if (g_counting.load()) ++g_mallocs;
  return __libc_calloc(n, m);
}
void* realloc(void* p, std::size_t n) {
  if (g_counting.load()) ++g_mallocs;
  return __libc_realloc(p, n);
}
void free(void* p) { __libc_free(p); }
void* mmap(void* addr, std::size_t len, int prot, int flags, int fd, off_t off) {
  if (g_counting.load()) ++g_mmaps;
  return reinterpret_cast<void*>(::syscall(SYS_mmap, addr, len, prot, flags, fd, off));
}
}

void* operator new(std::size_t n) {
  if (g_counting.load()) ++g_news;
  if (void* p = std::malloc(n ? n : 1)) return p;
  throw std::bad_alloc();
}
void operator delete(void* p) noexcept { std::free(p); }
void operator delete(void* p, std::size_t) noexcept { std::free(p); }

using namespace pendulum;

TEST_CASE("nn: Learner::update and update_target do not allocate") {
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
  std::vector<nn::Kernel> kernels = {nn::Kernel::reference, nn::Kernel::eigen};
  if (nn::blas_ok()) kernels.push_back(nn::Kernel::blas);
  if (nn::bf16_ok()) kernels.push_back(nn::Kernel::bf16);
  for (const nn::Kernel kernel : kernels)
  for (const Case c : {Case{64, 1, false, false}, Case{1024, 2, false, false}, Case{256, 2, true, false},
                       Case{128, 1, true, true}, Case{1024, 2, false, true}}) {
    nn::set_kernel(kernel);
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
    buffer.sample(rng, idx.data(), c.batch);
    learner.update(buffer, idx.data());  // OpenBLAS takes its buffers (once per thread) here
    INFO("kernel " << nn::to_string(kernel) << ", batch " << c.batch << ", threads " << c.threads
                   << ", cache " << c.cache << ", double " << c.double_dqn);
    g_news = 0;
    g_mallocs = 0;
    g_mmaps = 0;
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
    if (kernel == nn::Kernel::bf16) {
      // Excluded from the zero count: oneDNN 2.6 allocates inside every product it runs
      // (dnnl_primitive_execute builds its argument map and execution context on the heap: 6
      // operator new per product, measured), and the target cache's forward pass meets a new
      // padded column count now and then, which creates a primitive. What is checked: a bounded
      // number of small allocations per update, and no mapped memory without the cache.
      WARN("bf16 (oneDNN): " << g_news.load() << " operator new, " << g_mallocs.load() << " malloc, "
                             << g_mmaps.load() << " mmap in 5 updates");
      CHECK(g_news.load() <= 5 * 16 * 6 * c.threads);
      if (!c.cache) CHECK(g_mmaps.load() == 0);
      CHECK(learner.gradient_steps() == 6);
      continue;
    }
    CHECK(g_news.load() == 0);
    CHECK(g_mallocs.load() == 0);
    CHECK(g_mmaps.load() == 0);
    CHECK(learner.gradient_steps() == 6);
  }
}

TEST_CASE("nn: the allocation counters see allocations (the check above can fail)") {
  g_mallocs = 0;
  g_mmaps = 0;
  g_counting = true;
  void* volatile p = std::malloc(100);  // volatile: the pair must not be optimised away
  void* m = ::mmap(nullptr, 1 << 20, PROT_READ | PROT_WRITE, MAP_PRIVATE | MAP_ANONYMOUS, -1, 0);
  g_counting = false;
  std::free(p);
  ::munmap(m, 1 << 20);
  CHECK(g_mallocs.load() >= 1);
  CHECK(g_mmaps.load() == 1);
}
