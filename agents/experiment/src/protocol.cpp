#include "pendulum/experiment/protocol.hpp"

#include <fmt/format.h>
#include <fmt/ranges.h>

#include <algorithm>
#include <cmath>
#include <limits>

namespace pendulum::experiment {
namespace {

std::uint64_t read_count(base::ConfigSection& m, const std::string& key, std::uint64_t def, bool allow_zero) {
  // Read as double so that 1e9 works; refuse fractions.
  const double v = m.get<double>(key, double(def));
  if (!std::isfinite(v) || v < (allow_zero ? 0.0 : 1.0) || v != std::floor(v) || v > 9.0e18)
    m.fail(key, fmt::format("= {}: must be a whole number {}", v, allow_zero ? ">= 0" : ">= 1"));
  return std::uint64_t(v);
}

}  // namespace

double EvalProtocol::theta0(int i) const {
  constexpr double kDeg = 3.14159265358979323846 / 180.0;
  if (!explicit_theta0.empty()) return explicit_theta0[std::size_t(i)];
  if (episodes == 1) return theta0_first_deg * kDeg;
  const double step = (theta0_last_deg - theta0_first_deg) / double(episodes - 1);
  return (i == episodes - 1 ? theta0_last_deg : double(i) * step + theta0_first_deg) * kDeg;
}

std::vector<double> EvalProtocol::theta0_rad() const {
  std::vector<double> out;
  for (int i = 0; i < episodes; ++i) out.push_back(theta0(i));
  return out;
}

std::uint64_t EvalProtocol::next_after(std::uint64_t steps) const {
  std::uint64_t next = std::numeric_limits<std::uint64_t>::max();
  if (every_steps > 0) next = (steps / every_steps + 1) * every_steps;
  if (per_decade > 0) {
    const double p = double(per_decade);
    double k = std::floor(p * std::log10(double(std::max<std::uint64_t>(steps, 1)))) - 1.0;
    for (;; k += 1.0) {
      const double point = std::ceil(std::pow(10.0, k / p));
      if (point > double(steps)) {
        next = std::min(next, std::uint64_t(point));
        break;
      }
    }
  }
  return next;
}

EvalProtocol read_eval_protocol(base::ConfigSection e, EvalKeys keys) {
  EvalProtocol p;
  p.every_steps = read_count(e, "every_steps", p.every_steps, true);
  if (keys.per_decade) p.per_decade = read_count(e, "per_decade", p.per_decade, true);
  if (e.has("theta0_deg")) {
    const auto v = e.get<std::vector<double>>("theta0_deg", {});
    if (v.size() != 2 || !std::isfinite(v[0]) || !std::isfinite(v[1]))
      e.fail("theta0_deg", "must be [first, last] in degrees (the protocol's: [10, -10])");
    p.theta0_first_deg = v[0];
    p.theta0_last_deg = v[1];
  }
  const std::uint64_t n = read_count(e, "episodes", std::uint64_t(p.episodes), false);
  if (n > 100000) e.fail("episodes", fmt::format("= {}: at most 100000", n));
  p.episodes = int(n);
  if (keys.target) {
    p.target_score = e.get<double>("target_score", p.target_score);
    if (!std::isfinite(p.target_score)) e.fail("target_score", "must be a finite number");
    p.stop_at_target = e.get<bool>("stop_at_target", p.stop_at_target);
  }
  e.finish();
  return p;
}

int RestCheck::failed() const {
  return int(std::count_if(returns.begin(), returns.end(), [](double r) { return r < kSwingUpReturn; }));
}

std::string describe(const RestCheck& check) {
  constexpr const char* kStarts = "from rest (x = 0, +-1 cm; theta = 0, +-1 count; noise-free twin)";
  const std::string returns = fmt::format("{:.3f}", fmt::join(check.returns, " "));
  if (check.swings_up()) return fmt::format("{} the policy swings up: returns {}", kStarts, returns);
  return fmt::format("warning: {} the policy does not swing up from {} of {} starts (returns {}; below {}: no "
                     "swing-up held, the pendulum stayed near hanging or the cart left the track). The daemon's "
                     "twin resets to exact rest, the rig close to it: docs/robustness.md says what to do",
                     kStarts, check.failed(), check.returns.size(), returns, kSwingUpReturn);
}

}  // namespace pendulum::experiment
