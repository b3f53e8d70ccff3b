#include <catch2/catch.hpp>

#include <cmath>
#include <limits>
#include <random>

#include "pendulum/qlearn/grid.hpp"

using namespace pendulum;
using qlearn::Grid;

namespace {
// numpy.digitize by definition: the number of edges <= v.
int digitize_reference(const std::vector<double>& edges, double v) {
  int k = 0;
  for (double e : edges) k += v >= e ? 1 : 0;
  return k;
}
Grid paper_grid(int n = 10) { return Grid({10, 10, n, n, n}, {0.36, 1.0, 1.0, 1.0, 12.0}); }
}  // namespace

TEST_CASE("qlearn: edges are numpy.linspace(-L, L, n)", "[grid]") {
  const Grid g = paper_grid();
  const auto& e = g.edges(4);  // thetadot, +-12
  REQUIRE(e.size() == 10);
  CHECK(e.front() == -12.0);
  CHECK(e.back() == 12.0);
  for (int i = 0; i < 10; ++i) CHECK(e[std::size_t(i)] == Approx(-12.0 + i * 24.0 / 9.0).epsilon(1e-15));
}

TEST_CASE("qlearn: cell indexing on, next to and beyond every edge", "[grid]") {
  const Grid g = paper_grid(50);
  for (int d = 0; d < qlearn::kDims; ++d) {
    const auto& e = g.edges(d);
    const int n = g.edge_count(d);
    INFO("dimension " << qlearn::kDimNames[d]);
    for (int j = 0; j < n; ++j) {
      const double v = e[std::size_t(j)];
      CHECK(g.cell(d, v) == j + 1);  // on an edge: the upper cell, as numpy
      CHECK(g.cell(d, std::nextafter(v, -INFINITY)) == j);
      CHECK(g.cell(d, std::nextafter(v, INFINITY)) == j + 1);
    }
    CHECK(g.cell(d, -1e300) == 0);
    CHECK(g.cell(d, 1e300) == n);
    CHECK(g.cell(d, -INFINITY) == 0);
    CHECK(g.cell(d, INFINITY) == n);
    CHECK(g.cell(d, 2.0 * g.limit(d)) == n);
    CHECK(g.cell(d, -2.0 * g.limit(d)) == 0);
    CHECK(g.cell(d, std::numeric_limits<double>::quiet_NaN()) == 0);
  }
}

TEST_CASE("qlearn: cell indexing equals numpy.digitize on random values", "[grid]") {
  for (int n : {1, 2, 3, 10, 50}) {
    const Grid g({n, n, n, n, n}, {0.36, 1.0, 1.0, 1.0, 12.0});
    std::mt19937_64 rng(n);
    for (int d = 0; d < qlearn::kDims; ++d) {
      std::uniform_real_distribution<double> u(-1.3 * g.limit(d), 1.3 * g.limit(d));
      for (int i = 0; i < 20000; ++i) {
        const double v = u(rng);
        REQUIRE(g.cell(d, v) == digitize_reference(g.edges(d), v));
      }
    }
  }
}

TEST_CASE("qlearn: the flat index covers the table exactly once", "[grid]") {
  const Grid g({2, 1, 3, 1, 2}, {1, 1, 1, 1, 1});
  REQUIRE(g.states() == 3u * 2u * 4u * 2u * 3u);
  std::vector<int> seen(g.states(), 0);
  for (double a : {-2.0, 0.0, 2.0})
    for (double b : {-2.0, 2.0})
      for (double c : {-2.0, -0.5, 0.5, 2.0})
        for (double d : {-2.0, 2.0})
          for (double e : {-2.0, 0.0, 2.0}) ++seen[g.state_index({a, b, c, d, e})];
  for (int s : seen) CHECK(s == 1);
}

TEST_CASE("qlearn: Q-table sizes of the paper's grids", "[grid]") {
  CHECK(paper_grid(10).entries() == 3u * 161051u);  // 3 x 11^5
  const Grid fine({10, 10, 50, 50, 50}, {0.36, 1.0, 1.0, 1.0, 12.0});
  CHECK(fine.entries() == 3u * 121u * 132651u);     // 3 x 11^2 x 51^3 = 48.2 M
  CHECK(fine.bytes() == fine.entries() * 4u);
}

TEST_CASE("qlearn: a bad grid is refused", "[grid]") {
  CHECK_THROWS_WITH(Grid({0, 10, 10, 10, 10}, {1, 1, 1, 1, 1}), Catch::Contains("bins.x"));
  CHECK_THROWS_WITH(Grid({10, 10, 10, 10, 10}, {1, 1, 1, 1, -1}), Catch::Contains("limits.thetadot"));
  CHECK_THROWS_WITH(Grid({100000, 100000, 100000, 100000, 100000}, {1, 1, 1, 1, 1}),
                    Catch::Contains("address space"));
}

TEST_CASE("qlearn: epsilon schedule values (docs/paper-agents.md)", "[schedule]") {
  // d = episodes / 10 = 100 for 1000 episodes.
  const double d = 100.0, emin = 0.1;
  CHECK(qlearn::epsilon_for_episode(0, d, emin) == 1.0);    // 1 - log10(0.01) = 3, capped
  CHECK(qlearn::epsilon_for_episode(99, d, emin) == 1.0);   // (k+1)/d = 1
  CHECK(qlearn::epsilon_for_episode(199, d, emin) == Approx(1.0 - std::log10(2.0)));  // 0.699
  CHECK(qlearn::epsilon_for_episode(315, d, emin) == Approx(1.0 - std::log10(3.16)));
  CHECK(qlearn::epsilon_for_episode(499, d, emin) == Approx(0.30103).epsilon(1e-5));
  CHECK(qlearn::epsilon_for_episode(793, d, emin) == Approx(1.0 - std::log10(7.94)));
  CHECK(qlearn::epsilon_for_episode(999, d, emin) == emin);  // 1 - log10(10) = 0 -> epsilon_min
  CHECK(qlearn::epsilon_for_episode(100000, d, emin) == emin);
  // Monotone non-increasing.
  double last = 2.0;
  for (std::uint64_t k = 0; k < 2000; ++k) {
    const double e = qlearn::epsilon_for_episode(k, d, emin);
    REQUIRE(e <= last);
    last = e;
  }
}
