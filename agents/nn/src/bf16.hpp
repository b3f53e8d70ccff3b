#pragma once
// The bf16 kernel's products (kernel_bf16.cpp, oneDNN): private to agents/nn. Declared always; the
// build defines PENDULUM_NN_DNNL and compiles kernel_bf16.cpp only when oneDNN is found.
#include <string>

namespace pendulum::nn::detail {

struct Bf16Status {
  bool linked = false;        // this build links oneDNN
  bool ok = false;            // the CPU runs bf16 natively and the products agree with fp32
  std::string reason;         // why not, when !ok
  std::string isa;            // oneDNN's effective CPU ISA (dnnl_get_effective_cpu_isa)
  std::string implementation; // what oneDNN runs for each product (primitive_desc::impl_info_str)
  std::string version;        // oneDNN's version
  std::string cpu_runtime;    // oneDNN's threading runtime (OpenMP, TBB, sequential)
};

// Checked once (the first call): CPU ISA, one product of each class against fp32.
const Bf16Status& bf16_status();

// C (m x n) = op(A) op(B) + beta C, column-major, A and B rounded to bf16 (nearest even), products
// accumulated in fp32, C fp32. One oneDNN matmul primitive per shape and thread, created at its
// first use, run single-threaded on the calling thread.
void bf16_gemm(bool trans_a, bool trans_b, int m, int n, int k, const float* a, int lda, const float* b,
               int ldb, float beta, float* c, int ldc);

}  // namespace pendulum::nn::detail
