#include "pendulum/qlearn/grid.hpp"

#include <algorithm>
#include <limits>
#include <stdexcept>
#include <string>

namespace pendulum::qlearn {

Grid::Grid(const std::array<int, kDims>& edges, const std::array<double, kDims>& limits)
    : limits_(limits) {
  states_ = 1;
  for (int d = 0; d < kDims; ++d) {
    const int n = edges[d];
    const double L = limits[d];
    if (n < 1 || n > 100000)
      throw std::invalid_argument(std::string("bins.") + kDimNames[d] + " = " + std::to_string(n) +
                                  ": must be between 1 and 100000 edges");
    if (!(L > 0.0) || !std::isfinite(L))
      throw std::invalid_argument(std::string("limits.") + kDimNames[d] + " = " + std::to_string(L) +
                                  ": must be a finite number > 0");
    Axis& a = axes_[d];
    a.n = n;
    a.first = -L;
    a.edges.resize(std::size_t(n));
    // numpy.linspace: start + i*step, the last edge set to stop exactly.
    const double step = n > 1 ? (2.0 * L) / double(n - 1) : 0.0;
    for (int i = 0; i < n; ++i) a.edges[std::size_t(i)] = -L + double(i) * step;
    if (n > 1) a.edges.back() = L;
    a.inv_step = n > 1 ? 1.0 / step : 0.0;
    a.offset = 1.0 - a.first * a.inv_step;
    a.top = double(n);
    a.padded.assign(std::size_t(n) + 2, std::numeric_limits<double>::quiet_NaN());
    std::copy(a.edges.begin(), a.edges.end(), a.padded.begin() + 1);
    const std::size_t cells = std::size_t(n) + 1;
    if (states_ > std::numeric_limits<std::size_t>::max() / cells / kActions / sizeof(float))
      throw std::invalid_argument("the grid's Q-table does not fit in this machine's address space");
    states_ *= cells;
  }
  // Row-major in observation order: the last dimension (thetadot) varies fastest.
  std::size_t stride = 1;
  for (int d = kDims - 1; d >= 0; --d) {
    axes_[d].stride = stride;
    stride *= std::size_t(axes_[d].n) + 1;
  }
}

}  // namespace pendulum::qlearn
