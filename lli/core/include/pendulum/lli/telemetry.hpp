#pragma once
// The telemetry socket (XPUB) on its own thread. The control loop hands each serialized
// Observation to a fixed-size lock-free queue and never touches the socket: whatever subscribers
// send (subscriptions are processed by whichever thread uses the socket) costs this thread's time,
// never a tick. Bounded whatever a subscriber sends:
//   - a subscription longer than max_subscription_bytes closes that connection in libzmq's
//     decoder, before anything is allocated (ZMQ_MAXMSGSIZE);
//   - libzmq keeps every distinct topic in a trie; when more than max_subscriptions distinct
//     topics are subscribed, the socket is closed and bound again to the same endpoint (all
//     subscribers reconnect and resubscribe by themselves; counted in restarts()). The trie thus
//     never holds more than max_subscriptions x max_subscription_bytes bytes of topics;
//   - a full queue (the thread is behind) drops the observation and counts it (dropped()).
#include <zmq.hpp>

#include <array>
#include <atomic>
#include <cstdint>
#include <string>
#include <string_view>
#include <thread>

#include "pendulum/lli/security.hpp"

namespace pendulum::lli {

struct TelemetryLimits {
  // One frame from a subscriber (1 byte + topic). Also bounds the CURVE handshake's frames (its
  // INITIATE is about 300 bytes), so it cannot be much smaller.
  std::size_t max_subscription_bytes = 1024;
  std::size_t max_subscriptions = 1024;      // distinct topics over all subscribers
  int sndhwm = 100;  // observations queued per subscriber: a slow one loses samples, never blocks
};

class TelemetryPublisher {
 public:
  // Binds at once (throws std::runtime_error naming the endpoint), then publishes from its thread.
  TelemetryPublisher(zmq::context_t& context, const std::string& endpoint,
                     const SecuritySettings& security, const TelemetryLimits& limits = {});
  ~TelemetryPublisher();  // stops and joins the thread (within one poll interval)
  TelemetryPublisher(const TelemetryPublisher&) = delete;
  TelemetryPublisher& operator=(const TelemetryPublisher&) = delete;

  const std::string& endpoint() const { return endpoint_; }
  const TelemetryLimits& limits() const { return limits_; }
  // Real-time safe (no allocation, no lock, at most one non-blocking write(2)): false when the
  // queue is full or `bytes` does not fit a slot; counted in dropped().
  bool publish(std::string_view bytes) noexcept;

  std::uint64_t dropped() const { return dropped_.load(std::memory_order_relaxed); }
  std::uint64_t restarts() const { return restarts_.load(std::memory_order_relaxed); }
  std::uint64_t subscriptions() const { return topics_.load(std::memory_order_relaxed); }
  std::uint64_t published() const { return published_.load(std::memory_order_relaxed); }

  static constexpr std::size_t kSlots = 64;
  static constexpr std::size_t kSlotBytes = 248;

 private:
  struct Slot {
    std::uint32_t size;
    std::array<char, kSlotBytes> data;
  };
  void open_socket(const std::string& endpoint);
  void run();
  void drain_queue();
  bool drain_subscriptions();  // false: too many topics, restart the socket
  void restart();

  zmq::context_t& context_;
  SecuritySettings security_;
  TelemetryLimits limits_;
  zmq::socket_t socket_;
  std::string endpoint_;
  int wake_fd_ = -1;

  std::array<Slot, kSlots> slots_{};
  std::atomic<std::uint64_t> head_{0}, tail_{0};  // written by publish() / by the thread
  std::atomic<bool> sleeping_{false};
  std::atomic<bool> stop_{false};
  std::atomic<std::uint64_t> dropped_{0}, restarts_{0}, topics_{0}, published_{0};
  std::int64_t topic_count_ = 0;
  std::thread thread_;
};

}  // namespace pendulum::lli
