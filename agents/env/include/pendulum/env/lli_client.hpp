#pragma once
// The C++ client of pendulum-lli (protocol pendulum.v1 over ZeroMQ, see proto/README.md), and
// RemotePlant: the daemon behind the sim::Plant interface, so that an agent switches between
// `--env local` and `--env tcp://host:port` with no other change.
//
// The replies are the protocol's own messages (v1::Info, v1::Observation, v1::Stats of
// proto/pendulum/v1/lli.proto; include "pendulum/v1/lli.pb.h", target pendulum::proto, to read
// them), so that a new field of the protocol needs no edit here. ZeroMQ and protobuf stay out of
// this header (forward declarations).
#include <cstdint>
#include <memory>
#include <optional>
#include <stdexcept>
#include <string>
#include <string_view>

#include "pendulum/sim/environment.hpp"

namespace pendulum::v1 {
class Info;
class Observation;
class State;
class Stats;
}  // namespace pendulum::v1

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

// What the messages mean to an agent, derived from them (no field list of their own):
sim::State to_state(const v1::State& s);
// Info.model as sim::Parameters, every docs/model.md parameter by its name; nothing when the
// backend is not simulated (the rig).
std::optional<sim::Parameters> model_of(const v1::Info& info);
std::string_view backend_name(const v1::Info& info);  // "twin" | "rig"
bool lockstep(const v1::Info& info);                   // false: real time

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

  v1::Info hello();
  // An Observation is the one in this client's reply buffer: valid until its next request (copy
  // it to keep it), so that a step copies nothing.
  const v1::Observation& reset_from_rest(std::optional<std::uint64_t> noise_seed = {});
  const v1::Observation& reset_to(const sim::State& start, std::optional<std::uint64_t> noise_seed = {});
  const v1::Observation& step(int action_index);  // 0 = -U, 1 = 0 V, 2 = +U
  const v1::Observation& step_voltage(double voltage);
  const v1::Observation& observe();
  void release();
  v1::Stats stats();  // the daemon's counters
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
  // The next published observation, or nullptr after `timeout_ms`; valid until the next call.
  const v1::Observation* next(int timeout_ms);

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
  ~RemotePlant() override;
  double dt() const override { return dt_; }
  double amplitude() const override { return amplitude_; }
  // A start at rest and centred is sent as from_rest (the only reset the rig accepts).
  sim::State reset(const sim::State& start) override;
  sim::PlantStep step(int action_index) override;
  const v1::Info& info() const { return *info_; }  // the daemon's answer to our Hello
  // The connection itself: client().observe() is the latest Observation with its flags.
  LliClient& client() { return client_; }

 private:
  LliClient client_;
  std::unique_ptr<const v1::Info> info_;
  double dt_, amplitude_;
  std::optional<std::uint64_t> pending_seed_;
};

}  // namespace pendulum::env
