#pragma once
// Loss, gradient clipping and Adam, each with exactly PyTorch's arithmetic (the authors' SB3 stack),
// so that the hyperparameters of docs/paper-agents.md mean the same thing here.
#include <cstdint>

#include "pendulum/nn/mlp.hpp"

namespace pendulum::nn {

// One Huber term for the difference d = prediction - target; writes its derivative into *grad.
inline float huber_term(float d, float* grad, float delta = 1.0f) {
  const float ad = d < 0 ? -d : d;
  if (ad < delta) {
    *grad = d / delta;
    return 0.5f * d * d / delta;
  }
  *grad = d > 0 ? 1.0f : -1.0f;
  return ad - 0.5f * delta;
}

// torch.nn.functional.smooth_l1_loss (Huber, delta 1), reduction mean over n samples. Writes
// d loss / d prediction into grad[i] and returns the loss.
float huber_loss(const float* prediction, const float* target, float* grad, int n,
                 float delta = 1.0f);

// torch.nn.utils.clip_grad_norm_: scales g by max_norm / (norm + 1e-6) if that is < 1.
// Returns the norm before clipping.
float clip_grad_norm(Vector& g, float max_norm);

struct AdamConfig {
  float learning_rate = 3e-4f;
  float beta1 = 0.9f;
  float beta2 = 0.999f;
  float eps = 1e-8f;
};

class Adam {
 public:
  Adam() = default;
  Adam(Eigen::Index parameter_count, AdamConfig config);
  // p -= lr * m_hat / (sqrt(v_hat) + eps), in torch.optim.Adam's operation order.
  void step(Vector& parameters, const Vector& gradient);

  const AdamConfig& config() const { return config_; }
  void set_learning_rate(float lr) { config_.learning_rate = lr; }
  std::int64_t steps = 0;
  Vector m;  // first moment
  Vector v;  // second moment

 private:
  AdamConfig config_;
};

}  // namespace pendulum::nn
