#include "pendulum/nn/optim.hpp"

#include <cmath>

namespace pendulum::nn {

float huber_loss(const float* prediction, const float* target, float* grad, int n, float delta) {
  double loss = 0.0;
  const float inv_n = 1.0f / float(n);
  for (int i = 0; i < n; ++i) {
    loss += huber_term(prediction[i] - target[i], &grad[i], delta);
    grad[i] *= inv_n;
  }
  return float(loss / n);
}

float clip_grad_norm(Vector& g, float max_norm) {
  const float norm = g.norm();
  const float coef = max_norm / (norm + 1e-6f);
  if (coef < 1.0f) g *= coef;
  return norm;
}

Adam::Adam(Eigen::Index n, AdamConfig config)
    : m(Vector::Zero(n)), v(Vector::Zero(n)), config_(config) {}

void Adam::step(Vector& p, const Vector& g) {
  ++steps;
  const float b1 = config_.beta1, b2 = config_.beta2;
  // Scalars in double as PyTorch computes them in Python floats, then applied in float32, with
  // torch.optim.Adam's (foreach=False) operation order so that results agree to the last bit:
  //   m = m*b1 + g*(1-b1);  v = v*b2 + (1-b2)*(g*g);  p += -step_size * (m / (sqrt(v)/bc2 + eps))
  const double bias1 = 1.0 - std::pow(double(b1), double(steps));
  const float bias2_sqrt = float(std::sqrt(1.0 - std::pow(double(b2), double(steps))));
  const float step_size = float(double(config_.learning_rate) / bias1);
  auto ga = g.array();
  m.array() = m.array() * b1 + ga * (1.0f - b1);
  v.array() = v.array() * b2 + (1.0f - b2) * (ga * ga);
  p.array() -= step_size * (m.array() / (v.array().sqrt() / bias2_sqrt + config_.eps));
}

}  // namespace pendulum::nn
