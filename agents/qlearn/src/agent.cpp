#include "pendulum/qlearn/agent.hpp"

#include <fmt/format.h>

#include <cmath>

namespace pendulum::qlearn {

std::uint64_t Agent::next_eval_after(std::uint64_t steps) const {
  const EvalSettings& e = config_.eval;
  std::uint64_t next = std::numeric_limits<std::uint64_t>::max();
  if (e.every_steps > 0) next = (steps / e.every_steps + 1) * e.every_steps;
  if (e.per_decade > 0) {
    const double p = double(e.per_decade);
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

void Agent::write_learning_row(const TrainHooks& h, double epsilon) {
  Progress& P = progress_;
  if (h.learning_csv && P.block_episodes > 0) {
    const double n = double(P.block_episodes);
    // One row per block: means over its episodes (exactly the episode itself when the block is 1).
    const auto row = fmt::format("{},{:.9g},{:.9g},{},{:.3f},{:.6g}\n", P.episode, P.block_return / n,
                                 double(P.block_length) / n, P.steps, P.wall_s, epsilon);
    std::fwrite(row.data(), 1, row.size(), h.learning_csv);
  }
  P.block_return = 0.0;
  P.block_length = 0;
  P.block_episodes = 0;
}

void Agent::write_inference_rows(std::FILE* f, std::uint64_t train_step, const EvalResult& r) {
  for (std::size_t i = 0; i < r.returns.size(); ++i) {
    const auto row = fmt::format("{},{},{},{},{}\n", train_step, i, r.theta0[i], r.returns[i], r.lengths[i]);
    std::fwrite(row.data(), 1, row.size(), f);
  }
}

std::string Agent::eval_line(double score, bool best) const {
  return fmt::format("eval at step {} (episode {}): score {:.4f}{}", progress_.steps,
                     progress_.episode, score, best ? " (best)" : "");
}

double Agent::moving_average() const {
  const std::size_t n = std::min<std::uint64_t>(recent_next_, recent_.size());
  if (n == 0) return std::nan("");
  double sum = 0.0;
  for (std::size_t i = 0; i < n; ++i) sum += recent_[i];
  return sum / double(n);
}

}  // namespace pendulum::qlearn
