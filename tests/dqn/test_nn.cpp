// The NN core: finite-difference gradients of every layer and of the loss, Adam and clipping
// against hand-computed values, initialisation bounds, the single-observation path.
#include <catch2/catch.hpp>

#include <cmath>
#include <random>

#include "pendulum/nn/mlp.hpp"
#include "pendulum/nn/optim.hpp"
#include "pendulum/nn/shard_pool.hpp"

using namespace pendulum::nn;

namespace {

// Loss L = sum_i c_i . output_i, so that d L / d output = c (any upstream gradient).
double weighted_loss(const Mlp& net, const Matrix& x, const Matrix& c) {
  MlpWorkspace ws(net.sizes(), int(x.cols()));
  ws.input(int(x.cols())) = x;
  const auto y = ws.forward(net, int(x.cols()));
  return double((y.array() * c.array()).sum());
}

// Smallest |pre-activation| over all hidden units and samples: finite differences are only
// meaningful away from the ReLU kinks.
float min_hidden_margin(const Mlp& net, const Matrix& x) {
  Matrix a = x;
  float margin = INFINITY;
  for (int l = 0; l + 1 < net.layer_count(); ++l) {
    Matrix z = (net.weight(l) * a).colwise() + net.bias(l);
    margin = std::min(margin, z.cwiseAbs().minCoeff());
    a = z.cwiseMax(0.0f);
  }
  return margin;
}

}  // namespace

TEST_CASE("nn: backward matches central finite differences for every weight, bias and input") {
  std::mt19937_64 rng(7);
  Mlp net({3, 6, 5, 2});
  initialise(net, Init::he, rng);
  for (int l = 0; l < net.layer_count(); ++l) net.bias(l).setRandom();  // non-zero biases too
  const int n = 4;
  Matrix x = Matrix::Random(3, n), c = Matrix::Random(2, n);
  const float h = 1e-3f;
  // No unit may sit so close to its kink that a step of h in one input or weight crosses it.
  REQUIRE(min_hidden_margin(net, x) > 5 * h);

  MlpWorkspace ws(net.sizes(), n);
  ws.enable_input_gradient();
  ws.input(n) = x;
  ws.forward(net, n);
  ws.output_gradient(n) = c;
  Mlp grad(net.sizes());
  ws.backward(net, n, grad);

  for (Eigen::Index i = 0; i < net.parameter_count(); ++i) {
    Mlp plus = net, minus = net;
    plus.flat()[i] += h;
    minus.flat()[i] -= h;
    const double numeric = (weighted_loss(plus, x, c) - weighted_loss(minus, x, c)) / (2.0 * h);
    INFO("parameter " << i);
    CHECK(grad.flat()[i] == Approx(numeric).margin(2e-3).epsilon(1e-2));
  }
  for (int j = 0; j < n; ++j)
    for (int r = 0; r < 3; ++r) {
      Matrix xp = x, xm = x;
      xp(r, j) += h;
      xm(r, j) -= h;
      const double numeric = (weighted_loss(net, xp, c) - weighted_loss(net, xm, c)) / (2.0 * h);
      CHECK(ws.input_gradient(n)(r, j) == Approx(numeric).margin(2e-3).epsilon(1e-2));
    }
}

TEST_CASE("nn: a forward on the first n columns ignores the rest of the workspace") {
  std::mt19937_64 rng(1);
  Mlp net({5, 8, 3});
  initialise(net, Init::pytorch, rng);
  MlpWorkspace big(net.sizes(), 10), small(net.sizes(), 3);
  Matrix x = Matrix::Random(5, 3);
  big.input(10).setConstant(1e6f);
  big.input(3) = x;
  small.input(3) = x;
  const Matrix a = big.forward(net, 3), b = small.forward(net, 3);
  CHECK(a.isApprox(b, 1e-6f));
}

TEST_CASE("nn: Huber loss and its gradient match the definition and finite differences") {
  const float pred[4] = {0.2f, -3.0f, 2.5f, 1.0f};
  const float target[4] = {0.0f, 0.0f, 0.0f, 1.5f};
  float grad[4];
  const float loss = huber_loss(pred, target, grad, 4);
  // 0.5*0.04, 3-0.5, 2.5-0.5, 0.5*0.25  -> mean
  CHECK(loss == Approx((0.02 + 2.5 + 2.0 + 0.125) / 4.0));
  CHECK(grad[0] == Approx(0.2 / 4));
  CHECK(grad[1] == Approx(-1.0 / 4));
  CHECK(grad[2] == Approx(1.0 / 4));
  CHECK(grad[3] == Approx(-0.5 / 4));
  for (int i = 0; i < 4; ++i) {
    float p[4], m[4], unused[4];
    std::copy(pred, pred + 4, p);
    std::copy(pred, pred + 4, m);
    p[i] += 1e-3f;
    m[i] -= 1e-3f;
    const double numeric = (huber_loss(p, target, unused, 4) - huber_loss(m, target, unused, 4)) / 2e-3;
    CHECK(grad[i] == Approx(numeric).margin(1e-3));
  }
}

TEST_CASE("nn: Adam reproduces hand-computed steps (torch.optim.Adam arithmetic)") {
  Adam adam(2, AdamConfig{0.1f, 0.9f, 0.999f, 1e-8f});
  Vector p(2), g(2);
  p << 1.0f, -2.0f;
  g << 0.5f, -4.0f;
  adam.step(p, g);
  // Step 1: m = 0.1 g, v = 0.001 g^2, m_hat = g, v_hat = g^2 -> p -= lr * sign(g) (up to eps).
  CHECK(p[0] == Approx(0.9).epsilon(1e-6));
  CHECK(p[1] == Approx(-1.9).epsilon(1e-6));
  g << -0.5f, 1.0f;
  adam.step(p, g);
  // Step 2, by hand: m = 0.9 m1 + 0.1 g, v = 0.999 v1 + 0.001 g^2,
  // p -= lr/(1-0.9^2) * m / (sqrt(v)/sqrt(1-0.999^2) + eps).
  auto expected = [](double p1, double g1, double g2) {
    const double m = 0.9 * (0.1 * g1) + 0.1 * g2;
    const double v = 0.999 * (0.001 * g1 * g1) + 0.001 * g2 * g2;
    return p1 - 0.1 / (1 - 0.81) * m / (std::sqrt(v) / std::sqrt(1 - 0.999 * 0.999) + 1e-8);
  };
  CHECK(p[0] == Approx(expected(0.9, 0.5, -0.5)).epsilon(1e-5));
  CHECK(p[1] == Approx(expected(-1.9, -4.0, 1.0)).epsilon(1e-5));
  CHECK(adam.steps == 2);
}

TEST_CASE("nn: gradient-norm clipping scales to max_norm and leaves small gradients alone") {
  Vector g(2);
  g << 30.0f, 40.0f;
  CHECK(clip_grad_norm(g, 10.0f) == Approx(50.0f));
  CHECK(g.norm() == Approx(10.0f).epsilon(1e-5));
  CHECK(g[0] / g[1] == Approx(0.75f));
  Vector s(2);
  s << 3.0f, 4.0f;
  clip_grad_norm(s, 10.0f);
  CHECK(s[0] == 3.0f);
  CHECK(s[1] == 4.0f);
}

TEST_CASE("nn: initialisations respect their bounds") {
  std::mt19937_64 rng(3);
  Mlp net({5, 256, 3});
  initialise(net, Init::pytorch, rng);
  CHECK(net.weight(0).cwiseAbs().maxCoeff() <= 1.0f / std::sqrt(5.0f));
  CHECK(net.weight(0).cwiseAbs().maxCoeff() > 0.9f / std::sqrt(5.0f));
  CHECK(net.bias(1).cwiseAbs().maxCoeff() <= 1.0f / 16.0f);
  CHECK(net.bias(1).cwiseAbs().maxCoeff() > 0.0f);
  initialise(net, Init::he, rng);
  CHECK(net.weight(1).cwiseAbs().maxCoeff() <= std::sqrt(6.0f / 256.0f));
  CHECK(net.bias(0).isZero());
  CHECK_THROWS_WITH(parse_init("glorot"), Catch::Contains("glorot"));
}

TEST_CASE("nn: argmax_action agrees with the batched forward") {
  std::mt19937_64 rng(5);
  Mlp net({5, 64, 64, 3});
  initialise(net, Init::pytorch, rng);
  MlpWorkspace ws(net.sizes(), 200);
  ws.input(200).setRandom();
  const Matrix q = ws.forward(net, 200);
  const Matrix x = ws.input(200);
  Vector a, b;
  for (int j = 0; j < 200; ++j) {
    Eigen::Index best;
    q.col(j).maxCoeff(&best);
    Vector obs = x.col(j);
    CHECK(argmax_action(net, obs.data(), a, b) == int(best));
  }
}

TEST_CASE("nn: the shard pool runs every shard exactly once per run") {
  ShardPool pool(3);
  struct Ctx {
    int hits[3] = {0, 0, 0};
  } ctx;
  for (int r = 0; r < 100; ++r)
    pool.run([](void* p, int k) { static_cast<Ctx*>(p)->hits[k]++; }, &ctx);
  CHECK(ctx.hits[0] == 100);
  CHECK(ctx.hits[1] == 100);
  CHECK(ctx.hits[2] == 100);
}
