#pragma once
// 4th-order Butterworth low-pass (the original rig's filter on x, theta and their finite-difference
// velocities), as two biquads from the bilinear transform with the cut-off pre-warped, so the
// gain at the cut-off is exactly 1/sqrt(2). Allocation-free; reset(v) starts at steady state v so
// switching the filter on does not produce a transient.
#include <array>

namespace pendulum::lli::hw {

class Butterworth4 {
 public:
  // Throws std::invalid_argument unless 0 < cutoff_hz < sample_hz / 2.
  Butterworth4(double cutoff_hz, double sample_hz);
  double filter(double x);
  void reset(double value);
  double cutoff_hz() const { return cutoff_; }

  // Direct-form coefficients of the whole filter, b[0..4] and a[0..4] with a[0] = 1 (for tests
  // against a reference design).
  std::array<double, 5> b() const;
  std::array<double, 5> a() const;

 private:
  struct Biquad {
    double b0, b1, b2, a1, a2;
    double z1 = 0.0, z2 = 0.0;  // transposed direct form II
    double step(double x) {
      const double y = b0 * x + z1;
      z1 = b1 * x - a1 * y + z2;
      z2 = b2 * x - a2 * y;
      return y;
    }
    void reset(double v) {  // steady state for constant input v (DC gain is 1)
      z1 = v - b0 * v;
      z2 = b2 * v - a2 * v;
    }
  };
  double cutoff_;
  std::array<Biquad, 2> sections_{};
};

}  // namespace pendulum::lli::hw
