#pragma once
// The state digitisation of the paper (§4): per observation dimension n uniform edges on
// [-limit, +limit] (numpy.linspace), n+1 cells (numpy.digitize: cell = number of edges <= v, so
// values beyond the edges fall in the two outer cells), and one flat float32 Q-table index.
#include <array>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <vector>

#include "pendulum/sim/state.hpp"

namespace pendulum::qlearn {

inline constexpr int kDims = sim::kObservationSize;  // x, xdot, cos theta, sin theta, thetadot
inline constexpr int kActions = sim::kActionCount;   // 0 = -U, 1 = 0 V, 2 = +U
inline constexpr std::array<const char*, kDims> kDimNames{"x", "xdot", "cos_theta", "sin_theta",
                                                         "thetadot"};

class Grid {
 public:
  // edges[d] >= 1 edges on [-limits[d], +limits[d]]; limits[d] > 0. Throws std::invalid_argument.
  Grid(const std::array<int, kDims>& edges, const std::array<double, kDims>& limits);

  // Exactly numpy.digitize(v, linspace(-L, L, n)): the arithmetic guess is off by at most one
  // cell next to an edge, and one comparison each way against the stored edges corrects it, so
  // values on an edge land where numpy puts them. NaN lands in cell 0.
  int cell(int d, double v) const {
    const Axis& a = axes_[d];
    double g = v * a.inv_step + a.offset;  // the guess: (v - first) / step + 1, to ~1e-15
    g = g > 0.0 ? g : 0.0;  // also maps NaN to 0
    g = g < a.top ? g : a.top;
    int k = int(g);
    // Well inside a cell the guess is exact (its error is ~1e-13 cells); only next to an edge is
    // it checked. The branch is almost never taken, so the table lookup does not wait for it.
    const double frac = g - double(k);
    if (frac > 1e-6 && frac < 1.0 - 1e-6) [[likely]]
      return k;
    const double* e = a.padded.data();  // e[k] = edge k-1; e[0] and e[n+1] are NaN sentinels
    k -= int(v < e[k]);
    k += int(v >= e[k + 1]);
    return k;
  }

  std::size_t state_index(const sim::Observation& o) const {
    std::size_t i = 0;
    for (int d = 0; d < kDims; ++d) i += std::size_t(cell(d, o[d])) * axes_[d].stride;
    return i;
  }

  std::size_t states() const { return states_; }
  std::size_t entries() const { return states_ * kActions; }  // Q-table floats
  std::size_t bytes() const { return entries() * sizeof(float); }
  int edge_count(int d) const { return axes_[d].n; }
  double limit(int d) const { return limits_[d]; }
  const std::vector<double>& edges(int d) const { return axes_[d].edges; }

 private:
  struct Axis {
    int n = 0;
    double first = 0.0, inv_step = 0.0, offset = 0.0, top = 0.0;
    std::size_t stride = 0;
    std::vector<double> edges, padded;
  };
  std::array<Axis, kDims> axes_;
  std::array<double, kDims> limits_{};
  std::size_t states_ = 0;
};

// Epsilon for training episode k (0-based), the paper (§4):
// max(epsilon_min, min(1, 1 - log10((k+1)/d))), d = episodes * decay_fraction (the paper: /10).
inline double epsilon_for_episode(std::uint64_t k, double d, double epsilon_min) {
  const double e = 1.0 - std::log10(double(k + 1) / d);
  return std::fmax(epsilon_min, std::fmin(1.0, e));
}

}  // namespace pendulum::qlearn
