#include "pendulum/lli/hw/quadrature.hpp"

#include <pthread.h>
#include <sched.h>

namespace pendulum::lli::hw {

Encoder::Encoder(EdgeSource& source) : source_(source), decoder_(source.levels()) {}

Encoder::~Encoder() { stop_thread(); }

void Encoder::drain() {
  for (;;) {
    const std::size_t n = source_.read_edges(buffer_);
    for (std::size_t i = 0; i < n; ++i) decoder_.on_edge(buffer_[i].line, buffer_[i].level);
    edges_ += n;
    if (n < buffer_.size()) break;
  }
  count_.store(decoder_.count(), std::memory_order_relaxed);
  edges_pub_.store(edges_, std::memory_order_relaxed);
  illegal_.store(decoder_.illegal(), std::memory_order_relaxed);
  redundant_.store(decoder_.redundant(), std::memory_order_release);
}

void Encoder::poll() {
  if (!running_.load(std::memory_order_relaxed)) drain();
}

EncoderReading Encoder::read() const {
  EncoderReading r;
  r.redundant = redundant_.load(std::memory_order_acquire);
  r.count = count_.load(std::memory_order_relaxed);
  r.edges = edges_pub_.load(std::memory_order_relaxed);
  r.illegal = illegal_.load(std::memory_order_relaxed);
  r.dropped = source_.dropped();
  return r;
}

void Encoder::start_thread(int fifo_priority) {
  if (running_.exchange(true)) return;
  thread_ = std::thread([this] {
    while (running_.load(std::memory_order_relaxed)) {
      source_.wait_edges(10'000'000);  // 10 ms: bounds how long stop_thread() waits
      drain();
    }
  });
  if (fifo_priority > 0) {
    sched_param sp{};
    sp.sched_priority = fifo_priority;
    thread_realtime_ = pthread_setschedparam(thread_.native_handle(), SCHED_FIFO, &sp) == 0;
  }
}

void Encoder::stop_thread() {
  if (!running_.exchange(false)) return;
  if (thread_.joinable()) thread_.join();
}

}  // namespace pendulum::lli::hw
