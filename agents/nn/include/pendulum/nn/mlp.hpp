#pragma once
// A fully connected network (hidden layers ReLU, output linear) on Eigen, float32.
//
// Layout (agents/nn/README.md): feature-major, one column per sample, so a
// layer is one GEMM W(out x in) * X(in x batch) and the batch is contiguous in memory. All
// parameters live in one flat vector (layer by layer: W column-major, then b), so that Adam, the
// gradient norm, the target-network copy and the checkpoint are each one loop over one buffer.
#include <Eigen/Core>

#include "pendulum/nn/kernel.hpp"

#include <cstdint>
#include <optional>
#include <random>
#include <string_view>
#include <vector>

namespace pendulum::nn {

using Matrix = Eigen::Matrix<float, Eigen::Dynamic, Eigen::Dynamic>;  // column-major
using Vector = Eigen::Matrix<float, Eigen::Dynamic, 1>;
using MatrixMap = Eigen::Map<Matrix>;
using ConstMatrixMap = Eigen::Map<const Matrix>;
using VectorMap = Eigen::Map<Vector>;
using ConstVectorMap = Eigen::Map<const Vector>;
// The first n columns (samples) of a workspace matrix.
using Columns = Eigen::Block<Matrix, Eigen::Dynamic, Eigen::Dynamic, true>;
using ConstColumns = Eigen::Block<const Matrix, Eigen::Dynamic, Eigen::Dynamic, true>;

class Mlp {
 public:
  Mlp() = default;
  // sizes = {inputs, hidden..., outputs}, e.g. {5, 256, 256, 3}. Parameters start at zero.
  explicit Mlp(std::vector<int> sizes);

  const std::vector<int>& sizes() const { return sizes_; }
  int layer_count() const { return int(sizes_.size()) - 1; }
  int input_size() const { return sizes_.front(); }
  int output_size() const { return sizes_.back(); }
  Eigen::Index parameter_count() const { return flat_.size(); }

  MatrixMap weight(int layer);  // sizes[layer + 1] x sizes[layer]
  ConstMatrixMap weight(int layer) const;
  VectorMap bias(int layer);    // sizes[layer + 1]
  ConstVectorMap bias(int layer) const;

  Vector& flat() { return flat_; }
  const Vector& flat() const { return flat_; }

  bool same_shape(const Mlp& other) const { return sizes_ == other.sizes_; }

 private:
  std::vector<int> sizes_;
  std::vector<Eigen::Index> offset_;  // start of layer l's W; its b follows W
  Vector flat_;
};

enum class Init {
  pytorch,  // torch.nn.Linear's default: W, b ~ U(±1/sqrt(fan_in)) (what the authors' SB3 used)
  he,       // W ~ U(±sqrt(6/fan_in)), b = 0
  xavier,   // W ~ U(±sqrt(6/(fan_in+fan_out))), b = 0
};
Init parse_init(std::string_view name);  // throws std::invalid_argument
std::string_view to_string(Init init);
void initialise(Mlp& net, Init init, std::mt19937_64& rng);

// Activations and gradients for up to `max_batch` samples, allocated once. forward() and
// backward() never allocate (checked by tests/dqn/test_nn_no_alloc.cpp).
class MlpWorkspace {
 public:
  MlpWorkspace() = default;
  // kernel: see kernel.hpp; by default current_kernel() at construction.
  MlpWorkspace(const std::vector<int>& sizes, int max_batch, std::optional<Kernel> kernel = {});
  int max_batch() const { return max_batch_; }
  Kernel kernel() const { return kernel_; }

  // Fill the first n columns, then call forward(net, n).
  Columns input(int n) { return act_.front().leftCols(n); }
  // Output of the last layer for the first n columns of input() (out x n).
  ConstColumns forward(const Mlp& net, int n);
  ConstColumns output(int n) const { return act_.back().leftCols(n); }

  // d loss / d output for the last forward() (out x n): fill it, then call backward().
  Columns output_gradient(int n) { return delta_.back().leftCols(n); }
  // Writes d loss / d parameters into `grad` (same shape as `net`; overwritten, not added).
  void backward(const Mlp& net, int n, Mlp& grad);
  // d loss / d input after backward() (in x n); computed only if asked for at construction.
  ConstColumns input_gradient(int n) const { return input_grad_.leftCols(n); }
  void enable_input_gradient();

 private:
  void forward_reference(const Mlp& net, int n);
  void forward_fused(const Mlp& net, int n);
  void backward_reference(const Mlp& net, int n, Mlp& grad);
  void backward_fused(const Mlp& net, int n, Mlp& grad);

  int max_batch_ = 0;
  Kernel kernel_ = Kernel::reference;
  std::vector<float> wt_, dwt_;  // the output layer's weights and their gradient, transposed
  std::vector<Matrix> act_;    // act_[0] = input, act_[l + 1] = output of layer l (after ReLU)
  std::vector<Matrix> delta_;  // delta_[l] = d loss / d pre-activation of layer l
  Matrix input_grad_;
};

// The Q-values of one observation without a workspace (the `run` loop, evaluation): the network's
// outputs, in one of the two buffers. Allocation-free once the buffers have been sized (by the
// first call).
const float* q_values(const Mlp& net, const float* observation, Vector& buffer_a, Vector& buffer_b);
// The greedy action of one observation (the first of equal maxima), as q_values.
int argmax_action(const Mlp& net, const float* observation, Vector& buffer_a, Vector& buffer_b);

}  // namespace pendulum::nn
