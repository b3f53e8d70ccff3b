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

MlpWorkspace::MlpWorkspace(const std::vector<int>& sizes, int max_batch) : max_batch_(max_batch) {
  if (max_batch <= 0) throw std::invalid_argument("workspace batch size must be positive");
  for (int s : sizes) act_.emplace_back(Matrix::Zero(s, max_batch));
  for (size_t l = 1; l < sizes.size(); ++l) delta_.emplace_back(Matrix::Zero(sizes[l], max_batch));
}

void MlpWorkspace::enable_input_gradient() {
  input_grad_ = Matrix::Zero(act_.front().rows(), max_batch_);
}

ConstColumns MlpWorkspace::forward(const Mlp& net, int n) {
  const int L = net.layer_count();
  for (int l = 0; l < L; ++l) {
    auto out = act_[l + 1].leftCols(n);
    out.noalias() = net.weight(l) * act_[l].leftCols(n);
    if (l + 1 < L)
      out = (out.colwise() + net.bias(l)).cwiseMax(0.0f);
    else
      out.colwise() += net.bias(l);
  }
  return std::as_const(act_.back()).leftCols(n);
}

void MlpWorkspace::backward(const Mlp& net, int n, Mlp& grad) {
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

int argmax_action(const Mlp& net, const float* observation, Vector& a, Vector& b) {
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
  Eigen::Index best = 0;
  in->head(net.output_size()).maxCoeff(&best);
  return int(best);
}

}  // namespace pendulum::nn
