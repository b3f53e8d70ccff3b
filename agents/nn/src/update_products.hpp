#pragma once
// The products the DQN update runs (W X, dW = D Xᵀ, Wᵀ D; 256 x 256 weights, beta 0 and 1), on
// fixed pseudo-random inputs in [-1, 1), at a ragged and a full batch: what the OpenBLAS and bf16
// kernels' self-checks compare against a reference before either is used.
#include <cstddef>
#include <cstdint>
#include <vector>

namespace pendulum::nn::detail {

struct UpdateProduct {
  bool ta, tb;
  int m, n, k;
  const float *a, *b;
  int lda, ldb;
  float beta;
  int batch;
};

// Calls check(product) for each; stops at the first that returns false, and returns whether all passed.
template <class Check>
bool for_each_update_product(Check&& check) {
  std::uint32_t s = 12345;
  auto next = [&] {
    s = s * 1664525u + 1013904223u;
    return float(int(s >> 9) - (1 << 22)) / float(1 << 22);  // in [-1, 1)
  };
  const int h = 256;
  for (int n : {37, 512}) {
    std::vector<float> w(std::size_t(h) * h), x(std::size_t(h) * n), d(x.size());
    for (auto& v : w) v = next();
    for (auto& v : x) v = next();
    for (auto& v : d) v = next();
    for (float beta : {0.0f, 1.0f}) {
      const UpdateProduct products[] = {
          {false, false, h, n, h, w.data(), x.data(), h, h, beta, n},  // W X
          {false, true, h, h, n, d.data(), x.data(), h, h, beta, n},   // D Xᵀ
          {true, false, h, n, h, w.data(), d.data(), h, h, beta, n},   // Wᵀ D
      };
      for (const UpdateProduct& p : products)
        if (!check(p)) return false;
    }
  }
  return true;
}

}  // namespace pendulum::nn::detail
