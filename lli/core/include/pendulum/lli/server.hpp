#pragma once
// The ZeroMQ side of pendulum-lli: a ROUTER control socket and a PUB telemetry socket around a
// Daemon, in lockstep (serve requests as they come) or real time (tick on absolute deadlines and
// serve requests in between). Also the YAML settings of the whole daemon.
#include <zmq.hpp>

#include <atomic>
#include <deque>
#include <memory>
#include <string>
#include <string_view>
#include <unordered_map>
#include <unordered_set>
#include <vector>

#include "pendulum/base/clock.hpp"
#include "pendulum/lli/config.hpp"
#include "pendulum/lli/daemon.hpp"
#include "pendulum/lli/security.hpp"
#include "pendulum/lli/telemetry.hpp"

namespace pendulum::lli {

struct ServerConfig {
  std::string control_endpoint = "tcp://127.0.0.1:10010";   // loopback unless told otherwise
  std::string telemetry_endpoint = "tcp://127.0.0.1:10011";
  bool lockstep_telemetry = true;      // publish every lockstep observation too
  int heartbeat_ms = 1000;             // ZMTP heartbeats: a silent peer is dropped after 3x this
  // Hard cap on a control frame (ZMQ_MAXMSGSIZE): libzmq closes a connection that announces a
  // larger one before reading it, so no reply is possible. Set from max_request_bytes (+ 64 KiB):
  // requests between the two get ERROR_CODE_OVERSIZED.
  std::size_t max_message_bytes = 4096 + 65536;
  int control_rcvhwm = 32;             // frames queued per connection (bounds memory per client)
  TelemetryLimits telemetry;
  double stats_interval_s = 10.0;      // periodic statistics in the log (0: off)
  std::string ready_file;              // written once bound: the actual endpoints
  SecuritySettings security;           // CURVE on both sockets, ZAP allow-lists, bind rule
};

struct RealTimeSettings {
  int priority = 0;          // SCHED_FIFO priority of the daemon (0: normal scheduling)
  bool lock_memory = false;  // mlockall, so that page faults do not delay ticks
};

struct Settings {
  std::string config_file;
  std::string backend = "twin";  // twin | rig
  YAML::Node backend_section;    // the section named after the backend, read by its factory
  DaemonConfig daemon;
  ServerConfig server;
  RealTimeSettings realtime;
  std::string log_level = "info";
};

// Reads the daemon's YAML (after load_config_file's overrides); unknown keys are refused.
Settings read_settings(const YAML::Node& root, const std::string& file);

// Which control connection (file descriptor, in accept order) each routing id arrives on, so a
// disconnect ends exactly the lease of the connection that closed, never a newcomer's that got
// the same descriptor. The monitor reports ACCEPTED/DISCONNECTED per descriptor, in order, but
// asynchronously to the data: a newcomer's first request may be read before the old
// connection's DISCONNECTED. libzmq emits ACCEPTED before the connection can deliver anything
// (one I/O thread), so the server drains the monitor before binding an unknown routing id, and
// then knows which connection is the live one on that descriptor. Requests still queued from a
// connection that has closed are "stale": they must not take the lease for a dead client.
// ROUTER-assigned routing ids (0x00 + a 32-bit counter, big endian) grow with every connection,
// which tells a stale request from a newcomer's on the same descriptor.
class ConnectionTable {
 public:
  void accepted(int fd, std::vector<std::string>& closed);
  void disconnected(int fd, std::vector<std::string>& closed);
  bool bound(int fd, std::string_view peer) const;
  // After the monitor was drained: binds `peer` to the open connection on `fd`. False: stale
  // (its connection has closed). Older routing ids it replaces on that connection go to `closed`.
  bool bind(int fd, std::string_view peer, std::vector<std::string>& closed);
  std::size_t open_connections() const { return by_fd_.size(); }
  static bool router_assigned(std::string_view peer) { return peer.size() == 5 && peer[0] == 0; }

 private:
  struct Connection {
    std::uint64_t generation = 0;
    std::vector<std::string> peers;
  };
  void forget(const std::string& peer);  // remembered as closed (bounded)

  std::unordered_map<int, Connection> by_fd_;
  std::unordered_map<std::string, std::pair<int, std::uint64_t>> by_peer_;
  std::unordered_set<std::string> closed_;
  std::deque<std::string> closed_order_;
  std::uint64_t next_generation_ = 1;
};

class Server {
 public:
  // Binds both sockets (throws std::runtime_error naming the endpoint if one cannot be bound,
  // or if plain TCP would listen off loopback without security.allow_insecure_network).
  Server(const ServerConfig& config, Daemon& daemon, base::Clock& clock, zmq::context_t& context);
  ~Server();
  const std::string& control_endpoint() const { return control_endpoint_; }
  const std::string& telemetry_endpoint() const { return telemetry_endpoint_; }
  // Serves until `stop` becomes true (checked at least every 100 ms and every tick).
  void run(const std::atomic<bool>& stop);

 private:
  void serve_ready(int max_messages, std::int64_t now_ns);
  void serve_zap();  // ZeroMQ's authentication requests (CURVE handshakes)
  void drain_monitor();
  void send_reply(const zmq::message_t& id, bool delimiter, const std::string& bytes);
  void send_deferred();
  void publish_telemetry();
  void close_peers(std::vector<std::string>& peers);
  bool admit(int fd, const std::string& peer);  // false: a stale request, ignore it
  void record_transport();
  void log_stats(std::int64_t now_ns, bool force = false);
  void run_lockstep(const std::atomic<bool>& stop);
  void run_real_time(const std::atomic<bool>& stop);

  ServerConfig config_;
  Daemon& daemon_;
  base::Clock& clock_;
  zmq::socket_t zap_, control_, monitor_;  // zap_ first: bound before the others
  std::unique_ptr<TelemetryPublisher> telemetry_;
  std::uint64_t zap_refused_ = 0, zap_accepted_ = 0, stale_requests_ = 0;
  std::string control_endpoint_, telemetry_endpoint_;
  ConnectionTable connections_;
  std::vector<std::string> closed_peers_;
  std::unordered_map<std::string, bool> uses_delimiter_;  // REQ peers need the empty frame back
  std::vector<zmq::message_t> frames_;
  std::string reply_, telemetry_buffer_;
  std::int64_t last_stats_ns_ = 0;
  DaemonStats last_logged_{};
};

}  // namespace pendulum::lli
