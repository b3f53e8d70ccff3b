#include "pendulum/lli/hw/butterworth.hpp"

#include <cmath>
#include <numbers>
#include <stdexcept>
#include <string>

namespace pendulum::lli::hw {

Butterworth4::Butterworth4(double cutoff_hz, double sample_hz) : cutoff_(cutoff_hz) {
  if (!(cutoff_hz > 0.0) || !(cutoff_hz < 0.5 * sample_hz))
    throw std::invalid_argument("Butterworth cut-off " + std::to_string(cutoff_hz) +
                                " Hz must be in (0, " + std::to_string(0.5 * sample_hz) +
                                ") Hz (half the loop rate)");
  const double K = std::tan(std::numbers::pi * cutoff_hz / sample_hz);
  // Pole pairs of the 4th-order Butterworth: Q = 1 / (2 cos(pi/8)) and 1 / (2 cos(3 pi/8)).
  const std::array<double, 2> Q{1.0 / (2.0 * std::cos(std::numbers::pi / 8.0)),
                                1.0 / (2.0 * std::cos(3.0 * std::numbers::pi / 8.0))};
  for (int i = 0; i < 2; ++i) {
    const double norm = 1.0 / (1.0 + K / Q[i] + K * K);
    Biquad& s = sections_[i];
    s.b0 = K * K * norm;
    s.b1 = 2.0 * s.b0;
    s.b2 = s.b0;
    s.a1 = 2.0 * (K * K - 1.0) * norm;
    s.a2 = (1.0 - K / Q[i] + K * K) * norm;
  }
}

double Butterworth4::filter(double x) { return sections_[1].step(sections_[0].step(x)); }

void Butterworth4::reset(double value) {
  for (auto& s : sections_) s.reset(value);
}

namespace {
std::array<double, 5> multiply(double p0, double p1, double p2, double q0, double q1, double q2) {
  return {p0 * q0, p0 * q1 + p1 * q0, p0 * q2 + p1 * q1 + p2 * q0, p1 * q2 + p2 * q1, p2 * q2};
}
}  // namespace

std::array<double, 5> Butterworth4::b() const {
  const auto& s = sections_;
  return multiply(s[0].b0, s[0].b1, s[0].b2, s[1].b0, s[1].b1, s[1].b2);
}
std::array<double, 5> Butterworth4::a() const {
  const auto& s = sections_;
  return multiply(1.0, s[0].a1, s[0].a2, 1.0, s[1].a1, s[1].a2);
}

}  // namespace pendulum::lli::hw
