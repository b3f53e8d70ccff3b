// The three kernels of agents/nn (reference, eigen = fused passes + Eigen's GEMM, blas = fused
// passes + OpenBLAS) compute the same products, passes and training: OpenBLAS's products against
// Eigen's, every layer shape class of the fused passes against the reference, and a short run of
// DQN updates. The opt-in bf16 kernel (oneDNN) within bf16 rounding of them, and bit-for-bit
// repeatable. Registered twice in CMake: with OPENBLAS_CORETYPE / OPENBLAS_L2_SIZE unset and set
// (the development machines force OpenBLAS's Haswell core), since nothing may depend on them; the
// second run also caps oneDNN below bf16 (ONEDNN_MAX_CPU_ISA=AVX512_CORE), where bf16 is refused.
#include <catch2/catch.hpp>

#include <cmath>
#include <cstdint>
#include <cstring>
#include <cstdlib>
#include <random>
#include <vector>

#include "pendulum/dqn/learner.hpp"
#include "pendulum/dqn/replay_buffer.hpp"
#include "pendulum/nn/kernel.hpp"
#include "pendulum/nn/mlp.hpp"
#include "../emulation.hpp"

using namespace pendulum;
using nn::Kernel;

namespace {

std::vector<Kernel> fused_kernels() {
  std::vector<Kernel> k = {Kernel::eigen};
  if (nn::blas_ok()) k.push_back(Kernel::blas);
  return k;
}

// max |a - b| / (1 + max |a|): relative to the size of the numbers compared.
double relative_gap(const float* a, const float* b, std::size_t n) {
  double worst = 0.0, scale = 0.0;
  for (std::size_t i = 0; i < n; ++i) {
    worst = std::max(worst, double(std::abs(a[i] - b[i])));
    scale = std::max(scale, double(std::abs(a[i])));
  }
  return worst / (1.0 + scale);
}

}  // namespace

TEST_CASE("nn: OpenBLAS is linked, agrees with Eigen, runs one thread, and says which core") {
  if (!nn::blas_linked()) {
    WARN("this build does not link OpenBLAS (PENDULUM_NN_BLAS=OFF): nothing to check");
    return;
  }
  const char* core_env = std::getenv("OPENBLAS_CORETYPE");
  INFO("OPENBLAS_CORETYPE=" << (core_env ? core_env : "(unset)") << ", core " << nn::blas_core());
  CHECK(nn::blas_ok());
  CHECK_FALSE(nn::blas_core().empty());
  CHECK(nn::blas_config().find("OpenBLAS") != std::string::npos);
  if (core_env) CHECK(nn::blas_core() == core_env);  // OpenBLAS honours a forced core
  // auto picks OpenBLAS exactly when its core has AVX-512 (else Eigen's native code is faster).
  CHECK((nn::auto_kernel() == Kernel::blas) == nn::blas_core_is_avx512());
}

TEST_CASE("nn: gemm: every transpose combination and beta of OpenBLAS equals Eigen's") {
  if (!nn::blas_linked()) {
    WARN("this build does not link OpenBLAS: nothing to compare");
    return;
  }
  REQUIRE(nn::blas_ok());
  std::mt19937 rng(3);
  std::uniform_real_distribution<float> u(-1.0f, 1.0f);
  for (const auto& [m, n, k] : {std::tuple{256, 512, 256}, std::tuple{7, 33, 300}, std::tuple{256, 1, 5}}) {
    for (bool ta : {false, true})
      for (bool tb : {false, true})
        for (float beta : {0.0f, 1.0f}) {
          std::vector<float> a(std::size_t(m) * k), b(std::size_t(k) * n), c1(std::size_t(m) * n);
          for (auto& x : a) x = u(rng);
          for (auto& x : b) x = u(rng);
          for (auto& x : c1) x = u(rng);
          std::vector<float> c2 = c1;
          const int lda = ta ? k : m, ldb = tb ? n : k;
          nn::gemm(Kernel::eigen, ta, tb, m, n, k, a.data(), lda, b.data(), ldb, beta, c1.data(), m);
          nn::gemm(Kernel::blas, ta, tb, m, n, k, a.data(), lda, b.data(), ldb, beta, c2.data(), m);
          INFO(m << "x" << n << "x" << k << " ta " << ta << " tb " << tb << " beta " << beta);
          CHECK(relative_gap(c1.data(), c2.data(), c1.size()) < 1e-5);
        }
  }
}

TEST_CASE("nn: fused forward and backward equal the reference for every layer shape class") {
  std::mt19937_64 rng(11);
  // 5-256-256-3: the paper's (small input, GEMM, GEMM fused with the small output);
  // 5-40-30-20-3: a GEMM layer with its own bias pass; 3-6-5-2: small layers only;
  // 5-256-3: one hidden layer; 20-24-18: a GEMM output layer.
  for (const std::vector<int>& sizes : {std::vector<int>{5, 256, 256, 3}, std::vector<int>{5, 40, 30, 20, 3},
                                        std::vector<int>{3, 6, 5, 2}, std::vector<int>{5, 256, 3},
                                        std::vector<int>{20, 24, 18}}) {
    nn::Mlp net(sizes), g_ref(sizes), g(sizes);
    nn::initialise(net, nn::Init::pytorch, rng);
    for (int n : {1, 37, 512}) {
      nn::Matrix x = nn::Matrix::Random(sizes.front(), n);
      nn::Matrix dq = nn::Matrix::Random(sizes.back(), n);
      nn::MlpWorkspace ref(sizes, n, Kernel::reference);
      ref.enable_input_gradient();
      ref.input(n) = x;
      const nn::Matrix y_ref = ref.forward(net, n);
      ref.output_gradient(n) = dq;
      ref.backward(net, n, g_ref);
      const nn::Matrix dx_ref = ref.input_gradient(n);
      for (Kernel k : fused_kernels()) {
        INFO("net " << sizes.size() << " layers, first hidden " << sizes[1] << ", n " << n << ", kernel "
                    << nn::to_string(k));
        nn::MlpWorkspace ws(sizes, 512, k);
        ws.enable_input_gradient();
        ws.input(n) = x;
        const nn::Matrix y = ws.forward(net, n);
        ws.output_gradient(n) = dq;
        ws.backward(net, n, g);
        CHECK(relative_gap(y_ref.data(), y.data(), y.size()) < 1e-5);
        CHECK(relative_gap(g_ref.flat().data(), g.flat().data(), g.flat().size()) < 1e-5);
        const nn::Matrix dx = ws.input_gradient(n);
        CHECK(relative_gap(dx_ref.data(), dx.data(), dx.size()) < 1e-5);
      }
    }
  }
}

TEST_CASE("nn: a short run of DQN updates follows the same path with every kernel") {
  // Under an emulator each kernel on 2 threads only, the determinism re-run for one kernel only,
  // and batches of 64 instead of 256: qemu-user computes floating point in software, so these
  // products run some 100 times slower there (4 runs at batch 256 took more than 1200 s). The same
  // checks on each run (fewer updates do not lower the loss enough).
  const bool short_run = pendulum::testing::emulated();
  const int updates = 300;
  dqn::ReplayBuffer buffer(4000, 5);
  std::mt19937_64 fill(5);
  std::normal_distribution<float> normal(0.0f, 1.0f);
  for (int i = 0; i < buffer.capacity(); ++i) {
    float o[5], o2[5];
    for (int j = 0; j < 5; ++j) o[j] = normal(fill), o2[j] = normal(fill);
    buffer.add(o, i % 3, normal(fill), o2, i % 40 == 0);
  }
  auto train = [&](Kernel k, int threads) {
    nn::set_kernel(k);
    dqn::LearnerConfig lc;
    lc.batch_size = short_run ? 64 : 256;
    lc.threads = threads;
    lc.target_cache = true;
    lc.replay_capacity = buffer.capacity();
    lc.adam.learning_rate = 1e-3f;
    dqn::Learner learner(lc, 9);
    std::mt19937_64 rng(4);
    std::vector<std::int32_t> idx(lc.batch_size);
    std::vector<float> losses;
    for (int s = 0; s < updates; ++s) {
      buffer.sample(rng, idx.data(), lc.batch_size);
      losses.push_back(learner.update(buffer, idx.data()).loss);
      if ((s + 1) % 100 == 0) learner.update_target(1.0);
    }
    // The learnt function on 64 stored observations (reference kernel for all).
    nn::MlpWorkspace probe(lc.sizes, 64, Kernel::reference);
    for (int j = 0; j < 64; ++j) probe.input(64).col(j) = nn::ConstVectorMap(buffer.observation(j * 50), 5);
    const nn::Matrix q = probe.forward(learner.online(), 64);
    return std::tuple{losses, nn::Vector(learner.online().flat()), q};
  };
  const auto [loss_ref, params_ref, q_ref] = train(Kernel::reference, 1);
  // The loss falls: the comparison below is between runs that learn something.
  CHECK(loss_ref.back() < 0.8f * loss_ref.front());
  std::vector<Kernel> compared = fused_kernels();
  compared.insert(compared.begin(), Kernel::reference);  // reference on 2 threads: rounding only
  for (Kernel k : compared)
    for (int threads : {1, 2}) {
      if (k == Kernel::reference && threads == 1) continue;
      if (short_run && threads == 1) continue;
      INFO("kernel " << nn::to_string(k) << ", threads " << threads);
      const auto [loss, params, q] = train(k, threads);
      // Rounding differs (summation order), so not bit for bit, but the same trajectory. Not
      // equal to 1e-6 for long: a ReLU or max_a that flips on a last bit, and Adam's normalised
      // steps on near-zero gradients, turn rounding into visible differences. Measured: the
      // reference kernel on 2 threads (only the shard sum's rounding differs) drifts 0.4 % in the
      // loss and 1.9 % in Q by step 300; the fused kernels 0.1-0.9 % and 1-4 %. The bounds are a
      // few times that; a wrong gradient anywhere fails them at once (and the pass test above).
      double early = 0.0, late = 0.0;
      for (std::size_t s = 0; s < loss.size(); ++s) {
        const double gap = std::abs(loss[s] - loss_ref[s]) / loss_ref[s];
        (s < 50 ? early : late) = std::max(s < 50 ? early : late, gap);
      }
      const double q_gap = relative_gap(q_ref.data(), q.data(), q.size());
      WARN("relative loss gap, first 50 steps " << early << ", steps 50-" << updates << " " << late << "; Q on 64 states " << q_gap);
      CHECK(early < 1e-3);
      CHECK(late < 5e-2);
      CHECK(q_gap < 0.12);
      // Deterministic for a given kernel and thread count (what exact resume relies on).
      if (short_run && !(k == compared.back() && threads == 2)) continue;
      const auto [loss2, params2, q2] = train(k, threads);
      CHECK(loss2 == loss);
      CHECK(params2 == params);
    }
  nn::set_kernel(nn::auto_kernel());
}

// ---- The opt-in bf16 kernel (oneDNN): products in bf16 with fp32 accumulation. Skipped, with the
// reason printed, where this build has no oneDNN or the CPU has no native bf16.

namespace {

bool bf16_available() {
  if (nn::bf16_ok()) return true;
  WARN("bf16 kernel unavailable, skipped: " << nn::bf16_reason());
  return false;
}

// x rounded to bf16 (nearest even), as oneDNN's inputs are.
float bf16_round(float x) {
  std::uint32_t u;
  std::memcpy(&u, &x, 4);
  u += 0x7fffu + ((u >> 16) & 1u);
  u &= 0xffff0000u;
  float r;
  std::memcpy(&r, &u, 4);
  return r;
}

}  // namespace

TEST_CASE("nn: bf16 kernel: used only when asked for, refused with a reason where unavailable") {
  CHECK(nn::auto_kernel() != Kernel::bf16);
  if (!nn::bf16_ok()) {
    WARN("bf16 refused: " << nn::bf16_reason());
    CHECK_FALSE(nn::bf16_reason().empty());
    CHECK_THROWS_AS(nn::parse_kernel("bf16"), std::invalid_argument);
    CHECK_THROWS_AS(nn::set_kernel(Kernel::bf16), std::invalid_argument);
    return;
  }
  WARN(nn::bf16_library() << ", ISA " << nn::bf16_isa() << ": " << nn::bf16_implementation());
  CHECK(nn::bf16_reason().empty());
  CHECK(nn::parse_kernel("bf16") == Kernel::bf16);
  CHECK(nn::to_string(Kernel::bf16) == "bf16");
  // oneDNN runs native bf16 code (not its avx512_core emulation or a reference loop).
  CHECK(nn::bf16_isa().find("bf16") + nn::bf16_isa().find("amx") != 2 * std::string::npos);
  CHECK(nn::bf16_implementation().find("ref") == std::string::npos);
}

TEST_CASE("nn: gemm: bf16 products equal fp32 products of the rounded inputs, and fp32 within bf16 rounding") {
  if (!bf16_available()) return;
  std::mt19937 rng(7);
  std::uniform_real_distribution<float> u(-1.0f, 1.0f);
  for (const auto& [m, n, k] : {std::tuple{256, 512, 256}, std::tuple{256, 256, 512}, std::tuple{256, 37, 256},
                                std::tuple{7, 33, 300}, std::tuple{256, 1, 5}}) {
    for (bool ta : {false, true})
      for (bool tb : {false, true})
        for (float beta : {0.0f, 1.0f}) {
          std::vector<float> a(std::size_t(m) * k), b(std::size_t(k) * n), c(std::size_t(m) * n);
          for (auto& x : a) x = u(rng);
          for (auto& x : b) x = u(rng);
          for (auto& x : c) x = u(rng);
          std::vector<float> ar(a), br(b), c_fp32(c), c_rounded(c), c_bf16(c);
          for (auto& x : ar) x = bf16_round(x);
          for (auto& x : br) x = bf16_round(x);
          const int lda = ta ? k : m, ldb = tb ? n : k;
          nn::gemm(Kernel::eigen, ta, tb, m, n, k, a.data(), lda, b.data(), ldb, beta, c_fp32.data(), m);
          nn::gemm(Kernel::eigen, ta, tb, m, n, k, ar.data(), lda, br.data(), ldb, beta, c_rounded.data(), m);
          nn::gemm(Kernel::bf16, ta, tb, m, n, k, a.data(), lda, b.data(), ldb, beta, c_bf16.data(), m);
          INFO(m << "x" << n << "x" << k << " ta " << ta << " tb " << tb << " beta " << beta);
          // Same rounded inputs: only fp32 summation order differs (~1e-6).
          CHECK(relative_gap(c_rounded.data(), c_bf16.data(), c.size()) < 1e-5);
          // Against the unrounded fp32 product: bf16 keeps 8 mantissa bits, each input is off by up
          // to 2^-9 relative. For sums of k products of U(-1, 1) numbers the worst entry is off by
          // ~2e-3 of the largest entry (measured 0.4-1.6e-3); a transposed or shifted operand gives
          // numbers of the product's own size (gap ~0.5-1). And it does round: not fp32 itself.
          const double gap = relative_gap(c_fp32.data(), c_bf16.data(), c.size());
          CHECK(gap < 1e-2);
          if (k > 5) CHECK(gap > 1e-5);
        }
  }
}

TEST_CASE("nn: bf16 fused forward and backward stay within bf16 rounding of the reference") {
  if (!bf16_available()) return;
  std::mt19937_64 rng(11);
  for (const std::vector<int>& sizes : {std::vector<int>{5, 256, 256, 3}, std::vector<int>{5, 40, 30, 20, 3}}) {
    nn::Mlp net(sizes), g_ref(sizes), g(sizes);
    nn::initialise(net, nn::Init::pytorch, rng);
    for (int n : {37, 512}) {
      nn::Matrix x = nn::Matrix::Random(sizes.front(), n);
      nn::Matrix dq = nn::Matrix::Random(sizes.back(), n);
      nn::MlpWorkspace ref(sizes, n, Kernel::reference), ws(sizes, n, Kernel::bf16);
      ref.input(n) = x;
      ws.input(n) = x;
      const nn::Matrix y_ref = ref.forward(net, n), y = ws.forward(net, n);
      ref.output_gradient(n) = dq;
      ws.output_gradient(n) = dq;
      ref.backward(net, n, g_ref);
      ws.backward(net, n, g);
      INFO("net " << sizes.size() << " layers, n " << n);
      const double gy = relative_gap(y_ref.data(), y.data(), y.size());
      const double gg = relative_gap(g_ref.flat().data(), g.flat().data(), g.flat().size());
      WARN("bf16 against reference: output gap " << gy << ", gradient gap " << gg);
      // Measured: outputs 2-4e-4, gradients 3e-4 (n 37) to 1.5-1.7e-2 (n 512: the gradients sum
      // 512 samples whose deltas passed two bf16 products). fp32 kernels: < 1e-5; a wrong
      // product gives gaps of order 1.
      CHECK(gy < 1e-2);
      CHECK(gg < 5e-2);
      CHECK(gg > 1e-6);  // bf16 really ran
    }
  }
}

TEST_CASE("nn: bf16 DQN updates learn like fp32 and repeat bit for bit for a given thread count") {
  if (!bf16_available()) return;
  const int updates = 300;
  dqn::ReplayBuffer buffer(4000, 5);
  std::mt19937_64 fill(5);
  std::normal_distribution<float> normal(0.0f, 1.0f);
  for (int i = 0; i < buffer.capacity(); ++i) {
    float o[5], o2[5];
    for (int j = 0; j < 5; ++j) o[j] = normal(fill), o2[j] = normal(fill);
    buffer.add(o, i % 3, normal(fill), o2, i % 40 == 0);
  }
  auto train = [&](Kernel k, int threads) {
    nn::set_kernel(k);
    dqn::LearnerConfig lc;
    lc.batch_size = 256;
    lc.threads = threads;
    lc.target_cache = true;
    lc.replay_capacity = buffer.capacity();
    lc.adam.learning_rate = 1e-3f;
    dqn::Learner learner(lc, 9);
    std::mt19937_64 rng(4);
    std::vector<std::int32_t> idx(lc.batch_size);
    std::vector<float> losses;
    for (int s = 0; s < updates; ++s) {
      buffer.sample(rng, idx.data(), lc.batch_size);
      losses.push_back(learner.update(buffer, idx.data()).loss);
      if ((s + 1) % 100 == 0) learner.update_target(1.0);
    }
    nn::MlpWorkspace probe(lc.sizes, 64, Kernel::reference);
    for (int j = 0; j < 64; ++j) probe.input(64).col(j) = nn::ConstVectorMap(buffer.observation(j * 50), 5);
    const nn::Matrix q = probe.forward(learner.online(), 64);
    return std::tuple{losses, nn::Vector(learner.online().flat()), q};
  };
  const auto [loss_ref, params_ref, q_ref] = train(Kernel::reference, 1);
  CHECK(loss_ref.back() < 0.8f * loss_ref.front());
  for (int threads : {1, 2}) {
    if (pendulum::testing::emulated() && threads == 1) continue;
    INFO("threads " << threads);
    const auto [loss, params, q] = train(Kernel::bf16, threads);
    double early = 0.0, late = 0.0;
    for (std::size_t s = 0; s < loss.size(); ++s) {
      const double gap = std::abs(loss[s] - loss_ref[s]) / loss_ref[s];
      (s < 50 ? early : late) = std::max(s < 50 ? early : late, gap);
    }
    const double q_gap = relative_gap(q_ref.data(), q.data(), q.size());
    WARN("bf16: relative loss gap, first 50 steps " << early << ", steps 50-" << updates << " " << late
                                                   << "; Q on 64 states " << q_gap);
    CHECK(loss.back() < 0.8f * loss.front());
    // Measured (1 and 2 threads): loss 2e-3 over the first 50 steps, 1.3-1.4e-2 after, Q 5-6e-2.
    // The fp32 kernels' bounds above, except the first 50 steps (1e-3 there: bf16 rounds each
    // product's inputs by up to 2^-9, so the loss differs from the first step on).
    CHECK(early < 1e-2);
    CHECK(late < 5e-2);
    CHECK(q_gap < 0.12);
    const auto [loss2, params2, q2] = train(Kernel::bf16, threads);
    CHECK(loss2 == loss);
    CHECK(params2 == params);
  }
  nn::set_kernel(nn::auto_kernel());
}
