#pragma once
// The kernel queues GPIO edge events per line, so the two lines of an encoder arrive in separate
// batches; decoding them batch by batch would scramble the quadrature sequence. EdgeMerger holds
// each line's events and releases them in time-stamp order, but only up to a cut-off time: an
// event of line A newer than the cut may be followed by an older event of line B that the kernel
// has not queued yet. Fixed capacity, no allocation.
#include <array>
#include <cstddef>
#include <cstdint>
#include <span>

#include "pendulum/lli/hw/io.hpp"

namespace pendulum::lli::hw {

class EdgeMerger {
 public:
  static constexpr std::size_t kCapacity = 128;  // per line
  // False (and the event is not kept) when that line's queue is full.
  bool push(const EdgeEvent& e) {
    Queue& q = queues_[e.line & 1u];
    if (q.size == kCapacity) return false;
    q.ev[(q.head + q.size++) % kCapacity] = e;
    return true;
  }
  // Moves events with t_ns <= cut_ns into `out`, oldest first; returns how many.
  std::size_t pop_until(std::int64_t cut_ns, std::span<EdgeEvent> out) {
    std::size_t n = 0;
    while (n < out.size()) {
      int pick = -1;
      for (int i = 0; i < 2; ++i) {
        const Queue& q = queues_[i];
        if (q.size == 0 || q.ev[q.head].t_ns > cut_ns) continue;
        if (pick < 0 || q.ev[q.head].t_ns < queues_[pick].ev[queues_[pick].head].t_ns) pick = i;
      }
      if (pick < 0) break;
      Queue& q = queues_[pick];
      out[n++] = q.ev[q.head];
      q.head = (q.head + 1) % kCapacity;
      --q.size;
    }
    return n;
  }
  std::size_t pending() const { return queues_[0].size + queues_[1].size; }

 private:
  struct Queue {
    std::array<EdgeEvent, kCapacity> ev{};
    std::size_t head = 0, size = 0;
  };
  std::array<Queue, 2> queues_{};
};

}  // namespace pendulum::lli::hw
