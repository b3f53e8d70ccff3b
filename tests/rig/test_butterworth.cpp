#include <catch2/catch.hpp>

#include <cmath>
#include <numbers>
#include <stdexcept>

#include "pendulum/lli/hw/butterworth.hpp"

using pendulum::lli::hw::Butterworth4;

TEST_CASE("rig: coefficients match the reference design butter(4, 0.5)", "[butterworth]") {
  // fc = fs/4 (the original rig: 12.5 Hz at 50 Hz). Reference: scipy.signal.butter(4, 0.5).
  Butterworth4 f(12.5, 50.0);
  const double b_ref[5] = {0.09398085, 0.37592340, 0.56388509, 0.37592340, 0.09398085};
  const double a_ref[5] = {1.0, 0.0, 0.48602882, 0.0, 0.01766480};
  for (int i = 0; i < 5; ++i) {
    CHECK(f.b()[i] == Approx(b_ref[i]).margin(2e-8));
    CHECK(f.a()[i] == Approx(a_ref[i]).margin(2e-8));
  }
}

namespace {
double steady_gain(double f_signal, double fc, double fs) {
  Butterworth4 f(fc, fs);
  double peak = 0.0;
  const int n = static_cast<int>(fs * 20);
  for (int k = 0; k < n; ++k) {
    const double y = f.filter(std::sin(2.0 * std::numbers::pi * f_signal * k / fs));
    if (k > n / 2) peak = std::fmax(peak, std::fabs(y));
  }
  return peak;
}
}  // namespace

TEST_CASE("rig: gain: 1 at DC, 1/sqrt(2) at the cut-off, -24 dB/octave beyond", "[butterworth]") {
  CHECK(steady_gain(0.1, 10.0, 1000.0) == Approx(1.0).margin(1e-3));
  CHECK(steady_gain(10.0, 10.0, 1000.0) == Approx(std::sqrt(0.5)).margin(2e-3));
  // Analogue prototype at 4 fc: 1/sqrt(1 + 4^8) = 0.0039; the bilinear map only lowers it.
  CHECK(steady_gain(40.0, 10.0, 1000.0) < 0.0045);
}

TEST_CASE("rig: reset(v) starts at steady state: no transient", "[butterworth]") {
  Butterworth4 f(12.5, 50.0);
  f.reset(0.3);
  for (int k = 0; k < 50; ++k) CHECK(f.filter(0.3) == Approx(0.3).margin(1e-12));
}

TEST_CASE("rig: a cut-off at or above Nyquist is refused with the numbers", "[butterworth]") {
  CHECK_THROWS_WITH(Butterworth4(12.5, 20.0), Catch::Contains("12.5") && Catch::Contains("10"));
  CHECK_THROWS_AS(Butterworth4(0.0, 50.0), std::invalid_argument);
}
