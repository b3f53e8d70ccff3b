#include "pendulum/nn/kernel.hpp"

#include <Eigen/Core>

#include <algorithm>
#include <atomic>
#include <cstdint>
#include <cmath>
#include <cstdlib>
#include <mutex>
#include <stdexcept>
#include <vector>

#include "pendulum/nn/shard_pool.hpp"
#include "bf16.hpp"
#include "update_products.hpp"

#ifdef PENDULUM_NN_OPENBLAS
#include <cblas.h>
// OpenBLAS's buffer pool (exported, not in cblas.h): a product takes one buffer for its duration
// and the pool keeps it mapped afterwards. Buffers are mapped on demand, so two shard threads
// that overlap inside sgemm for the first time would mmap a second one in mid-training.
extern "C" void* blas_memory_alloc(int procpos);
extern "C" void blas_memory_free(void* buffer);
#endif

namespace pendulum::nn {
namespace {

using Mat = Eigen::Matrix<float, Eigen::Dynamic, Eigen::Dynamic>;
using Stride = Eigen::OuterStride<>;
using CMap = Eigen::Map<const Mat, 0, Stride>;
using MMap = Eigen::Map<Mat, 0, Stride>;

void eigen_gemm(bool ta, bool tb, int m, int n, int k, const float* a, int lda, const float* b,
                int ldb, float beta, float* c, int ldc) {
  MMap C(c, m, n, Stride(ldc));
  const CMap A(a, ta ? k : m, ta ? m : k, Stride(lda));
  const CMap B(b, tb ? n : k, tb ? k : n, Stride(ldb));
  // Each combination is its own product expression (Eigen picks the kernel at compile time).
  if (beta == 0.0f) {
    if (!ta && !tb) C.noalias() = A * B;
    else if (!ta && tb) C.noalias() = A * B.transpose();
    else if (ta && !tb) C.noalias() = A.transpose() * B;
    else C.noalias() = A.transpose() * B.transpose();
  } else {
    if (!ta && !tb) C.noalias() += A * B;
    else if (!ta && tb) C.noalias() += A * B.transpose();
    else if (ta && !tb) C.noalias() += A.transpose() * B;
    else C.noalias() += A.transpose() * B.transpose();
  }
}

#ifdef PENDULUM_NN_OPENBLAS
void blas_gemm(bool ta, bool tb, int m, int n, int k, const float* a, int lda, const float* b,
               int ldb, float beta, float* c, int ldc) {
  cblas_sgemm(CblasColMajor, ta ? CblasTrans : CblasNoTrans, tb ? CblasTrans : CblasNoTrans, m, n,
              k, 1.0f, a, lda, b, ldb, beta, c, ldc);
}
#endif

struct BlasState {
  bool ok = false;
  std::string core, config;
};

// The update's products (update_products.hpp) against Eigen's.
#ifdef PENDULUM_NN_OPENBLAS
bool blas_agrees_with_eigen() {
  return detail::for_each_update_product([](const detail::UpdateProduct& c) {
    std::vector<float> r1(std::size_t(c.m) * c.n, 0.5f), r2(r1);
    eigen_gemm(c.ta, c.tb, c.m, c.n, c.k, c.a, c.lda, c.b, c.ldb, c.beta, r1.data(), c.m);
    blas_gemm(c.ta, c.tb, c.m, c.n, c.k, c.a, c.lda, c.b, c.ldb, c.beta, r2.data(), c.m);
    // Sums of up to 512 products of numbers in [-1, 1]: rounding differences are ~1e-5.
    for (std::size_t i = 0; i < r1.size(); ++i)
      if (!(std::abs(r1[i] - r2[i]) < 1e-3f)) return false;
    return true;
  });
}
#endif

const BlasState& blas_state() {
  static const BlasState state = [] {
    BlasState st;
#ifdef PENDULUM_NN_OPENBLAS
    openblas_set_num_threads(1);
    // Map as many buffers as threads may run products at once, now, once.
    std::vector<void*> held;
    for (int i = 0; i < std::max(4, usable_cpus()); ++i) held.push_back(blas_memory_alloc(0));
    for (void* b : held) blas_memory_free(b);
    st.core = openblas_get_corename();
    st.config = openblas_get_config();
    st.ok = blas_agrees_with_eigen();
#endif
    return st;
  }();
  return state;
}

std::atomic<int> chosen{-1};

}  // namespace

std::string_view to_string(Kernel k) {
  switch (k) {
    case Kernel::reference: return "reference";
    case Kernel::eigen: return "eigen";
    case Kernel::blas: return "blas";
    case Kernel::bf16: return "bf16";
  }
  return "?";
}

bool blas_linked() {
#ifdef PENDULUM_NN_OPENBLAS
  return true;
#else
  return false;
#endif
}

bool blas_ok() { return blas_state().ok; }
std::string blas_core() { return blas_state().core; }
std::string blas_config() { return blas_state().config; }

bool blas_core_is_avx512() {
  const std::string& c = blas_state().core;
  for (const char* name : {"SkylakeX", "Cooperlake", "SapphireRapids", "Zen4", "Zen5"})
    if (c == name) return true;
  return false;
}

#ifdef PENDULUM_NN_DNNL
bool bf16_linked() { return true; }
bool bf16_ok() { return detail::bf16_status().ok; }
std::string bf16_reason() { return detail::bf16_status().reason; }
std::string bf16_isa() { return detail::bf16_status().isa; }
std::string bf16_implementation() { return detail::bf16_status().implementation; }
std::string bf16_library() {
  const auto& s = detail::bf16_status();
  return "oneDNN " + s.version + " (" + s.cpu_runtime + ")";
}
#else
bool bf16_linked() { return false; }
bool bf16_ok() { return false; }
std::string bf16_reason() {
  return "this build does not link oneDNN (Debian libdnnl-dev; CMake option PENDULUM_NN_DNNL)";
}
std::string bf16_isa() { return ""; }
std::string bf16_implementation() { return ""; }
std::string bf16_library() { return ""; }
#endif

// Never bf16: it changes the arithmetic, so it is opt-in only.
Kernel auto_kernel() {
  return blas_ok() && blas_core_is_avx512() ? Kernel::blas : Kernel::eigen;
}

Kernel parse_kernel(std::string_view name) {
  if (name == "auto") return auto_kernel();
  if (name == "reference") return Kernel::reference;
  if (name == "eigen") return Kernel::eigen;
  if (name == "blas") {
    if (!blas_linked())
      throw std::invalid_argument("kernel 'blas': this build does not link OpenBLAS (PENDULUM_NN_BLAS=OFF)");
    if (!blas_ok())
      throw std::invalid_argument("kernel 'blas': OpenBLAS (core " + blas_core() +
                                  ") gives products that disagree with Eigen's; not used");
    return Kernel::blas;
  }
  if (name == "bf16") {
    if (!bf16_ok()) throw std::invalid_argument("kernel 'bf16' refused: " + bf16_reason());
    return Kernel::bf16;
  }
  throw std::invalid_argument("unknown kernel '" + std::string(name) +
                              "' (expected auto, reference, eigen, blas or bf16)");
}

Kernel current_kernel() {
  int k = chosen.load();
  if (k < 0) {
    Kernel pick = auto_kernel();
    if (const char* env = std::getenv("PENDULUM_NN_KERNEL"); env && *env) {
      try {
        pick = parse_kernel(env);
      } catch (const std::invalid_argument& e) {
        throw std::invalid_argument(std::string("PENDULUM_NN_KERNEL: ") + e.what());
      }
    }
    int expected = -1;
    chosen.compare_exchange_strong(expected, int(pick));
    k = chosen.load();
  }
  return Kernel(k);
}

void set_kernel(Kernel k) {
  if (k == Kernel::blas) (void)parse_kernel("blas");  // throws if unusable
  if (k == Kernel::bf16) (void)parse_kernel("bf16");
  chosen.store(int(k));
}

void gemm(Kernel kernel, bool ta, bool tb, int m, int n, int k, const float* a, int lda,
          const float* b, int ldb, float beta, float* c, int ldc) {
#ifdef PENDULUM_NN_OPENBLAS
  if (kernel == Kernel::blas) return blas_gemm(ta, tb, m, n, k, a, lda, b, ldb, beta, c, ldc);
#endif
#ifdef PENDULUM_NN_DNNL
  if (kernel == Kernel::bf16) return detail::bf16_gemm(ta, tb, m, n, k, a, lda, b, ldb, beta, c, ldc);
#else
  if (kernel == Kernel::bf16) throw std::logic_error("kernel 'bf16': " + bf16_reason());
#endif
  (void)kernel;
  eigen_gemm(ta, tb, m, n, k, a, lda, b, ldb, beta, c, ldc);
}

}  // namespace pendulum::nn
