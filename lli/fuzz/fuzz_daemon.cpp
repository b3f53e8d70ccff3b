// libFuzzer harness over the daemon's message handling: envelope decoding and every request
// handler, against the real twin backend, with several clients, observe-only keys, real-time
// ticks, disconnects and lease expiry interleaved (format: fuzz_input.hpp). A fresh Daemon per
// input keeps every finding reproducible from its input alone. Besides the sanitizers, the
// daemon's safety rules are checked after every operation; a violation aborts like a crash.
#include <spdlog/spdlog.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <memory>
#include <string>

#include "fuzz_input.hpp"
#include "pendulum/lli/daemon.hpp"
#include "pendulum/lli/twin.hpp"

namespace {

using namespace pendulum;
using namespace pendulum::lli;
namespace v1 = pendulum::v1;

[[noreturn]] void violated(const char* rule) {
  std::fprintf(stderr, "fuzz_daemon: safety rule violated: %s\n", rule);
  std::abort();
}
#define EXPECT(cond) \
  do {               \
    if (!(cond)) violated(#cond); \
  } while (0)

void check_reply(const std::string& bytes, double max_voltage) {
  v1::Envelope r;
  EXPECT(r.ParseFromString(bytes));  // every answer is one decodable Envelope...
  EXPECT(r.protocol_version() == v1::PROTOCOL_VERSION_1);
  EXPECT(r.has_observation() || r.has_info() || r.has_error() || r.has_released() ||
         r.has_stats());  // ...holding a reply body
  if (r.has_error()) EXPECT(r.error().code() != v1::ERROR_CODE_UNSPECIFIED);
  if (r.has_observation()) {
    const double v = r.observation().applied_voltage();
    EXPECT(std::isfinite(v) && std::fabs(v) <= max_voltage);
  }
}

void check_observation(const Daemon& d, double max_voltage) {
  const Observation& o = d.last_observation();
  EXPECT(std::isfinite(o.applied_voltage) && std::fabs(o.applied_voltage) <= max_voltage);
  if (o.flags.watchdog_fired || o.flags.fault_latched) EXPECT(o.applied_voltage == 0.0);
  if (!o.flags.lease_held) EXPECT(o.applied_voltage == 0.0);
}

}  // namespace

extern "C" int LLVMFuzzerInitialize(int*, char***) {
  spdlog::set_level(spdlog::level::off);  // the daemon logs leases; millions of them here
  return 0;
}

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size < 1) return 0;
  const std::uint8_t h = data[0];
  TwinConfig twin;
  twin.action_delay_s = (h & 2) ? 0.01 : 0.0;
  twin.action_noise_percent = (h & 16) ? 5.0 : 0.0;
  DaemonConfig config;
  config.mode = (h & 1) ? Mode::real_time : Mode::lockstep;
  config.watchdog_ticks = 1 + ((h >> 2) & 3);
  config.lease_timeout_ns = 500'000'000;
  config.max_pending_replies = 4;  // small, so that the overload path is reachable
  Daemon daemon(config, std::make_unique<TwinBackend>(twin));
  const double max_voltage = daemon.backend().info().max_voltage;
  const std::int64_t dt_ns = std::llround(daemon.backend().info().dt * 1e9);
  static const std::string peers[4] = {"client-a", "client-b", std::string("\0c", 2), "d"};

  std::int64_t now = 0;
  std::string reply;
  std::size_t i = 1;
  while (i < size) {
    const std::uint8_t code = data[i++];
    const std::string& peer = peers[code & 3];
    const Access access = (code & 4) ? Access::observe : Access::control;
    const unsigned operation = code >> 4;
    if (operation < fuzz::kTick) {
      std::size_t n = 0;
      if (i < size) n = data[i++];
      if (i < size) n |= std::size_t(data[i++]) << 8;
      n = std::min(n, size - i);
      const std::string_view request(reinterpret_cast<const char*>(data + i), n);
      i += n;
      const std::uint64_t granted = daemon.stats().leases_granted;
      if (daemon.handle(peer, request, now, reply, access)) check_reply(reply, max_voltage);
      // An observe-only key never takes the lease.
      if (access == Access::observe) EXPECT(daemon.stats().leases_granted == granted);
    } else if (operation < fuzz::kDisconnect) {
      const std::uint32_t periods = 1 + (i < size ? data[i++] % 4 : 0);
      now += periods * dt_ns;
      if (config.mode == Mode::real_time) {
        daemon.tick(now, periods);
        check_observation(daemon, max_voltage);
      }
    } else if (operation == fuzz::kDisconnect) {
      daemon.peer_disconnected(peer);
      if (daemon.lease_held()) EXPECT(daemon.lease_holder() != peer);
    } else if (operation == fuzz::kWait) {
      now += std::int64_t(i < size ? data[i++] : 0) * 10'000'000;
      daemon.expire_lease(now);
    } else {
      daemon.reject_malformed("several frames", reply);
      check_reply(reply, max_voltage);
      std::string telemetry;
      if (daemon.take_telemetry(telemetry)) check_reply(telemetry, max_voltage);
    }
    for (const auto& d : daemon.deferred_replies()) check_reply(d.bytes, max_voltage);
    daemon.deferred_replies().clear();
  }
  daemon.shutdown();
  return 0;
}
