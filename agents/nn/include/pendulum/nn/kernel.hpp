#pragma once
// Which code runs the batched forward/backward passes of MlpWorkspace, and the one GEMM they use.
//
//   reference  Eigen expressions layer by layer (bias, ReLU and the small output layer each a pass
//              of their own): the original implementation, kept to measure against.
//   eigen      fused passes (bias + ReLU inside the small layers' loops, the output layer and the
//              ReLU mask in one pass), Eigen's GEMM for the 256x256 products.
//   blas       the same fused passes, OpenBLAS's sgemm for the 256x256 products.
//   bf16       the same fused passes, oneDNN's matmul for the 256x256 products with their inputs
//              rounded to bfloat16 (8-bit mantissa), fp32 accumulation and fp32 results; biases,
//              the small layers, the loss, Adam and the master weights stay fp32. Opt-in only
//              (never `auto`): needs oneDNN in the build and a CPU with AVX512_BF16.
//
// reference, eigen and blas compute the same function; they differ in the last bits (summation
// order). bf16 differs by bf16 rounding (~0.4 % per input). Each is bit-for-bit reproducible for a
// given kernel and thread count, not across kernels.
//
// The default (`auto`) is `blas` when OpenBLAS runs one of its AVX-512 cores and `eigen`
// otherwise (e.g. when OPENBLAS_CORETYPE forces its AVX2 Haswell core, which is slower here than
// Eigen compiled for this CPU). PENDULUM_NN_KERNEL=reference|eigen|blas|auto overrides it for the
// whole process; set_kernel() does so in code (tests, `pendulum-dqn bench`).
#include <string>
#include <string_view>

namespace pendulum::nn {

enum class Kernel { reference, eigen, blas, bf16 };

std::string_view to_string(Kernel kernel);
// Throws std::invalid_argument, also for "blas" without OpenBLAS and "bf16" when bf16_ok() is false.
Kernel parse_kernel(std::string_view name);

// The kernel new workspaces use: set_kernel()'s, else PENDULUM_NN_KERNEL's, else auto.
Kernel current_kernel();
void set_kernel(Kernel kernel);
Kernel auto_kernel();

// OpenBLAS, when this build links it. The first call sets OpenBLAS to one thread (the DQN update
// shards the batch over its own threads; OpenBLAS's pool on top would oversubscribe the cores),
// runs one product of every shape class so OpenBLAS takes its buffers now rather than inside a
// training step, and compares the products with Eigen's: a wrong BLAS is never used (blas_ok()).
bool blas_linked();
bool blas_ok();
std::string blas_core();    // openblas_get_corename(), "" without OpenBLAS
std::string blas_config();  // openblas_get_config()
bool blas_core_is_avx512();

// oneDNN (Debian libdnnl-dev), when this build links it. The first call checks that oneDNN runs
// native bf16 code on this CPU (its effective ISA includes avx512_core_bf16) and compares one
// product of every class with a reference; bf16_reason() says why the kernel is refused.
bool bf16_linked();
bool bf16_ok();
std::string bf16_reason();          // "" when bf16_ok()
std::string bf16_isa();             // oneDNN's effective CPU ISA, e.g. "avx512_core_bf16"
std::string bf16_implementation();  // what oneDNN runs for the three products (impl_info_str)
std::string bf16_library();         // "oneDNN 2.6.3 (OpenMP)", "" without oneDNN

// C (m x n) = op(A) op(B) + beta C, column-major, leading dimensions = rows as stored.
// trans_a: A is stored k x m; trans_b: B is stored n x k. beta is 0 or 1.
void gemm(Kernel kernel, bool trans_a, bool trans_b, int m, int n, int k, const float* a, int lda,
          const float* b, int ldb, float beta, float* c, int ldc);

}  // namespace pendulum::nn
