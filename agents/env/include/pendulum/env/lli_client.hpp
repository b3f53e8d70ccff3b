#pragma once
// The C++ client of pendulum-lli (protocol pendulum.v1 over ZeroMQ, see proto/README.md), and
// RemotePlant: the daemon behind the sim::Plant interface, so that an agent switches between
// `--env local` and `--env tcp://host:port` with no other change. ZeroMQ and protobuf stay out
// of this header; stats() answers the protocol's own Stats message (include
// "pendulum/v1/lli.pb.h", target pendulum::proto, to read it), so that no field list is copied.
#include <cstdint>
#include <memory>
#include <optional>
#include <stdexcept>
#include <string>

#include "pendulum/sim/environment.hpp"

namespace pendulum::v1 {
class Stats;
}

namespace pendulum::env {

// The daemon answered with pendulum.v1.Error, or did not answer in time (code_name "TIMEOUT").
class LliError : public std::runtime_error {
 public:
  LliError(int code, std::string code_name, const std::string& message)
      : std::runtime_error(code_name + ": " + message), code_(code), code_name_(std::move(code_name)) {}
  int code() const { return code_; }                           // pendulum.v1.ErrorCode, -1: timeout
  const std::string& code_name() const { return code_name_; }  // e.g. "ERROR_CODE_BUSY"

 private:
  int code_;
  std::string code_name_;
};

struct RemoteFlags {
  bool limit_reached = false, watchdog_fired = false, fault_latched = false;
  bool clipped_command = false, lease_held = false, resetting = false;
};

struct RemoteObservation {
  std::uint64_t sequence = 0;
  std::uint64_t timestamp_ns = 0;
  sim::State state{};
  double applied_voltage = 0.0;
  RemoteFlags flags{};
};

struct RemoteInfo {
  std::string backend;  // "twin" | "rig"
  bool lockstep = true; // false: real time
  std::uint32_t protocol_version = 0;
  std::string build_version;
  double dt = 0, amplitude = 0, max_voltage = 0, soft_limit = 0, track_limit = 0;
  bool arbitrary_reset = false;
  std::uint32_t watchdog_ticks = 0, lease_timeout_ms = 0;
  std::string telemetry_endpoint;
  std::optional<sim::Parameters> model;  // simulated backends
  double action_noise_percent = 0, action_delay_s = 0;
  bool lease_held_by_you = false, lease_held_by_other = false;
};

// CURVE (encryption + authentication) towards a daemon with `security.curve: true`: the daemon's
// public key and this client's key pair, Z85 (files from `pendulum-lli keygen NAME`: NAME.pub is
// "<key> NAME", NAME.key has "public = ..." and "secret = ..." lines). Empty: plain ZeroMQ.
struct CurveKeys {
  std::string server_public_key, public_key, secret_key;
  bool enabled() const { return !server_public_key.empty(); }
  static CurveKeys from_files(const std::string& server_pub_file, const std::string& client_key_file);
  // PENDULUM_LLI_SERVER_KEY (the daemon's .pub) and PENDULUM_LLI_CLIENT_KEY (our .key) when both
  // are set; neither: plain. So every agent and tool gains CURVE without a new option.
  static CurveKeys from_environment();
};

// One DEALER connection to the daemon's control socket. Not thread-safe (one per thread).
// A failed security handshake throws LliError code -2, "AUTH_FAILED" (refused key, or CURVE on
// one side only) instead of waiting for the timeout.
class LliClient {
 public:
  explicit LliClient(const std::string& endpoint, int timeout_ms = 5000,
                     std::string client_name = "pendulum-cpp-client",
                     CurveKeys curve = CurveKeys::from_environment());
  ~LliClient();  // releases a held lease (best effort, short timeout)
  LliClient(const LliClient&) = delete;
  LliClient& operator=(const LliClient&) = delete;

  RemoteInfo hello();
  RemoteObservation reset_from_rest(std::optional<std::uint64_t> noise_seed = {});
  RemoteObservation reset_to(const sim::State& start, std::optional<std::uint64_t> noise_seed = {});
  RemoteObservation step(int action_index);  // 0 = -U, 1 = 0 V, 2 = +U
  RemoteObservation step_voltage(double voltage);
  RemoteObservation observe();
  void release();
  v1::Stats stats();  // the daemon's counters (proto/pendulum/v1/lli.proto, message Stats)
  // A new connection (after a TIMEOUT, e.g. the daemon restarted): drops anything queued on the
  // old one and forgets the lease, which a restarted daemon does not have. Call reset next.
  void reconnect();
  bool holds_lease() const;
  // Sends arbitrary bytes as one frame and returns the reply frame (protocol tests).
  std::string request_raw(const std::string& bytes);
  const std::string& endpoint() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

// A SUB connection to the telemetry socket.
class LliObserver {
 public:
  explicit LliObserver(const std::string& telemetry_endpoint,
                       CurveKeys curve = CurveKeys::from_environment());
  ~LliObserver();
  // The next published observation, or nothing after `timeout_ms`.
  std::optional<RemoteObservation> next(int timeout_ms);

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

// The daemon as a plant. The first reset sends `noise_seed` so that the twin's action noise
// follows the same stream as an in-process TwinPlant seeded alike.
class RemotePlant final : public sim::Plant {
 public:
  RemotePlant(const std::string& endpoint, int timeout_ms, std::uint64_t noise_seed,
              std::string client_name = "pendulum-agent");
  double dt() const override { return info_.dt; }
  double amplitude() const override { return info_.amplitude; }
  // A start at rest and centred is sent as from_rest (the only reset the rig accepts).
  sim::State reset(const sim::State& start) override;
  sim::PlantStep step(int action_index) override;
  const RemoteInfo& info() const { return info_; }
  LliClient& client() { return client_; }
  const RemoteObservation& last() const { return last_; }

 private:
  LliClient client_;
  RemoteInfo info_;
  std::optional<std::uint64_t> pending_seed_;
  RemoteObservation last_{};
};

}  // namespace pendulum::env
