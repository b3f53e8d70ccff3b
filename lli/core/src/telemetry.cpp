#include "pendulum/lli/telemetry.hpp"

#include <spdlog/spdlog.h>
#include <pthread.h>
#include <signal.h>
#include <sys/eventfd.h>
#include <unistd.h>

#include <chrono>
#include <cstring>
#include <stdexcept>
#include <vector>

namespace pendulum::lli {

namespace {
constexpr int kPollMs = 50;                    // the stop flag is looked at this often
constexpr int kSubscriptionsPerWake = 1000;    // then the queue gets its turn again
}  // namespace

TelemetryPublisher::TelemetryPublisher(zmq::context_t& context, const std::string& endpoint,
                                       const SecuritySettings& security,
                                       const TelemetryLimits& limits)
    : context_(context), security_(security), limits_(limits) {
  wake_fd_ = ::eventfd(0, EFD_NONBLOCK | EFD_CLOEXEC);
  if (wake_fd_ < 0) throw std::runtime_error("telemetry: eventfd failed");
  try {
    open_socket(endpoint);
  } catch (...) {
    ::close(wake_fd_);
    throw;
  }
  endpoint_ = socket_.get(zmq::sockopt::last_endpoint);
  // The socket moves to the thread here; from now on only run() touches it. The thread blocks
  // every signal (as libzmq's own threads do), so SIGINT/SIGTERM interrupt the loop's poll/sleep.
  sigset_t all, old;
  sigfillset(&all);
  pthread_sigmask(SIG_BLOCK, &all, &old);
  thread_ = std::thread([this] { run(); });
  pthread_sigmask(SIG_SETMASK, &old, nullptr);
}

TelemetryPublisher::~TelemetryPublisher() {
  stop_.store(true);
  const std::uint64_t one = 1;
  (void)!::write(wake_fd_, &one, sizeof one);
  if (thread_.joinable()) thread_.join();
  ::close(wake_fd_);
}

void TelemetryPublisher::open_socket(const std::string& endpoint) {
  zmq::socket_t s(context_, zmq::socket_type::xpub);
  s.set(zmq::sockopt::linger, 0);
  s.set(zmq::sockopt::sndhwm, limits_.sndhwm);
  s.set(zmq::sockopt::rcvhwm, 100);
  // A subscription frame is 1 byte + the topic; longer ones close the connection in the decoder.
  s.set(zmq::sockopt::maxmsgsize, std::int64_t(limits_.max_subscription_bytes));
  if (security_.curve) {
    s.set(zmq::sockopt::curve_server, 1);
    s.set(zmq::sockopt::curve_secretkey, security_.server_keys.secret_key);
    s.set(zmq::sockopt::zap_domain, "pendulum-lli");
  }
  try {
    s.bind(endpoint);
  } catch (const zmq::error_t& e) {
    throw std::runtime_error("cannot bind the telemetry socket to '" + endpoint + "': " + e.what());
  }
  socket_ = std::move(s);
  topic_count_ = 0;
  topics_.store(0, std::memory_order_relaxed);
}

bool TelemetryPublisher::publish(std::string_view bytes) noexcept {
  const std::uint64_t head = head_.load(std::memory_order_relaxed);
  if (bytes.size() > kSlotBytes || head - tail_.load(std::memory_order_acquire) >= kSlots) {
    dropped_.fetch_add(1, std::memory_order_relaxed);
    return false;
  }
  Slot& slot = slots_[head % kSlots];
  slot.size = std::uint32_t(bytes.size());
  std::memcpy(slot.data.data(), bytes.data(), bytes.size());
  head_.store(head + 1, std::memory_order_seq_cst);
  // Only a sleeping thread needs the wake-up (one syscall); see run() for the other half.
  if (sleeping_.exchange(false, std::memory_order_seq_cst)) {
    const std::uint64_t one = 1;
    (void)!::write(wake_fd_, &one, sizeof one);
  }
  return true;
}

void TelemetryPublisher::drain_queue() {
  std::uint64_t tail = tail_.load(std::memory_order_relaxed);
  const std::uint64_t head = head_.load(std::memory_order_acquire);
  for (; tail != head; ++tail) {
    const Slot& slot = slots_[tail % kSlots];
    // XPUB never blocks on a send: a subscriber at its high-water mark just misses this one.
    (void)socket_.send(zmq::const_buffer(slot.data.data(), slot.size), zmq::send_flags::dontwait);
    published_.fetch_add(1, std::memory_order_relaxed);
    tail_.store(tail + 1, std::memory_order_release);
  }
}

bool TelemetryPublisher::drain_subscriptions() {
  // XPUB hands us one notification per distinct topic added (1 + topic) or gone (0 + topic);
  // their balance is the number of topics in libzmq's trie.
  for (int n = 0; n < kSubscriptionsPerWake; ++n) {
    zmq::message_t m;
    if (!socket_.recv(m, zmq::recv_flags::dontwait)) break;
    if (m.size() == 0) continue;
    const auto kind = static_cast<const unsigned char*>(m.data())[0];
    if (kind == 1) ++topic_count_;
    else if (kind == 0 && topic_count_ > 0) --topic_count_;
  }
  topics_.store(std::uint64_t(topic_count_), std::memory_order_relaxed);
  return std::size_t(topic_count_) <= limits_.max_subscriptions;
}

void TelemetryPublisher::restart() {
  const std::uint64_t n = restarts_.fetch_add(1, std::memory_order_relaxed) + 1;
  if (n <= 10 || n % 100 == 0)
    spdlog::warn("telemetry: more than {} distinct subscriptions; restarting the telemetry socket "
                 "on {} (subscribers reconnect by themselves; {} restarts so far)",
                 limits_.max_subscriptions, endpoint_, n);
  socket_.close();
  // The port is released by libzmq's I/O thread shortly after close(): retry for a while.
  for (int attempt = 0; attempt < 200 && !stop_.load(); ++attempt) {
    try {
      open_socket(endpoint_);
      return;
    } catch (const std::exception& e) {
      if (attempt == 199) spdlog::error("telemetry: {}; telemetry is off", e.what());
      std::this_thread::sleep_for(std::chrono::milliseconds(10));
    }
  }
}

void TelemetryPublisher::run() {
  std::uint64_t ignored;
  while (!stop_.load(std::memory_order_relaxed)) {
    drain_queue();
    if (!socket_) {
      std::this_thread::sleep_for(std::chrono::milliseconds(kPollMs));
      continue;
    }
    // Dekker with publish(): announce sleep, then look again, so a publish in between is seen
    // either here or by its write to wake_fd_.
    sleeping_.store(true, std::memory_order_seq_cst);
    if (head_.load(std::memory_order_seq_cst) != tail_.load(std::memory_order_relaxed)) {
      sleeping_.store(false, std::memory_order_relaxed);
      continue;
    }
    std::array<zmq::pollitem_t, 2> items{{{socket_.handle(), 0, ZMQ_POLLIN, 0},
                                          {nullptr, wake_fd_, ZMQ_POLLIN, 0}}};
    try {
      zmq::poll(items.data(), items.size(), std::chrono::milliseconds(kPollMs));
    } catch (const zmq::error_t& e) {
      if (e.num() != EINTR) spdlog::error("telemetry: poll failed: {}", e.what());
    }
    sleeping_.store(false, std::memory_order_relaxed);
    if (items[1].revents & ZMQ_POLLIN) (void)!::read(wake_fd_, &ignored, sizeof ignored);
    if ((items[0].revents & ZMQ_POLLIN) && !drain_subscriptions()) restart();
  }
}

}  // namespace pendulum::lli
