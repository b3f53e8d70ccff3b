#pragma once
// The ZeroMQ side of pendulum-lli: a ROUTER control socket and a PUB telemetry socket around a
// Daemon, in lockstep (serve requests as they come) or real time (tick on absolute deadlines and
// serve requests in between). Also the YAML settings of the whole daemon.
#include <zmq.hpp>

#include <atomic>
#include <string>
#include <vector>

#include "pendulum/lli/clock.hpp"
#include "pendulum/lli/config.hpp"
#include "pendulum/lli/daemon.hpp"
#include "pendulum/lli/security.hpp"

namespace pendulum::lli {

struct ServerConfig {
  std::string control_endpoint = "tcp://127.0.0.1:10010";   // loopback unless told otherwise
  std::string telemetry_endpoint = "tcp://127.0.0.1:10011";
  bool lockstep_telemetry = true;      // publish every lockstep observation too
  int heartbeat_ms = 1000;             // ZMTP heartbeats: a silent peer is dropped after 3x this
  std::size_t max_message_bytes = 1 << 20;  // hard cap: larger messages drop the connection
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

class Server {
 public:
  // Binds both sockets (throws std::runtime_error naming the endpoint if one cannot be bound,
  // or if plain TCP would listen off loopback without security.allow_insecure_network).
  Server(const ServerConfig& config, Daemon& daemon, Clock& clock, zmq::context_t& context);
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
  void log_stats(std::int64_t now_ns, bool force = false);
  void run_lockstep(const std::atomic<bool>& stop);
  void run_real_time(const std::atomic<bool>& stop);

  ServerConfig config_;
  Daemon& daemon_;
  Clock& clock_;
  zmq::socket_t zap_, control_, telemetry_, monitor_;  // zap_ first: bound before the others
  std::uint64_t zap_refused_ = 0;
  std::string control_endpoint_, telemetry_endpoint_;
  std::unordered_map<int, std::string> peer_of_fd_;
  std::unordered_map<std::string, bool> uses_delimiter_;  // REQ peers need the empty frame back
  std::vector<zmq::message_t> frames_;
  std::string reply_, telemetry_buffer_;
  std::int64_t last_stats_ns_ = 0;
  DaemonStats last_logged_{};
};

}  // namespace pendulum::lli
