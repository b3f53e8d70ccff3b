#include "pendulum/qlearn/agent.hpp"

#include <fmt/format.h>

#include <cmath>

namespace pendulum::qlearn {

void Agent::write_learning_row(const TrainHooks& h, double epsilon) {
  Progress& P = progress_;
  if (h.run && P.block_episodes > 0) {
    const double n = double(P.block_episodes);
    // One row per block: means over its episodes (exactly the episode itself when the block is 1).
    h.run->learning_row({P.episode, P.block_return / n, double(P.block_length) / n, P.steps, P.wall_s, epsilon});
  }
  P.block_return = 0.0;
  P.block_length = 0;
  P.block_episodes = 0;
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
