#pragma once
// The daemon's logic without sockets: request handling (bytes in, bytes out), the controller
// lease, the watchdog, the soft track limit, lockstep stepping and the real-time tick. Time comes
// in as arguments (the injected clock), so every rule here is tested without sleeping; the
// ZeroMQ loop around it is server.hpp. Single-threaded: call everything from one thread.
#include <google/protobuf/arena.h>

#include <cstdint>
#include <memory>
#include <string>
#include <string_view>
#include <unordered_map>
#include <vector>

#include "pendulum/lli/backend.hpp"
#include "pendulum/lli/supervisor.hpp"
#include "pendulum/v1/lli.pb.h"

namespace pendulum::lli {

enum class Mode { lockstep, real_time };
const char* to_string(Mode m);

// What a client's key allows (CURVE, see server.hpp): observers may read everything but never
// take the lease, so a leaked observer key cannot move the cart.
enum class Access { control, observe };

struct DaemonConfig {
  Mode mode = Mode::lockstep;
  std::size_t max_request_bytes = 4096;   // larger requests get ERROR_CODE_OVERSIZED
  std::int64_t lease_timeout_ns = 5'000'000'000;
  std::uint32_t watchdog_ticks = 2;       // real time: 0 V after this many ticks without a command
  double soft_limit = 0.4;                // m: beyond |x| > soft_limit outward commands are zeroed
  std::size_t max_pending_replies = 16;   // real time: steps waiting for the next tick
  std::string telemetry_endpoint;         // reported in Info
  std::string build_version;
};

struct Flags {
  bool limit_reached = false, watchdog_fired = false, fault_latched = false;
  bool clipped_command = false, lease_held = false, resetting = false;
};

struct Observation {
  std::uint64_t sequence = 0;
  std::int64_t timestamp_ns = 0;
  sim::State state{};
  double applied_voltage = 0.0;
  Flags flags{};
};

struct DaemonStats {
  std::uint64_t requests = 0, errors = 0, malformed = 0, oversized = 0, unsupported_version = 0;
  std::uint64_t out_of_order = 0, ticks = 0, overruns = 0, watchdog_fired = 0;
  std::uint64_t leases_granted = 0, leases_lost = 0;
  std::int64_t max_tick_latency_ns = 0;
  std::uint64_t commands_superseded = 0;  // real time: a newer command arrived before any tick
  std::uint64_t permission_denied = 0;    // reset/step from an observe-only client
  std::uint64_t external_ignored = 0;     // legacy-port commands while another client held the lease
  // From the transport (server.hpp), see record_transport():
  std::uint64_t telemetry_dropped = 0, telemetry_restarts = 0, stale_requests = 0, connections = 0;
};

// What the transport enforces (reported in Info).
struct TransportLimits {
  std::size_t max_message_bytes = 0, max_subscription_bytes = 0, max_subscriptions = 0;
};
struct TransportStats {
  std::uint64_t telemetry_dropped = 0, telemetry_restarts = 0, stale_requests = 0, connections = 0;
};

// A reply that waited for a tick (real-time steps, multi-period resets): to `peer`.
struct DeferredReply {
  std::string peer;
  std::string bytes;
};

class Daemon {
 public:
  // Activates the backend (throws std::runtime_error if it refuses) and checks the config
  // against it (lockstep needs a lockstep-capable backend; soft limit inside the track limit).
  Daemon(const DaemonConfig& config, std::unique_ptr<Backend> backend);
  ~Daemon();  // shutdown()
  Daemon(const Daemon&) = delete;
  Daemon& operator=(const Daemon&) = delete;

  // One request from `peer` (the ROUTER routing id) received at `now_ns`. Returns true with the
  // serialized reply Envelope in `reply`, or false when the answer comes with a later tick
  // (see deferred_replies()). Never throws on bad input: every problem is an Error reply.
  bool handle(std::string_view peer, std::string_view request, std::int64_t now_ns,
              std::string& reply, Access access = Access::control);
  // The reply to a request the transport could not even frame (e.g. several frames).
  void reject_malformed(std::string_view why, std::string& reply);

  // Real time: one control period at `now_ns` covering `periods` periods (see TickScheduler).
  void tick(std::int64_t now_ns, std::uint32_t periods);
  // Replies made ready by the last tick() or handle(); the caller sends them, then clears.
  std::vector<DeferredReply>& deferred_replies() { return deferred_; }

  // The serialized Envelope{observation} produced since the last call, for the telemetry socket.
  bool take_telemetry(std::string& out);

  void peer_disconnected(std::string_view peer);
  void expire_lease(std::int64_t now_ns);  // ends an idle lease; handle()/tick() call it too
  void shutdown() noexcept;                // 0 V, backend deactivated; idempotent

  void record_scheduler(std::uint64_t overruns, std::int64_t max_latency_ns);
  void record_transport(const TransportStats& t);
  void set_limits(const TransportLimits& limits) { limits_ = limits; }
  // The service manager (systemd): READY=1 once the backend's start-up procedure (the rig's
  // homing) has ended, STATUS= whenever what the daemon does changes (homing, serving, fault, who
  // holds the lease), WATCHDOG=1 at most every watchdog_ns()/4 while the loop progresses: from
  // tick() in real time, from handle() and the idle loop's expire_lease() in lockstep. A stalled
  // loop sends nothing, so the service manager's watchdog catches it. Not owned; may be null.
  void set_supervisor(Supervisor* supervisor) { supervisor_ = supervisor; }
  bool ready() const { return ready_sent_; }
  const std::string& service_status() const { return status_text_; }
  bool resetting() const { return resetting_; }
  void set_telemetry_endpoint(std::string endpoint) { config_.telemetry_endpoint = std::move(endpoint); }

  const DaemonConfig& config() const { return config_; }
  const DaemonStats& stats() const { return stats_; }
  const Observation& last_observation() const { return last_; }
  Backend& backend() { return *backend_; }
  bool lease_held() const { return has_holder_; }
  const std::string& lease_holder() const { return holder_; }

 private:
  struct Peer {
    std::uint64_t last_request_id = 0;
    bool has_request_id = false;
    bool greeted = false;  // its first Hello was logged; later ones are not (a loop of Hellos)
    std::string name;
  };
  struct Pending {
    std::string peer;
    std::uint64_t request_id;
  };

  bool error_reply(std::uint64_t id, pendulum::v1::ErrorCode code, std::string_view message,
                   std::string& reply);
  bool status_error(std::uint64_t id, const Status& status, std::string& reply);
  bool on_hello(std::string_view peer, std::uint64_t id, const pendulum::v1::Hello& hello,
                std::int64_t now_ns, std::string& reply);
  bool on_reset(std::string_view peer, std::uint64_t id, const pendulum::v1::ResetRequest& r,
                std::int64_t now_ns, std::string& reply);
  bool on_step(std::string_view peer, std::uint64_t id, const pendulum::v1::StepRequest& s,
               std::string& reply);
  bool on_stats(std::uint64_t id, std::string& reply);
  bool lease_refusal(std::string_view peer, std::uint64_t id, std::string& reply);
  void end_lease(const char* why, bool lost);
  double limit_command(double voltage, Flags& flags) const;  // soft limit
  void note_fault();
  void serialize_observation(std::uint64_t id, std::string& out);
  void publish(const Observation& o);
  void answer_pending(std::vector<Pending>& pending);
  bool log_budget(std::int64_t now_ns);  // rate limit for per-client info lines
  void answer_pending_error(std::vector<Pending>& pending, pendulum::v1::ErrorCode code,
                            const std::string& message);
  void grant_lease(std::string_view peer);
  bool run_reset_now();  // lockstep: the backend's multi-period procedure, to its end in plant time
  void take_external_command(std::int64_t now_ns);
  void supervise(std::int64_t now_ns);
  void update_service_status();

  DaemonConfig config_;
  std::unique_ptr<Backend> backend_;
  BackendInfo info_;
  std::int64_t dt_ns_;
  DaemonStats stats_;
  TransportLimits limits_;
  std::int64_t log_tokens_ = 20, log_refill_ns_ = 0;
  std::uint64_t log_suppressed_ = 0;
  std::int64_t last_now_ns_ = 0;

  std::unordered_map<std::string, Peer> peers_;
  bool has_holder_ = false;
  std::string holder_;
  std::int64_t lease_last_ns_ = 0;

  // The newest command (real time) and the tick that first applies it, for the watchdog.
  bool command_valid_ = false;
  double command_voltage_ = 0.0;
  bool command_clipped_ = false;
  std::uint64_t command_sequence_ = 0;
  bool watchdog_active_ = false;

  bool resetting_ = false;  // a multi-period reset (or the backend's start-up homing) runs
  bool reset_finished_ = false;  // ... and reset_tick() said done: the next tick answers
  std::vector<Pending> pending_reset_, pending_steps_;
  std::vector<DeferredReply> deferred_;

  std::uint64_t sequence_ = 0;   // of the next tick / step
  std::int64_t sim_time_ns_ = 0; // lockstep time
  Sample last_sample_{};
  Observation last_{};
  bool fault_noted_ = false;
  bool shut_down_ = false;

  // Legacy-port commands (Backend::poll_external_command).
  std::uint64_t external_serial_ = 0;
  bool external_refusal_logged_ = false;

  // The service manager.
  Supervisor* supervisor_ = nullptr;
  bool ready_sent_ = false;
  std::int64_t last_ping_ns_ = 0;
  bool pinged_ = false;
  struct ServiceState {
    int activity = -1;  // 0 resetting, 1 fault, 2 serving
    const char* phase = nullptr;
    std::uint64_t lease_serial = 0;
    bool operator==(const ServiceState&) const = default;
  };
  ServiceState service_{};
  std::uint64_t lease_serial_ = 0;  // counts lease changes
  std::string status_text_;

  bool telemetry_ready_ = false;
  std::string telemetry_;
  // Requests are parsed into an arena with a preallocated block and replies reuse persistent
  // envelopes, so steady-state request handling does not touch the heap.
  std::unique_ptr<char[]> arena_block_;
  std::unique_ptr<google::protobuf::Arena> arena_;
  pendulum::v1::Envelope observation_env_, error_env_;
};

// The fuzzing entry point: one request from a fixed peer at a fixed time, reply bytes out.
std::string handle_request_bytes(Daemon& daemon, std::string_view request);
// The same for any peer, time and access (the fuzz harness drives several clients and ticks).
std::string handle_request_bytes(Daemon& daemon, std::string_view peer, std::string_view request,
                                 std::int64_t now_ns, Access access);


}  // namespace pendulum::lli
