#include "pendulum/lli/server.hpp"

#include <spdlog/spdlog.h>
#include <unistd.h>

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>

#include "pendulum/lli/tick_scheduler.hpp"

namespace pendulum::lli {

// ---- settings ----

namespace {

// A bind address ZeroMQ understands, or a ConfigError saying what is wrong with it. "localhost"
// becomes 127.0.0.1: ZeroMQ binds interface names and addresses, and has no interface "localhost".
void check_endpoint(ConfigSection& section, std::string& endpoint) {
  const auto malformed = [&](const std::string& why) {
    section.fail("endpoint", "= '" + endpoint + "' is not an endpoint (" + why +
                                 "): expected tcp://ADDRESS:PORT (e.g. tcp://127.0.0.1:10010, port * for "
                                 "any free one), ipc://PATH or inproc://NAME");
  };
  if (endpoint.rfind("ipc://", 0) == 0 || endpoint.rfind("inproc://", 0) == 0) {
    if (endpoint.size() == endpoint.find("://") + 3) malformed("nothing after '://'");
    return;
  }
  if (endpoint.rfind("tcp://", 0) != 0) malformed("no tcp://, ipc:// or inproc:// in front");
  const auto colon = endpoint.rfind(':');
  if (colon <= 5) malformed("no :PORT");
  const std::string host = endpoint.substr(6, colon - 6), port = endpoint.substr(colon + 1);
  if (host.empty()) malformed("no address before :PORT");
  if (port != "*" && (port.empty() || port.size() > 5 || port.find_first_not_of("0123456789") != std::string::npos ||
                      std::stoi(port) < 1 || std::stoi(port) > 65535))
    malformed("the port must be 1 .. 65535 or *");
  if (host == "localhost") endpoint = "tcp://127.0.0.1:" + port;
}

}  // namespace

Settings read_settings(const YAML::Node& root, const std::string& file) {
  Settings s;
  s.config_file = file;
  ConfigSection top(root, file);
  s.backend = top.get<std::string>("backend", s.backend);
  if (s.backend != "twin" && s.backend != "rig") top.fail("backend", "must be 'twin' or 'rig'");
  // Both backend sections may live in one file; only the chosen one is read (by its factory).
  YAML::Node twin = top.raw("twin"), rig = top.raw("rig");
  s.backend_section = s.backend == "twin" ? twin : rig;
  if (!s.backend_section.IsDefined()) s.backend_section = YAML::Node(YAML::NodeType::Map);

  const auto mode = top.get<std::string>("mode", "lockstep");
  if (mode == "lockstep") s.daemon.mode = Mode::lockstep;
  else if (mode == "real_time") s.daemon.mode = Mode::real_time;
  else top.fail("mode", "must be 'lockstep' or 'real_time'");

  ConfigSection control = top.child("control");
  s.server.control_endpoint = control.get<std::string>("endpoint", s.server.control_endpoint);
  check_endpoint(control, s.server.control_endpoint);
  s.daemon.max_request_bytes =
      control.get<std::size_t>("max_request_bytes", s.daemon.max_request_bytes);
  if (s.daemon.max_request_bytes < 64 || s.daemon.max_request_bytes > (1u << 20))
    control.fail("max_request_bytes", "must be in 64 .. 1048576");
  s.server.max_message_bytes = s.daemon.max_request_bytes + 65536;
  s.server.heartbeat_ms = control.get<int>("heartbeat_ms", s.server.heartbeat_ms);
  if (s.server.heartbeat_ms < 0) control.fail("heartbeat_ms", "must be >= 0 (0: off)");
  control.finish();

  ConfigSection telemetry = top.child("telemetry");
  s.server.telemetry_endpoint =
      telemetry.get<std::string>("endpoint", s.server.telemetry_endpoint);
  check_endpoint(telemetry, s.server.telemetry_endpoint);
  s.server.lockstep_telemetry = telemetry.get<bool>("lockstep", s.server.lockstep_telemetry);
  telemetry.finish();

  ConfigSection lease = top.child("lease");
  const auto lease_ms = lease.get<std::int64_t>("timeout_ms", s.daemon.lease_timeout_ns / 1'000'000);
  if (lease_ms < 1 || lease_ms > 3'600'000) lease.fail("timeout_ms", "must be in 1 .. 3600000");
  s.daemon.lease_timeout_ns = lease_ms * 1'000'000;
  lease.finish();

  ConfigSection watchdog = top.child("watchdog");
  const auto ticks = watchdog.get<int>("ticks", int(s.daemon.watchdog_ticks));
  if (ticks < 1 || ticks > 1000) watchdog.fail("ticks", "must be in 1 .. 1000");
  s.daemon.watchdog_ticks = std::uint32_t(ticks);
  s.daemon.max_pending_replies =
      watchdog.get<std::size_t>("max_pending_steps", s.daemon.max_pending_replies);
  watchdog.finish();

  s.daemon.soft_limit = top.get<double>("soft_limit_m", s.daemon.soft_limit);
  if (!(s.daemon.soft_limit > 0.0) || !std::isfinite(s.daemon.soft_limit))
    top.fail("soft_limit_m", "must be finite and > 0");

  ConfigSection log = top.child("log");
  s.log_level = log.get<std::string>("level", s.log_level);
  if (spdlog::level::from_str(s.log_level) == spdlog::level::off && s.log_level != "off")
    log.fail("level", "must be one of trace, debug, info, warn, error, critical, off");
  s.server.stats_interval_s = log.get<double>("stats_interval_s", s.server.stats_interval_s);
  if (!(s.server.stats_interval_s >= 0.0)) log.fail("stats_interval_s", "must be >= 0");
  log.finish();

  ConfigSection sec = top.child("security");
  SecuritySettings& security = s.server.security;
  security.curve = sec.get<bool>("curve", false);
  security.allow_insecure_network = sec.get<bool>("allow_insecure_network", false);
  // Key files are found next to the configuration file unless given absolute.
  const auto beside = [&](const std::string& key) -> std::string {
    const auto f = sec.get<std::string>(key, "");
    if (f.empty()) return f;
    const std::filesystem::path p(f);
    return p.is_absolute() ? f : (std::filesystem::path(file).parent_path() / p).string();
  };
  security.server_key_file = beside("server_key_file");
  security.controller_keys_file = beside("controller_keys_file");
  security.observer_keys_file = beside("observer_keys_file");
  if (security.curve) {
    if (security.server_key_file.empty()) sec.fail("server_key_file", "is required when curve is true");
    if (security.controller_keys_file.empty())
      sec.fail("controller_keys_file", "is required when curve is true");
    security.server_keys = read_key_pair_file(security.server_key_file);
    read_allowed_keys(security.controller_keys_file, Access::control, security.allowed);
    if (!security.observer_keys_file.empty())
      read_allowed_keys(security.observer_keys_file, Access::observe, security.allowed);
    if (!zmq_has("curve")) sec.fail("curve", "is true but this libzmq has no CURVE support");
  } else {
    for (const char* k : {"server_key_file", "controller_keys_file", "observer_keys_file"})
      if (sec.has(k)) sec.fail(k, "is set but curve is false (set security.curve: true)");
    if (!security.allow_insecure_network) {
      if (!is_local_endpoint(s.server.control_endpoint))
        control.fail("endpoint", "'" + s.server.control_endpoint +
                                     "' is not loopback and security.curve is false: anyone on "
                                     "the network could drive the motor. Set security.curve: true "
                                     "(see pendulum-lli keygen) or security.allow_insecure_network: true");
      if (!is_local_endpoint(s.server.telemetry_endpoint))
        telemetry.fail("endpoint", "'" + s.server.telemetry_endpoint +
                                       "' is not loopback and security.curve is false. Set "
                                       "security.curve: true or security.allow_insecure_network: true");
    }
  }
  sec.finish();

  ConfigSection rt = top.child("realtime");
  s.realtime.priority = rt.get<int>("priority", s.realtime.priority);
  if (s.realtime.priority < 0 || s.realtime.priority > 99) rt.fail("priority", "must be in 0 .. 99");
  s.realtime.lock_memory = rt.get<bool>("lock_memory", s.realtime.lock_memory);
  rt.finish();

  top.finish();
  return s;
}

// ---- server ----

namespace {

constexpr int kMaxMessagesPerWake = 256;

std::int64_t ms_to_ns(std::int64_t ms) { return ms * 1'000'000; }

void write_ready_file(const std::string& path, const std::string& control,
                      const std::string& telemetry) {
  const std::string tmp = path + ".tmp";
  {
    std::ofstream out(tmp);
    out << "control_endpoint=" << control << "\ntelemetry_endpoint=" << telemetry
        << "\npid=" << ::getpid() << "\n";
    if (!out) throw std::runtime_error(tmp + ": cannot write the ready file");
  }
  if (std::rename(tmp.c_str(), path.c_str()) != 0)
    throw std::runtime_error(path + ": cannot write the ready file");
}

void bind_or_explain(zmq::socket_t& s, const std::string& endpoint, const char* what) {
  try {
    s.bind(endpoint);
  } catch (const zmq::error_t& e) {
    throw std::runtime_error(std::string("cannot bind the ") + what + " socket to '" + endpoint +
                             "': " + e.what());
  }
}

}  // namespace

Server::Server(const ServerConfig& config, Daemon& daemon, base::Clock& clock, zmq::context_t& context)
    : config_(config), daemon_(daemon), clock_(clock), zap_(context, zmq::socket_type::rep),
      control_(context, zmq::socket_type::router), monitor_(context, zmq::socket_type::pair) {
  const SecuritySettings& sec = config_.security;
  if (sec.curve) {
    // libzmq lets every CURVE client in when no ZAP handler is bound: bind it before anything.
    zap_.set(zmq::sockopt::linger, 0);
    bind_or_explain(zap_, "inproc://zeromq.zap.01", "ZAP (authentication)");
    control_.set(zmq::sockopt::curve_server, 1);
    control_.set(zmq::sockopt::curve_secretkey, sec.server_keys.secret_key);
    control_.set(zmq::sockopt::zap_domain, "pendulum-lli");
    std::size_t observers = 0;
    for (const auto& kv : sec.allowed) observers += kv.second.access == Access::observe;
    spdlog::info("CURVE on: server key {}, {} controller and {} observe-only client keys",
                 sec.server_keys.public_key, sec.allowed.size() - observers, observers);
  } else {
    for (const auto* ep : {&config_.control_endpoint, &config_.telemetry_endpoint}) {
      if (is_local_endpoint(*ep)) continue;
      if (!sec.allow_insecure_network)
        throw std::runtime_error("refusing to serve plain TCP on the non-loopback endpoint '" + *ep +
                                 "' (set security.curve: true, or allow_insecure_network: true)");
      spdlog::warn("INSECURE: plain TCP on {} without authentication or encryption: anyone who "
                   "reaches this address can drive the motor (security.allow_insecure_network)",
                   *ep);
    }
  }
  control_.set(zmq::sockopt::linger, 0);
  control_.set(zmq::sockopt::maxmsgsize, std::int64_t(config_.max_message_bytes));
  control_.set(zmq::sockopt::sndhwm, 1000);
  control_.set(zmq::sockopt::rcvhwm, config_.control_rcvhwm);
  if (config_.heartbeat_ms > 0) {
    control_.set(zmq::sockopt::heartbeat_ivl, config_.heartbeat_ms);
    control_.set(zmq::sockopt::heartbeat_timeout, 3 * config_.heartbeat_ms);
  }

  // Disconnects end the lease: watch the control socket's connections.
  const std::string monitor_address =
      "inproc://pendulum-lli-monitor-" + std::to_string(reinterpret_cast<std::uintptr_t>(this));
  if (zmq_socket_monitor(control_.handle(), monitor_address.c_str(),
                         ZMQ_EVENT_ACCEPTED | ZMQ_EVENT_DISCONNECTED) != 0)
    throw std::runtime_error("cannot monitor the control socket");
  monitor_.connect(monitor_address);

  bind_or_explain(control_, config_.control_endpoint, "control");
  telemetry_ = std::make_unique<TelemetryPublisher>(context, config_.telemetry_endpoint,
                                                    config_.security, config_.telemetry);
  control_endpoint_ = control_.get(zmq::sockopt::last_endpoint);
  telemetry_endpoint_ = telemetry_->endpoint();
  daemon_.set_telemetry_endpoint(telemetry_endpoint_);
  daemon_.set_limits(TransportLimits{config_.max_message_bytes,
                                     config_.telemetry.max_subscription_bytes,
                                     config_.telemetry.max_subscriptions});
  if (!config_.ready_file.empty())
    write_ready_file(config_.ready_file, control_endpoint_, telemetry_endpoint_);
  frames_.reserve(8);
  reply_.reserve(512);
  telemetry_buffer_.reserve(256);
  closed_peers_.reserve(16);
}

Server::~Server() {
  zmq_socket_monitor(control_.handle(), nullptr, 0);
}

// ---- connections ----

void ConnectionTable::forget(const std::string& peer) {
  by_peer_.erase(peer);
  if (!router_assigned(peer)) return;  // a client-chosen id may come back on a new connection
  if (closed_.insert(peer).second) closed_order_.push_back(peer);
  if (closed_order_.size() > 4096) {
    closed_.erase(closed_order_.front());
    closed_order_.pop_front();
  }
}

void ConnectionTable::accepted(int fd, std::vector<std::string>& closed) {
  if (by_fd_.count(fd)) disconnected(fd, closed);  // a DISCONNECTED we never saw
  by_fd_[fd].generation = next_generation_++;
}

void ConnectionTable::disconnected(int fd, std::vector<std::string>& closed) {
  const auto it = by_fd_.find(fd);
  if (it == by_fd_.end()) return;
  for (auto& p : it->second.peers) {
    forget(p);
    closed.push_back(std::move(p));
  }
  by_fd_.erase(it);
}

bool ConnectionTable::bound(int fd, std::string_view peer) const {
  const auto it = by_peer_.find(std::string(peer));
  if (it == by_peer_.end() || it->second.first != fd) return false;
  const auto c = by_fd_.find(fd);
  return c != by_fd_.end() && c->second.generation == it->second.second;
}

bool ConnectionTable::bind(int fd, std::string_view peer_view, std::vector<std::string>& closed) {
  const std::string peer(peer_view);
  const bool assigned = router_assigned(peer);
  if (assigned && closed_.count(peer)) return false;
  const auto c = by_fd_.find(fd);
  if (c == by_fd_.end()) return false;  // that connection has closed
  Connection& conn = c->second;
  if (assigned) {
    for (const auto& p : conn.peers)
      if (router_assigned(p) && peer < p) {  // an older connection's request, read late
        forget(peer);
        return false;
      }
    // A newer routing id on this descriptor: the older ones were stale binds of a closed
    // connection; they end now.
    for (auto it = conn.peers.begin(); it != conn.peers.end();) {
      if (router_assigned(*it)) {
        forget(*it);
        closed.push_back(std::move(*it));
        it = conn.peers.erase(it);
      } else {
        ++it;
      }
    }
  }
  // A client-chosen id seen before on another (now closed or stale) connection moves here.
  const auto old = by_peer_.find(peer);
  if (old != by_peer_.end()) {
    const auto oc = by_fd_.find(old->second.first);
    if (oc != by_fd_.end()) {
      auto& ps = oc->second.peers;
      ps.erase(std::remove(ps.begin(), ps.end(), peer), ps.end());
    }
  }
  if (conn.peers.size() >= 8) {  // bounded; cannot happen with one routing id per connection
    forget(conn.peers.front());
    closed.push_back(conn.peers.front());
    conn.peers.erase(conn.peers.begin());
  }
  conn.peers.push_back(peer);
  by_peer_[peer] = {fd, conn.generation};
  return true;
}

void Server::close_peers(std::vector<std::string>& peers) {
  for (const auto& p : peers) {
    uses_delimiter_.erase(p);
    daemon_.peer_disconnected(p);
  }
  peers.clear();
}

bool Server::admit(int fd, const std::string& peer) {
  if (fd < 0 || connections_.bound(fd, peer)) return true;  // inproc has no descriptor
  drain_monitor();  // this connection's ACCEPTED, and any older one's DISCONNECTED, are in it
  const bool live = connections_.bind(fd, peer, closed_peers_);
  close_peers(closed_peers_);
  if (!live && (++stale_requests_ <= 10 || stale_requests_ % 1000 == 0))
    spdlog::debug("ignored a request read after its connection (fd {}) had closed ({} so far)", fd,
                  stale_requests_);
  return live;
}

void Server::record_transport() {
  daemon_.record_transport(TransportStats{telemetry_->dropped(), telemetry_->restarts(),
                                          stale_requests_, connections_.open_connections()});
}

void Server::drain_monitor() {
  for (;;) {
    zmq::message_t event, address;
    if (!monitor_.recv(event, zmq::recv_flags::dontwait)) return;
    if (event.more()) (void)monitor_.recv(address, zmq::recv_flags::dontwait);
    if (event.size() < 6) continue;
    std::uint16_t id;
    std::int32_t fd;
    std::memcpy(&id, event.data(), 2);
    std::memcpy(&fd, static_cast<const char*>(event.data()) + 2, 4);
    if (id == ZMQ_EVENT_ACCEPTED) {
      connections_.accepted(fd, closed_peers_);
    } else if (id == ZMQ_EVENT_DISCONNECTED) {
      connections_.disconnected(fd, closed_peers_);
    }
    close_peers(closed_peers_);
  }
}

void Server::serve_zap() {
  // ZAP 1.0 (ZeroMQ RFC 27): version, request id, domain, address, identity, mechanism,
  // credentials -> version, request id, status code, status text, user id, metadata.
  for (;;) {
    std::vector<zmq::message_t> request;
    zmq::message_t part;
    if (!zap_.recv(part, zmq::recv_flags::dontwait)) return;
    request.push_back(std::move(part));
    while (request.back().more()) {
      request.emplace_back();
      if (!zap_.recv(request.back(), zmq::recv_flags::dontwait)) break;
    }
    std::string status = "400", text = "unknown key", user;
    std::string address = request.size() > 3 ? request[3].to_string() : "?";
    if (request.size() >= 7 && request[0].to_string_view() == "1.0" &&
        request[5].to_string_view() == "CURVE" && request[6].size() == 32) {
      char z85[41];
      zmq_z85_encode(z85, static_cast<const std::uint8_t*>(request[6].data()), 32);
      const auto it = config_.security.allowed.find(z85);
      if (it != config_.security.allowed.end()) {
        status = "200";
        text = "OK";
        const bool control = it->second.access == Access::control;
        user = std::string(control ? "control:" : "observe:") + it->second.name;
        // An allowed key may reconnect in a loop: the log stays readable.
        if (++zap_accepted_ <= 20 || zap_accepted_ % 1000 == 0)
          spdlog::info("CURVE client '{}' ({}) authenticated from {} ({} handshakes so far)",
                       it->second.name, control ? "controller" : "observe-only", address,
                       zap_accepted_);
      } else if (++zap_refused_ <= 20 || zap_refused_ % 1000 == 0) {
        spdlog::warn("refused CURVE key {} from {} (not in the allowed keys; {} refused so far)", z85,
                     address, zap_refused_);
      }
    } else {
      text = "CURVE required";
    }
    const std::string id = request.size() > 1 ? request[1].to_string() : "";
    std::array<std::string, 6> reply{"1.0", id, status, text, user, ""};
    for (std::size_t i = 0; i < reply.size(); ++i)
      (void)zap_.send(zmq::buffer(reply[i]),
                      i + 1 < reply.size() ? zmq::send_flags::sndmore : zmq::send_flags::none);
  }
}

void Server::send_reply(const zmq::message_t& id, bool delimiter, const std::string& bytes) {
  // Unknown or vanished peers are dropped by the ROUTER; a full pipe too (dontwait): the daemon
  // never blocks on a client.
  zmq::message_t id_copy(id.data(), id.size());
  if (!control_.send(id_copy, zmq::send_flags::sndmore | zmq::send_flags::dontwait)) return;
  if (delimiter) (void)control_.send(zmq::message_t(), zmq::send_flags::sndmore | zmq::send_flags::dontwait);
  (void)control_.send(zmq::buffer(bytes), zmq::send_flags::dontwait);
}

void Server::send_deferred() {
  auto& replies = daemon_.deferred_replies();
  for (const auto& r : replies) {
    zmq::message_t id(r.peer.data(), r.peer.size());
    const auto it = uses_delimiter_.find(r.peer);
    send_reply(id, it != uses_delimiter_.end() && it->second, r.bytes);
  }
  replies.clear();
}

void Server::publish_telemetry() {
  if (daemon_.take_telemetry(telemetry_buffer_)) (void)telemetry_->publish(telemetry_buffer_);
}

void Server::serve_ready(int max_messages, std::int64_t now_ns) {
  for (int n = 0; n < max_messages; ++n) {
    frames_.clear();
    zmq::message_t id;
    if (!control_.recv(id, zmq::recv_flags::dontwait)) return;
    bool more = id.more();
    while (more) {
      frames_.emplace_back();
      if (!control_.recv(frames_.back(), zmq::recv_flags::dontwait)) break;
      more = frames_.back().more();
    }
    // One payload frame (DEALER), or an empty delimiter then one frame (REQ).
    bool delimiter = false;
    const zmq::message_t* payload = nullptr;
    if (frames_.size() == 1) {
      payload = &frames_[0];
    } else if (frames_.size() == 2 && frames_[0].size() == 0) {
      delimiter = true;
      payload = &frames_[1];
    }
    if (!payload) {
      daemon_.reject_malformed("expected one frame holding one Envelope, got " +
                                   std::to_string(frames_.size()),
                               reply_);
      send_reply(id, false, reply_);
      continue;
    }
    const std::string peer(static_cast<const char*>(id.data()), id.size());
    const int fd = zmq_msg_get(const_cast<zmq_msg_t*>(payload->handle()), ZMQ_SRCFD);
    if (!admit(fd, peer)) continue;
    if (daemon_.config().mode == Mode::real_time) {
      if (uses_delimiter_.size() > 4096) uses_delimiter_.clear();  // bounded; refilled as they speak
      uses_delimiter_[peer] = delimiter;
    }
    // With CURVE, the ZAP handler's verdict rides on every message as its User-Id.
    Access access = Access::control;
    if (config_.security.curve) {
      const char* user = zmq_msg_gets(const_cast<zmq_msg_t*>(payload->handle()), "User-Id");
      if (!user || std::strncmp(user, "control:", 8) != 0) access = Access::observe;
    }
    const std::string_view bytes(static_cast<const char*>(payload->data()), payload->size());
    record_transport();  // so that a StatsRequest sees current transport counters
    if (daemon_.handle(peer, bytes, now_ns, reply_, access)) send_reply(id, delimiter, reply_);
    send_deferred();
    if (daemon_.config().mode == Mode::lockstep && config_.lockstep_telemetry) publish_telemetry();
  }
}

void Server::log_stats(std::int64_t now_ns, bool force) {
  if (config_.stats_interval_s <= 0.0 && !force) return;
  if (!force && now_ns - last_stats_ns_ < std::int64_t(config_.stats_interval_s * 1e9)) return;
  last_stats_ns_ = now_ns;
  record_transport();
  const DaemonStats& s = daemon_.stats();
  if (!force && s.requests == last_logged_.requests && s.ticks == last_logged_.ticks) return;
  spdlog::info(
      "stats: {} requests ({} errors: {} malformed, {} oversized, {} bad version, {} out of "
      "order), {} periods, {} overruns, max lateness {:.1f} us, watchdog fired {}x, leases {} "
      "granted / {} lost, lease {}; {} connections, {} stale requests, telemetry {} dropped / "
      "{} restarts",
      s.requests, s.errors, s.malformed, s.oversized, s.unsupported_version, s.out_of_order,
      s.ticks, s.overruns, double(s.max_tick_latency_ns) / 1e3, s.watchdog_fired,
      s.leases_granted, s.leases_lost, daemon_.lease_held() ? "held" : "free", s.connections,
      s.stale_requests, s.telemetry_dropped, s.telemetry_restarts);
  last_logged_ = s;
}

namespace {
// A signal arrived during a socket call: libzmq gives up before taking or handing over a message
// (EINTR from any call, not only poll, when the signal lands inside it). The daemon handles only
// its stop signals, so the loop goes on to look at the stop flag; anything else is an error.
bool interrupted(const zmq::error_t& e) { return e.num() == EINTR; }
}  // namespace

void Server::run(const std::atomic<bool>& stop) {
  last_stats_ns_ = clock_.now_ns();
  if (daemon_.config().mode == Mode::lockstep) run_lockstep(stop);
  else run_real_time(stop);
  log_stats(clock_.now_ns(), true);
}

void Server::run_lockstep(const std::atomic<bool>& stop) {
  std::vector<zmq::pollitem_t> items{{control_.handle(), 0, ZMQ_POLLIN, 0},
                                     {monitor_.handle(), 0, ZMQ_POLLIN, 0},
                                     {zap_.handle(), 0, ZMQ_POLLIN, 0}};
  if (!config_.security.curve) items.pop_back();
  while (!stop.load(std::memory_order_relaxed)) {
    try {
      zmq::poll(items, std::chrono::milliseconds(100));
      const std::int64_t now = clock_.now_ns();
      if (items.size() > 2 && (items[2].revents & ZMQ_POLLIN)) serve_zap();
      if (items[1].revents & ZMQ_POLLIN) drain_monitor();
      if (items[0].revents & ZMQ_POLLIN) serve_ready(kMaxMessagesPerWake, now);
      daemon_.expire_lease(clock_.now_ns());
      log_stats(now);
    } catch (const zmq::error_t& e) {
      if (!interrupted(e)) throw;
    }
  }
}

void Server::run_real_time(const std::atomic<bool>& stop) {
  const std::int64_t period = std::llround(daemon_.backend().info().dt * 1e9);
  // Requests are served until this close to a deadline, then we sleep precisely to it.
  const std::int64_t margin = std::min<std::int64_t>(ms_to_ns(1), period / 4);
  TickScheduler scheduler(period, clock_.now_ns());
  std::vector<zmq::pollitem_t> items{{control_.handle(), 0, ZMQ_POLLIN, 0},
                                     {monitor_.handle(), 0, ZMQ_POLLIN, 0},
                                     {zap_.handle(), 0, ZMQ_POLLIN, 0}};
  if (!config_.security.curve) items.pop_back();
  while (!stop.load(std::memory_order_relaxed)) {
    for (;;) {
      const std::int64_t remaining = scheduler.next_deadline() - clock_.now_ns();
      if (remaining <= margin || stop.load(std::memory_order_relaxed)) break;
      try {
        zmq::poll(items, std::chrono::milliseconds((remaining - margin) / 1'000'000));
        if (items.size() > 2 && (items[2].revents & ZMQ_POLLIN)) serve_zap();
        if (items[1].revents & ZMQ_POLLIN) drain_monitor();
        if (items[0].revents & ZMQ_POLLIN) serve_ready(kMaxMessagesPerWake, clock_.now_ns());
      } catch (const zmq::error_t& e) {
        if (!interrupted(e)) throw;
      }
    }
    if (stop.load(std::memory_order_relaxed)) break;
    while (!clock_.sleep_until(scheduler.next_deadline()))
      if (stop.load(std::memory_order_relaxed)) return;
    const std::int64_t now = clock_.now_ns();
    const std::uint32_t periods = scheduler.on_wake(now);
    daemon_.tick(now, periods);
    try {
      send_deferred();
      publish_telemetry();
    } catch (const zmq::error_t& e) {
      if (!interrupted(e)) throw;
    }
    scheduler.after_tick(clock_.now_ns());
    daemon_.record_scheduler(scheduler.overruns(), scheduler.max_lateness_ns());
    log_stats(now);
  }
}

}  // namespace pendulum::lli
