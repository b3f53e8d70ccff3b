#include "pendulum/nn/mlp.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>
#include <utility>

namespace pendulum::nn {

Mlp::Mlp(std::vector<int> sizes) : sizes_(std::move(sizes)) {
  if (sizes_.size() < 2) throw std::invalid_argument("an MLP needs at least an input and an output size");
  Eigen::Index total = 0;
  for (size_t l = 0; l + 1 < sizes_.size(); ++l) {
    if (sizes_[l] <= 0 || sizes_[l + 1] <= 0)
      throw std::invalid_argument("MLP layer sizes must be positive");
    offset_.push_back(total);
    total += Eigen::Index(sizes_[l + 1]) * sizes_[l] + sizes_[l + 1];
  }
  flat_ = Vector::Zero(total);
}

MatrixMap Mlp::weight(int l) {
  return MatrixMap(flat_.data() + offset_[l], sizes_[l + 1], sizes_[l]);
}
ConstMatrixMap Mlp::weight(int l) const {
  return ConstMatrixMap(flat_.data() + offset_[l], sizes_[l + 1], sizes_[l]);
}
VectorMap Mlp::bias(int l) {
  return VectorMap(flat_.data() + offset_[l] + Eigen::Index(sizes_[l + 1]) * sizes_[l], sizes_[l + 1]);
}
ConstVectorMap Mlp::bias(int l) const {
  return ConstVectorMap(flat_.data() + offset_[l] + Eigen::Index(sizes_[l + 1]) * sizes_[l],
                        sizes_[l + 1]);
}

Init parse_init(std::string_view name) {
  if (name == "pytorch") return Init::pytorch;
  if (name == "he") return Init::he;
  if (name == "xavier") return Init::xavier;
  throw std::invalid_argument("unknown initialisation '" + std::string(name) +
                              "' (expected pytorch, he or xavier)");
}

std::string_view to_string(Init init) {
  switch (init) {
    case Init::pytorch: return "pytorch";
    case Init::he: return "he";
    case Init::xavier: return "xavier";
  }
  return "?";
}

void initialise(Mlp& net, Init init, std::mt19937_64& rng) {
  for (int l = 0; l < net.layer_count(); ++l) {
    const double fan_in = net.sizes()[l], fan_out = net.sizes()[l + 1];
    double w_bound = 0.0, b_bound = 0.0;
    switch (init) {
      case Init::pytorch: w_bound = b_bound = 1.0 / std::sqrt(fan_in); break;
      case Init::he: w_bound = std::sqrt(6.0 / fan_in); break;
      case Init::xavier: w_bound = std::sqrt(6.0 / (fan_in + fan_out)); break;
    }
    std::uniform_real_distribution<double> w(-w_bound, w_bound), b(-b_bound, b_bound);
    auto W = net.weight(l);
    for (Eigen::Index i = 0; i < W.size(); ++i) W.data()[i] = float(w(rng));
    auto B = net.bias(l);
    for (Eigen::Index i = 0; i < B.size(); ++i) B[i] = b_bound > 0 ? float(b(rng)) : 0.0f;
  }
}

MlpWorkspace::MlpWorkspace(const std::vector<int>& sizes, int max_batch, std::optional<Kernel> kernel)
    : max_batch_(max_batch), kernel_(kernel ? *kernel : current_kernel()) {
  if (max_batch <= 0) throw std::invalid_argument("workspace batch size must be positive");
  if (sizes.size() >= 2) {
    const std::size_t last = std::size_t(sizes[sizes.size() - 2]) * sizes.back();
    wt_.assign(last, 0.0f);
    dwt_.assign(last, 0.0f);
  }
  for (int s : sizes) act_.emplace_back(Matrix::Zero(s, max_batch));
  for (size_t l = 1; l < sizes.size(); ++l) delta_.emplace_back(Matrix::Zero(sizes[l], max_batch));
}

void MlpWorkspace::enable_input_gradient() {
  input_grad_ = Matrix::Zero(act_.front().rows(), max_batch_);
}

void MlpWorkspace::forward_reference(const Mlp& net, int n) {
  const int L = net.layer_count();
  for (int l = 0; l < L; ++l) {
    auto out = act_[l + 1].leftCols(n);
    out.noalias() = net.weight(l) * act_[l].leftCols(n);
    if (l + 1 < L)
      out = (out.colwise() + net.bias(l)).cwiseMax(0.0f);
    else
      out.colwise() += net.bias(l);
  }
}

void MlpWorkspace::backward_reference(const Mlp& net, int n, Mlp& grad) {
  const int L = net.layer_count();
  for (int l = L - 1; l >= 0; --l) {
    const auto delta = delta_[l].leftCols(n);
    grad.weight(l).noalias() = delta * act_[l].leftCols(n).transpose();
    // Column sums as a loop over contiguous columns: Eigen's rowwise().sum() walks rows (strided).
    auto gb = grad.bias(l);
    gb.setZero();
    for (int j = 0; j < n; ++j) gb += delta.col(j);
    if (l > 0) {
      auto prev = delta_[l - 1].leftCols(n);
      prev.noalias() = net.weight(l).transpose() * delta;
      // ReLU passes the gradient where its output was positive (PyTorch: zero at exactly 0). A
      // plain loop over the contiguous block vectorises to a masked blend; Eigen's mask-multiply
      // measured 7x slower.
      float* __restrict d = prev.data();
      const float* __restrict a = act_[l].data();
      const Eigen::Index count = prev.size();
      for (Eigen::Index i = 0; i < count; ++i) d[i] = a[i] > 0.0f ? d[i] : 0.0f;
    } else if (input_grad_.size() > 0) {
      input_grad_.leftCols(n).noalias() = net.weight(0).transpose() * delta;
    }
  }
}


// ---- Fused passes (kernels eigen and blas).
//
// Per layer l: z_l = W_l a_l + b_l, a_{l+1} = relu(z_l) (hidden) or z_l (output). The 256x256
// products go to gemm(); everything else is a loop over one column (one sample) at a time, whose
// few kilobytes stay in L1 while bias, ReLU, the tiny input and output layers and the ReLU mask are
// applied together, so the batch's activations are read and written once per layer instead of
// three or four times. Plain loops without reductions across lanes: they vectorise without
// -ffast-math, and their summation order is fixed (a run is reproducible).

namespace {

constexpr int kSmall = 16;  // layers with at most this many inputs or outputs skip the GEMM

// out(:, j) = b + W x(:, j) (+ ReLU) for a layer with few inputs (the observation layer).
void small_input_layer(const float* w, const float* b, int rows, int cols, const float* x,
                       float* out, int n, bool relu) {
  for (int j = 0; j < n; ++j) {
    float* __restrict o = out + std::size_t(j) * rows;
    const float* xj = x + std::size_t(j) * cols;
    for (int i = 0; i < rows; ++i) o[i] = b[i];
    for (int k = 0; k < cols; ++k) {
      const float xk = xj[k];
      const float* __restrict wk = w + std::size_t(k) * rows;
      for (int i = 0; i < rows; ++i) o[i] += wk[i] * xk;
    }
    if (relu)
      for (int i = 0; i < rows; ++i) o[i] = o[i] > 0.0f ? o[i] : 0.0f;
  }
}

// Sum of a[i] * b[i] with 16 lanes (one AVX-512 register), lanes added in a fixed order.
inline float dot(const float* __restrict a, const float* __restrict b, int count) {
  float lane[16] = {};
  int i = 0;
  for (; i + 16 <= count; i += 16)
    for (int t = 0; t < 16; ++t) lane[t] += a[i + t] * b[i + t];
  float s = 0.0f;
  for (; i < count; ++i) s += a[i] * b[i];
  for (int t = 0; t < 16; ++t) s += lane[t];
  return s;
}

}  // namespace

void MlpWorkspace::forward_fused(const Mlp& net, int n) {
  const int L = net.layer_count();
  for (int l = 0; l < L; ++l) {
    const int rows = net.sizes()[l + 1], cols = net.sizes()[l];
    const bool hidden = l + 1 < L;
    float* out = act_[l + 1].data();
    const float* in = act_[l].data();
    const float* b = net.bias(l).data();
    if (cols <= kSmall) {
      small_input_layer(net.weight(l).data(), b, rows, cols, in, out, n, hidden);
      continue;
    }
    gemm(kernel_, false, false, rows, n, cols, net.weight(l).data(), rows, in, cols, 0.0f, out, rows);
    const bool next_is_small_output = l + 2 == L && net.sizes()[L] <= kSmall;
    if (next_is_small_output) {
      // relu(z + b) in place and the output layer's few dot products, column by column.
      const int outs = net.sizes()[L];
      const auto w_next = net.weight(L - 1);
      for (int o = 0; o < outs; ++o)
        for (int i = 0; i < rows; ++i) wt_[std::size_t(o) * rows + i] = w_next(o, i);
      const float* b_next = net.bias(L - 1).data();
      float* q = act_[L].data();
      for (int j = 0; j < n; ++j) {
        float* __restrict a = out + std::size_t(j) * rows;
        for (int i = 0; i < rows; ++i) {
          const float z = a[i] + b[i];
          a[i] = z > 0.0f ? z : 0.0f;
        }
        for (int o = 0; o < outs; ++o)
          q[std::size_t(j) * outs + o] = b_next[o] + dot(wt_.data() + std::size_t(o) * rows, a, rows);
      }
      return;
    }
    for (int j = 0; j < n; ++j) {
      float* __restrict a = out + std::size_t(j) * rows;
      if (hidden)
        for (int i = 0; i < rows; ++i) {
          const float z = a[i] + b[i];
          a[i] = z > 0.0f ? z : 0.0f;
        }
      else
        for (int i = 0; i < rows; ++i) a[i] += b[i];
    }
  }
}

void MlpWorkspace::backward_fused(const Mlp& net, int n, Mlp& grad) {
  const int L = net.layer_count();
  int l = L - 1;
  bool bias_done = false;  // grad.bias(l) already summed by the pass that produced delta_[l]
  const int outs = net.sizes()[L];
  if (L >= 2 && outs <= kSmall && net.sizes()[L - 1] > kSmall) {
    // The output layer in one pass per column: its weight and bias gradients, delta of the
    // hidden layer below (Wᵀ d masked by ReLU) and that layer's bias gradient.
    const int h = net.sizes()[L - 1];
    const auto w = net.weight(L - 1);
    for (int o = 0; o < outs; ++o)
      for (int i = 0; i < h; ++i) wt_[std::size_t(o) * h + i] = w(o, i);
    std::fill(dwt_.begin(), dwt_.end(), 0.0f);
    float* gb_out = grad.bias(L - 1).data();
    for (int o = 0; o < outs; ++o) gb_out[o] = 0.0f;
    float* __restrict gb = grad.bias(L - 2).data();
    for (int i = 0; i < h; ++i) gb[i] = 0.0f;
    const float* dq = delta_[L - 1].data();
    const float* act = act_[L - 1].data();
    float* prev_all = delta_[L - 2].data();
    for (int j = 0; j < n; ++j) {
      const float* d = dq + std::size_t(j) * outs;
      const float* __restrict a = act + std::size_t(j) * h;
      float* __restrict prev = prev_all + std::size_t(j) * h;
      for (int i = 0; i < h; ++i) prev[i] = 0.0f;
      for (int o = 0; o < outs; ++o) {
        const float dv = d[o];
        gb_out[o] += dv;
        float* __restrict gw = dwt_.data() + std::size_t(o) * h;
        const float* __restrict wo = wt_.data() + std::size_t(o) * h;
        for (int i = 0; i < h; ++i) {
          gw[i] += dv * a[i];
          prev[i] += wo[i] * dv;
        }
      }
      for (int i = 0; i < h; ++i) {
        const float g = a[i] > 0.0f ? prev[i] : 0.0f;
        prev[i] = g;
        gb[i] += g;
      }
    }
    auto gw = grad.weight(L - 1);
    for (int o = 0; o < outs; ++o)
      for (int i = 0; i < h; ++i) gw(o, i) = dwt_[std::size_t(o) * h + i];
    l = L - 2;
    bias_done = true;
  }
  bool weight_done = false;  // grad.weight(0) already accumulated by the pass above layer 0
  for (; l >= 0; --l) {
    const int rows = net.sizes()[l + 1], cols = net.sizes()[l];
    const float* delta = delta_[l].data();
    if (!bias_done) {
      float* __restrict gb = grad.bias(l).data();
      for (int i = 0; i < rows; ++i) gb[i] = 0.0f;
      for (int j = 0; j < n; ++j) {
        const float* __restrict d = delta + std::size_t(j) * rows;
        for (int i = 0; i < rows; ++i) gb[i] += d[i];
      }
    }
    if (!weight_done) {
      if (cols <= kSmall) {
        float* gw = grad.weight(l).data();
        std::fill(gw, gw + std::size_t(rows) * cols, 0.0f);
        const float* x = act_[l].data();
        for (int j = 0; j < n; ++j) {
          const float* __restrict d = delta + std::size_t(j) * rows;
          for (int k = 0; k < cols; ++k) {
            const float xk = x[std::size_t(j) * cols + k];
            float* __restrict g = gw + std::size_t(k) * rows;
            for (int i = 0; i < rows; ++i) g[i] += d[i] * xk;
          }
        }
      } else {
        gemm(kernel_, false, true, rows, cols, n, delta, rows, act_[l].data(), cols, 0.0f,
             grad.weight(l).data(), rows);
      }
    }
    bias_done = weight_done = false;
    if (l == 0) {
      if (input_grad_.size() > 0)
        gemm(kernel_, true, false, cols, n, rows, net.weight(0).data(), rows, delta, rows, 0.0f,
             input_grad_.data(), cols);
      break;
    }
    // delta_[l-1] = Wᵀ delta masked by ReLU, with the bias gradient of layer l-1 (and, when that
    // is the small input layer, its weight gradient) in the same pass.
    float* prev_all = delta_[l - 1].data();
    gemm(kernel_, true, false, cols, n, rows, net.weight(l).data(), rows, delta, rows, 0.0f,
         prev_all, cols);
    const int below = net.sizes()[l - 1];
    const bool fuse_input = l - 1 == 0 && below <= kSmall;
    float* __restrict gb = grad.bias(l - 1).data();
    for (int i = 0; i < cols; ++i) gb[i] = 0.0f;
    float* gw0 = fuse_input ? grad.weight(0).data() : nullptr;
    if (fuse_input) std::fill(gw0, gw0 + std::size_t(cols) * below, 0.0f);
    const float* act = act_[l].data();
    const float* x = act_[0].data();
    for (int j = 0; j < n; ++j) {
      float* __restrict p = prev_all + std::size_t(j) * cols;
      const float* __restrict a = act + std::size_t(j) * cols;
      for (int i = 0; i < cols; ++i) {
        const float g = a[i] > 0.0f ? p[i] : 0.0f;
        p[i] = g;
        gb[i] += g;
      }
      if (fuse_input)
        for (int k = 0; k < below; ++k) {
          const float xk = x[std::size_t(j) * below + k];
          float* __restrict g = gw0 + std::size_t(k) * cols;
          for (int i = 0; i < cols; ++i) g[i] += p[i] * xk;
        }
    }
    bias_done = true;
    weight_done = fuse_input;
  }
}

ConstColumns MlpWorkspace::forward(const Mlp& net, int n) {
  if (kernel_ == Kernel::reference)
    forward_reference(net, n);
  else
    forward_fused(net, n);
  return std::as_const(act_.back()).leftCols(n);
}

void MlpWorkspace::backward(const Mlp& net, int n, Mlp& grad) {
  if (kernel_ == Kernel::reference)
    backward_reference(net, n, grad);
  else
    backward_fused(net, n, grad);
}

const float* q_values(const Mlp& net, const float* observation, Vector& a, Vector& b) {
  const int L = net.layer_count();
  const int widest = *std::max_element(net.sizes().begin(), net.sizes().end());
  if (a.size() < widest) a.resize(widest);  // first call only
  if (b.size() < widest) b.resize(widest);
  a.head(net.input_size()) = ConstVectorMap(observation, net.input_size());
  Vector* in = &a;
  Vector* out = &b;
  for (int l = 0; l < L; ++l) {
    const int rows = net.sizes()[l + 1], cols = net.sizes()[l];
    out->head(rows).noalias() = net.weight(l) * in->head(cols);
    out->head(rows) += net.bias(l);
    if (l + 1 < L) out->head(rows) = out->head(rows).cwiseMax(0.0f);
    std::swap(in, out);
  }
  return in->data();
}

int argmax_action(const Mlp& net, const float* observation, Vector& a, Vector& b) {
  Eigen::Index best = 0;
  ConstVectorMap(q_values(net, observation, a, b), net.output_size()).maxCoeff(&best);
  return int(best);
}

}  // namespace pendulum::nn
