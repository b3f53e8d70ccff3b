#include "pendulum/lli/daemon.hpp"

#include <fmt/format.h>
#include <spdlog/spdlog.h>

#include <cmath>
#include <stdexcept>

namespace pendulum::lli {
namespace v1 = pendulum::v1;

namespace {

constexpr std::size_t kArenaBlockBytes = 64 * 1024;
constexpr std::size_t kMaxPeers = 1024;
// The lease holder "peer" of commands from the backend's legacy port. libzmq reserves routing ids
// that start with a zero byte for its own 5-byte ids, so no client can be (or impersonate) this.
constexpr std::string_view kExternalPeer{"\0legacy", 7};
constexpr const char* kExternalName = "pendule_pi legacy port";
// Without a service-manager watchdog, start-up progress is still reported this often.
constexpr std::int64_t kDefaultPingNs = 1'000'000'000;
constexpr long kMaxLockstepResetPeriods = 1'000'000;

v1::ErrorCode to_proto(Status::Code c) {
  switch (c) {
    case Status::Code::ok: return v1::ERROR_CODE_UNSPECIFIED;
    case Status::Code::invalid_argument: return v1::ERROR_CODE_INVALID_ARGUMENT;
    case Status::Code::unsupported: return v1::ERROR_CODE_UNSUPPORTED;
    case Status::Code::fault: return v1::ERROR_CODE_FAULT;
    case Status::Code::unavailable: return v1::ERROR_CODE_UNAVAILABLE;
  }
  return v1::ERROR_CODE_UNSPECIFIED;
}

// A client's name as the log shows it: at most 64 characters, control characters replaced, so a
// name cannot forge log lines.
std::string printable_name(const std::string& name) {
  std::string s = name.substr(0, 64);
  for (char& c : s)
    if (static_cast<unsigned char>(c) < 0x20 || c == 0x7f) c = '?';
  return s;
}

// Routing ids are binary; logs show them in hex.
std::string printable(std::string_view peer) {
  static const char* hex = "0123456789abcdef";
  std::string s;
  for (unsigned char c : peer) {
    s += hex[c >> 4];
    s += hex[c & 15];
  }
  return s;
}

}  // namespace

const char* to_string(Mode m) { return m == Mode::lockstep ? "lockstep" : "real_time"; }

Daemon::Daemon(const DaemonConfig& config, std::unique_ptr<Backend> backend)
    : config_(config), backend_(std::move(backend)) {
  if (!backend_) throw std::invalid_argument("Daemon: no backend");
  info_ = backend_->info();
  dt_ns_ = std::llround(info_.dt * 1e9);
  if (config_.mode == Mode::lockstep && !info_.lockstep)
    throw std::runtime_error("mode lockstep: the " + info_.kind +
                             " backend runs in real time only (set mode: real_time)");
  if (!(config_.soft_limit > 0.0) || !(config_.soft_limit < info_.track_limit))
    throw std::runtime_error("soft_limit_m = " + std::to_string(config_.soft_limit) +
                             " must be > 0 and inside the backend's track limit " +
                             std::to_string(info_.track_limit) + " m");
  if (config_.watchdog_ticks < 1) throw std::runtime_error("watchdog.ticks must be >= 1");
  const Status s = backend_->activate();
  if (!s.ok()) throw std::runtime_error("the " + info_.kind + " backend did not start: " + s.message);
  backend_->write(0.0);
  pending_steps_.reserve(config_.max_pending_replies);
  pending_reset_.reserve(4);
  deferred_.reserve(config_.max_pending_replies + 4);
  arena_block_ = std::make_unique<char[]>(kArenaBlockBytes);
  google::protobuf::ArenaOptions options;
  options.initial_block = arena_block_.get();
  options.initial_block_size = kArenaBlockBytes;
  arena_ = std::make_unique<google::protobuf::Arena>(options);
  observation_env_.set_protocol_version(v1::PROTOCOL_VERSION_1);
  observation_env_.mutable_observation()->mutable_state();
  observation_env_.mutable_observation()->mutable_flags();
  error_env_.set_protocol_version(v1::PROTOCOL_VERSION_1);
  error_env_.mutable_error();
  last_.timestamp_ns = 0;
  if (const char* phase = backend_->reset_phase()) {
    // The backend prepares itself first (the rig homes). In real time the ticks drive it while
    // clients are served; in lockstep it runs to its end now, in plant time.
    spdlog::info("the {} backend starts with: {}", info_.kind, phase);
    resetting_ = true;
    last_.flags.resetting = true;  // what observers see until the first tick publishes
    if (config_.mode == Mode::lockstep) {
      const bool finished = run_reset_now();
      resetting_ = last_.flags.resetting = false;
      if (!finished) throw std::runtime_error("the " + info_.kind + " backend did not finish starting");
      if (backend_->state() == BackendState::fault)
        throw std::runtime_error("the " + info_.kind + " backend did not start: " +
                                 backend_->fault_reason());
    }
  }
}

Daemon::~Daemon() { shutdown(); }

void Daemon::shutdown() noexcept {
  if (shut_down_) return;
  shut_down_ = true;
  backend_->write(0.0);
  backend_->deactivate();
  if (supervisor_) supervisor_->notify("STOPPING=1\nSTATUS=stopped: motor at 0 V");
}

// ---- the service manager ----

void Daemon::supervise(std::int64_t now_ns) {
  if (!supervisor_) return;
  update_service_status();
  const std::int64_t watchdog = supervisor_->watchdog_ns();
  const std::int64_t every = watchdog > 0 ? watchdog / 4 : kDefaultPingNs;
  if (pinged_ && now_ns - last_ping_ns_ < every) return;
  pinged_ = true;
  last_ping_ns_ = now_ns;
  if (ready_sent_) {
    if (watchdog > 0) supervisor_->notify("WATCHDOG=1");
  } else {
    // Still homing, and progressing: keep systemd's start timeout from running out meanwhile.
    supervisor_->notify(watchdog > 0 ? "WATCHDOG=1\nEXTEND_TIMEOUT_USEC=10000000"
                                     : "EXTEND_TIMEOUT_USEC=10000000");
  }
}

void Daemon::update_service_status() {
  ServiceState now;
  if (resetting_) {
    now.activity = 0;
    now.phase = backend_->reset_phase();
  } else {
    now.activity = backend_->state() == BackendState::fault ? 1 : 2;
  }
  now.lease_serial = lease_serial_;
  if (now == service_) return;
  service_ = now;
  // Only on a change (homing phases, faults, leases): these allocate, the ticks between do not.
  std::string holder = "free";
  if (has_holder_) {
    const auto it = peers_.find(holder_);
    holder = it != peers_.end() && !it->second.name.empty() ? "held by '" + it->second.name + "'"
                                                            : "held by client " + printable(holder_);
  }
  if (now.activity == 0) {
    status_text_ = std::string(now.phase ? now.phase : "resetting") +
                   (has_holder_ ? "; lease " + holder : std::string());
  } else if (now.activity == 1) {
    status_text_ = "fault: " + backend_->fault_reason() + " (motor off; a ResetRequest retries)";
  } else {
    status_text_ = std::string("serving ") + info_.kind + " (" + to_string(config_.mode) +
                   "); lease " + holder;
  }
  const bool ready_now = !ready_sent_ && !resetting_;
  supervisor_->notify((ready_now ? "READY=1\nSTATUS=" : "STATUS=") + status_text_);
  if (ready_now) {
    ready_sent_ = true;
    spdlog::info("ready: {}", status_text_);
  }
}

// ---- the lease ----

void Daemon::end_lease(const char* why, bool lost) {
  if (!has_holder_) return;
  const auto it = peers_.find(holder_);
  spdlog::info("lease of client {} ended: {}",
               it != peers_.end() && !it->second.name.empty() ? "'" + it->second.name + "'"
                                                               : printable(holder_),
               why);
  has_holder_ = false;
  holder_.clear();
  ++lease_serial_;
  command_valid_ = false;
  command_voltage_ = 0.0;
  watchdog_active_ = false;
  if (lost) ++stats_.leases_lost;
  // In real time the next tick writes 0 V anyway; writing now closes the gap until then.
  backend_->write(0.0);
}

void Daemon::expire_lease(std::int64_t now_ns) {
  if (has_holder_ && now_ns - lease_last_ns_ > config_.lease_timeout_ns)
    end_lease("no request within lease timeout", true);
  // Lockstep has no ticks: a request or an idle turn of the loop is its progress.
  if (config_.mode == Mode::lockstep) supervise(now_ns);
}

void Daemon::grant_lease(std::string_view peer) {
  has_holder_ = true;
  holder_.assign(peer);
  ++lease_serial_;
  ++stats_.leases_granted;
  const auto it = peers_.find(holder_);
  spdlog::info("lease granted to client {}",
               it != peers_.end() && !it->second.name.empty() ? "'" + it->second.name + "'"
                                                               : printable(peer));
}

void Daemon::peer_disconnected(std::string_view peer) {
  const std::string key(peer);
  if (has_holder_ && holder_ == key) end_lease("client disconnected", true);
  const auto it = peers_.find(key);
  if (it != peers_.end()) {
    if (it->second.greeted && log_budget(last_now_ns_))
      spdlog::info("client {} disconnected",
                   it->second.name.empty() ? printable(peer) : "'" + it->second.name + "'");
    peers_.erase(it);
  }
}

bool Daemon::lease_refusal(std::string_view peer, std::uint64_t id, std::string& reply) {
  if (has_holder_ && holder_ == peer) return false;
  if (has_holder_) {
    const auto it = peers_.find(holder_);
    const std::string who = it != peers_.end() && !it->second.name.empty()
                                ? "'" + it->second.name + "'"
                                : "another client";
    return error_reply(id, v1::ERROR_CODE_BUSY,
                       "the controller lease is held by " + who + ": Reset and Step wait until it releases "
                       "the lease or is silent for " + std::to_string(config_.lease_timeout_ns / 1'000'000) +
                       " ms. You may observe meanwhile: ObserveRequest and the telemetry stream need no lease",
                       reply);
  }
  return error_reply(id, v1::ERROR_CODE_NOT_LEASE_HOLDER,
                     "you do not hold the controller lease (free, expired or lost): send a "
                     "ResetRequest first",
                     reply);
}

// ---- replies ----

bool Daemon::error_reply(std::uint64_t id, v1::ErrorCode code, std::string_view message,
                         std::string& reply) {
  ++stats_.errors;
  error_env_.set_request_id(id);
  auto* e = error_env_.mutable_error();
  e->set_code(code);
  e->set_message(std::string(message));
  error_env_.SerializeToString(&reply);
  spdlog::debug("error reply {}: {}", v1::ErrorCode_Name(code), message);
  return true;
}

bool Daemon::status_error(std::uint64_t id, const Status& status, std::string& reply) {
  return error_reply(id, to_proto(status.code), status.message, reply);
}

void Daemon::reject_malformed(std::string_view why, std::string& reply) {
  ++stats_.requests;
  ++stats_.malformed;
  error_reply(0, v1::ERROR_CODE_MALFORMED, why, reply);
}

void Daemon::serialize_observation(std::uint64_t id, std::string& out) {
  observation_env_.set_request_id(id);
  auto* o = observation_env_.mutable_observation();
  o->set_sequence(last_.sequence);
  o->set_timestamp_ns(std::uint64_t(last_.timestamp_ns));
  auto* s = o->mutable_state();
  s->set_x(last_.state.x);
  s->set_xdot(last_.state.xdot);
  s->set_theta(last_.state.theta);
  s->set_thetadot(last_.state.thetadot);
  o->set_applied_voltage(last_.applied_voltage);
  auto* f = o->mutable_flags();
  f->set_limit_reached(last_.flags.limit_reached);
  f->set_watchdog_fired(last_.flags.watchdog_fired);
  f->set_fault_latched(last_.flags.fault_latched);
  f->set_clipped_command(last_.flags.clipped_command);
  f->set_lease_held(last_.flags.lease_held);
  f->set_resetting(last_.flags.resetting);
  observation_env_.SerializeToString(&out);
}

void Daemon::publish(const Observation& o) {
  last_ = o;
  telemetry_ready_ = true;
}

bool Daemon::take_telemetry(std::string& out) {
  if (!telemetry_ready_) return false;
  telemetry_ready_ = false;
  serialize_observation(0, out);
  return true;
}

void Daemon::answer_pending_error(std::vector<Pending>& pending, v1::ErrorCode code,
                                  const std::string& message) {
  for (auto& p : pending) {
    deferred_.emplace_back();
    deferred_.back().peer = std::move(p.peer);
    error_reply(p.request_id, code, message, deferred_.back().bytes);
  }
  pending.clear();
}

void Daemon::answer_pending(std::vector<Pending>& pending) {
  for (auto& p : pending) {
    deferred_.emplace_back();
    deferred_.back().peer = std::move(p.peer);
    serialize_observation(p.request_id, deferred_.back().bytes);
  }
  pending.clear();
}

void Daemon::record_transport(const TransportStats& t) {
  stats_.telemetry_dropped = t.telemetry_dropped;
  stats_.telemetry_restarts = t.telemetry_restarts;
  stats_.stale_requests = t.stale_requests;
  stats_.connections = t.connections;
}

bool Daemon::log_budget(std::int64_t now_ns) {
  // A token bucket: bursts of 20 lines, then one per second.
  if (now_ns - log_refill_ns_ >= 1'000'000'000) {
    log_tokens_ = std::min<std::int64_t>(20, log_tokens_ + (now_ns - log_refill_ns_) / 1'000'000'000);
    log_refill_ns_ = now_ns;
  }
  if (log_tokens_ > 0) {
    --log_tokens_;
    return true;
  }
  ++log_suppressed_;
  return false;
}

void Daemon::record_scheduler(std::uint64_t overruns, std::int64_t max_latency_ns) {
  stats_.overruns = overruns;
  stats_.max_tick_latency_ns = max_latency_ns;
}

void Daemon::note_fault() {
  const bool fault = backend_->state() == BackendState::fault;
  if (fault && !fault_noted_) spdlog::error("backend fault: {}", backend_->fault_reason());
  if (!fault && fault_noted_) spdlog::info("backend fault cleared");
  fault_noted_ = fault;
}

double Daemon::limit_command(double voltage, Flags& flags) const {
  const double x = last_sample_.state.x;
  if (std::fabs(x) > config_.soft_limit) {
    flags.limit_reached = true;
    // Outward = pushing further in the direction of x (positive voltage drives +x).
    if (voltage * x > 0.0) {
      flags.clipped_command = true;
      return 0.0;
    }
  }
  return voltage;
}

// ---- requests ----

bool Daemon::handle(std::string_view peer, std::string_view bytes, std::int64_t now_ns,
                    std::string& reply, Access access) {
  ++stats_.requests;
  last_now_ns_ = now_ns;
  expire_lease(now_ns);
  if (bytes.size() > config_.max_request_bytes) {
    ++stats_.oversized;
    return error_reply(0, v1::ERROR_CODE_OVERSIZED,
                       "request of " + std::to_string(bytes.size()) +
                           " bytes exceeds max_request_bytes = " +
                           std::to_string(config_.max_request_bytes),
                       reply);
  }
  arena_->Reset();
  auto* req = google::protobuf::Arena::CreateMessage<v1::Envelope>(arena_.get());
  if (!req->ParseFromArray(bytes.data(), int(bytes.size()))) {
    ++stats_.malformed;
    return error_reply(0, v1::ERROR_CODE_MALFORMED, "not a decodable pendulum.v1.Envelope", reply);
  }
  const std::uint64_t id = req->request_id();
  if (req->protocol_version() != v1::PROTOCOL_VERSION_1) {
    if (req->protocol_version() == 0 && req->body_case() == v1::Envelope::BODY_NOT_SET) {
      ++stats_.malformed;
      return error_reply(id, v1::ERROR_CODE_MALFORMED,
                         "not a pendulum.v1.Envelope (no protocol_version, no body)", reply);
    }
    ++stats_.unsupported_version;
    return error_reply(id, v1::ERROR_CODE_UNSUPPORTED_VERSION,
                       "protocol_version " + std::to_string(req->protocol_version()) +
                           " is not supported; this daemon speaks 1",
                       reply);
  }
  if (peers_.size() >= kMaxPeers && !peers_.count(std::string(peer))) {
    // Bounded memory under a flood of connections: forget idle peers' request ids.
    for (auto it = peers_.begin(); it != peers_.end();)
      it = (has_holder_ && it->first == holder_) ? std::next(it) : peers_.erase(it);
  }
  Peer& p = peers_[std::string(peer)];
  if (p.has_request_id && id <= p.last_request_id) {
    ++stats_.out_of_order;
    return error_reply(id, v1::ERROR_CODE_OUT_OF_ORDER,
                       "request_id " + std::to_string(id) + " is not greater than the previous " +
                           std::to_string(p.last_request_id),
                       reply);
  }
  p.has_request_id = true;
  p.last_request_id = id;
  if (has_holder_ && holder_ == peer) lease_last_ns_ = now_ns;

  if (access == Access::observe &&
      (req->body_case() == v1::Envelope::kReset || req->body_case() == v1::Envelope::kStep)) {
    ++stats_.permission_denied;
    return error_reply(id, v1::ERROR_CODE_PERMISSION_DENIED,
                       "this client's key is observe-only: it may not take the controller lease",
                       reply);
  }

  switch (req->body_case()) {
    case v1::Envelope::kHello:
      return on_hello(peer, id, req->hello(), now_ns, reply);
    case v1::Envelope::kReset:
      return on_reset(peer, id, req->reset(), now_ns, reply);
    case v1::Envelope::kStep:
      return on_step(peer, id, req->step(), reply);
    case v1::Envelope::kObserve:
      serialize_observation(id, reply);
      return true;
    case v1::Envelope::kRelease: {
      if (has_holder_ && holder_ == peer) end_lease("released", false);
      v1::Envelope env;
      env.set_protocol_version(v1::PROTOCOL_VERSION_1);
      env.set_request_id(id);
      env.mutable_released();
      env.SerializeToString(&reply);
      return true;
    }
    case v1::Envelope::kStatsRequest:
      return on_stats(id, reply);
    case v1::Envelope::BODY_NOT_SET:
      ++stats_.malformed;
      return error_reply(id, v1::ERROR_CODE_MALFORMED, "the envelope has no (known) body", reply);
    default:
      return error_reply(id, v1::ERROR_CODE_NOT_A_REQUEST,
                         "a reply or telemetry body was sent as a request", reply);
  }
}

bool Daemon::on_hello(std::string_view peer, std::uint64_t id, const v1::Hello& hello,
                      std::int64_t now_ns, std::string& reply) {
  Peer& p = peers_[std::string(peer)];
  const std::string name = printable_name(hello.client_name());
  if (!p.greeted) {
    p.greeted = true;
    p.name = name;
    if (log_budget(now_ns)) {
      spdlog::info("client '{}' ({}) connected{}", p.name, printable(peer),
                   log_suppressed_ ? fmt::format(" ({} similar lines not logged)", log_suppressed_)
                                   : std::string());
      log_suppressed_ = 0;
    }
  } else if (name != p.name) {
    spdlog::debug("client {} now calls itself '{}'", printable(peer), name);
    p.name = name;
  }
  v1::Envelope env;
  env.set_protocol_version(v1::PROTOCOL_VERSION_1);
  env.set_request_id(id);
  auto* i = env.mutable_info();
  i->set_backend(info_.kind == "rig" ? v1::BACKEND_KIND_RIG : v1::BACKEND_KIND_TWIN);
  i->set_mode(config_.mode == Mode::lockstep ? v1::MODE_LOCKSTEP : v1::MODE_REAL_TIME);
  i->set_protocol_version(v1::PROTOCOL_VERSION_1);
  i->set_build_version(config_.build_version);
  i->set_dt(info_.dt);
  i->set_amplitude(info_.amplitude);
  i->set_max_voltage(info_.max_voltage);
  i->set_soft_limit(config_.soft_limit);
  i->set_track_limit(info_.track_limit);
  i->set_arbitrary_reset(info_.arbitrary_reset);
  i->set_watchdog_ticks(config_.watchdog_ticks);
  i->set_lease_timeout_ms(std::uint32_t(config_.lease_timeout_ns / 1'000'000));
  i->set_telemetry_endpoint(config_.telemetry_endpoint);
  if (info_.model) {
    const sim::Parameters& m = *info_.model;
    auto* mp = i->mutable_model();
    mp->set_kind(std::string(sim::to_string(m.model)));
    mp->set_dt(m.dt);
    mp->set_m_cart(m.M_cart);
    mp->set_m_pole(m.m_pole);
    mp->set_g(m.g);
    mp->set_omega(m.omega);
    mp->set_inv_tau(m.inv_tau);
    mp->set_ku_over_tau(m.kU_over_tau);
    mp->set_f_c(m.f_c);
    mp->set_f_d(m.f_d);
    mp->set_k_nu(m.k_nu);
    mp->set_u(m.U);
    mp->set_dry_sharpness(m.dry_sharpness);
    mp->set_action_noise_percent(info_.action_noise_percent);
    mp->set_action_delay_s(info_.action_delay_s);
  }
  i->set_lease_held_by_you(has_holder_ && holder_ == peer);
  i->set_lease_held_by_other(has_holder_ && holder_ != peer);
  i->set_max_request_bytes(std::uint32_t(config_.max_request_bytes));
  i->set_max_message_bytes(std::uint32_t(limits_.max_message_bytes));
  i->set_max_subscription_bytes(std::uint32_t(limits_.max_subscription_bytes));
  i->set_max_subscriptions(std::uint32_t(limits_.max_subscriptions));
  env.SerializeToString(&reply);
  return true;
}

bool Daemon::on_reset(std::string_view peer, std::uint64_t id, const v1::ResetRequest& r,
                      std::int64_t now_ns, std::string& reply) {
  if (has_holder_ && holder_ != peer) return lease_refusal(peer, id, reply);
  if (resetting_) {
    // The backend's own start-up procedure (homing) leaves the plant at rest: a from-rest reset
    // that arrives meanwhile takes the lease and is answered when it ends. Anything else competes
    // with a reset in progress.
    if (pending_reset_.empty() && r.start_case() != v1::ResetRequest::kState) {
      if (!has_holder_) grant_lease(peer);
      lease_last_ns_ = now_ns;
      pending_reset_.push_back({std::string(peer), id});
      return false;
    }
    const char* phase = backend_->reset_phase();
    return error_reply(id, v1::ERROR_CODE_UNAVAILABLE,
                       std::string("a reset is already in progress (") +
                           (phase ? phase : "resetting") +
                           "); retry once Observation.flags.resetting is false",
                       reply);
  }
  ResetRequest request;
  if (r.start_case() == v1::ResetRequest::kState) {
    if (!info_.arbitrary_reset)
      return error_reply(id, v1::ERROR_CODE_UNSUPPORTED,
                         "the " + info_.kind + " backend resets only from rest (from_rest)", reply);
    request.kind = ResetRequest::Kind::state;
    request.start = {r.state().x(), r.state().xdot(), r.state().theta(), r.state().thetadot()};
    const sim::State& st = request.start;
    for (const auto& [field, value] : {std::pair{"x", st.x}, std::pair{"xdot", st.xdot},
                                       std::pair{"theta", st.theta}, std::pair{"thetadot", st.thetadot}})
      if (!std::isfinite(value))
        return error_reply(id, v1::ERROR_CODE_INVALID_ARGUMENT,
                           std::string("start state: ") + field + " is not finite", reply);
  }
  if (r.has_noise_seed()) request.noise_seed = r.noise_seed();
  if (!has_holder_) grant_lease(peer);
  lease_last_ns_ = now_ns;
  command_valid_ = false;
  command_voltage_ = 0.0;
  watchdog_active_ = false;
  backend_->write(0.0);

  ResetProgress progress = ResetProgress::done;
  Sample reached{};
  const Status s = backend_->start_reset(request, progress, reached);
  note_fault();
  if (!s.ok()) return status_error(id, s, reply);
  Observation o;
  o.flags.lease_held = true;
  if (progress == ResetProgress::in_progress) {
    if (config_.mode == Mode::real_time) {
      resetting_ = true;
      pending_reset_.push_back({std::string(peer), id});
      return false;
    }
    // Lockstep: run the backend's reset procedure to completion right now, in plant time.
    if (!run_reset_now())
      return error_reply(id, v1::ERROR_CODE_UNAVAILABLE, "the backend's reset did not finish",
                         reply);
    note_fault();
    if (backend_->state() == BackendState::fault)
      return error_reply(id, v1::ERROR_CODE_FAULT, "reset failed: " + backend_->fault_reason(),
                         reply);
    reached = last_sample_;
  }
  last_sample_ = reached;
  o.sequence = sequence_;
  o.timestamp_ns = config_.mode == Mode::lockstep ? sim_time_ns_ : now_ns;
  o.state = reached.state;
  o.applied_voltage = 0.0;
  publish(o);
  serialize_observation(id, reply);
  return true;
}

bool Daemon::on_step(std::string_view peer, std::uint64_t id, const v1::StepRequest& s,
                     std::string& reply) {
  if (!has_holder_ || holder_ != peer) return lease_refusal(peer, id, reply);
  if (resetting_)
    return error_reply(id, v1::ERROR_CODE_UNAVAILABLE, "a reset is in progress", reply);
  if (backend_->state() == BackendState::fault)
    return error_reply(id, v1::ERROR_CODE_FAULT,
                       "fault latched: " + backend_->fault_reason() + " (send a ResetRequest)",
                       reply);
  double voltage = 0.0;
  bool clipped = false;
  switch (s.command_case()) {
    case v1::StepRequest::kActionIndex:
      if (s.action_index() < 0 || s.action_index() >= sim::kActionCount)
        return error_reply(id, v1::ERROR_CODE_INVALID_ARGUMENT,
                           "action_index " + std::to_string(s.action_index()) + " not in 0..2",
                           reply);
      voltage = sim::action_sign(s.action_index()) * info_.amplitude;
      break;
    case v1::StepRequest::kVoltage:
      voltage = s.voltage();
      if (!std::isfinite(voltage))
        return error_reply(id, v1::ERROR_CODE_INVALID_ARGUMENT, "voltage is not finite", reply);
      if (std::fabs(voltage) > info_.max_voltage) {
        voltage = std::copysign(info_.max_voltage, voltage);
        clipped = true;
      }
      break;
    default:
      return error_reply(id, v1::ERROR_CODE_INVALID_ARGUMENT,
                         "StepRequest has no command (action_index or voltage)", reply);
  }

  if (config_.mode == Mode::real_time) {
    if (pending_steps_.size() >= config_.max_pending_replies)
      return error_reply(id, v1::ERROR_CODE_OVERLOADED,
                         "too many steps waiting for the next tick", reply);
    // Latest command wins: one that no tick applied yet is replaced, and counted.
    if (command_valid_ && command_sequence_ == sequence_) ++stats_.commands_superseded;
    command_valid_ = true;
    command_voltage_ = voltage;
    command_clipped_ = clipped;
    command_sequence_ = sequence_;
    pending_steps_.push_back({std::string(peer), id});
    return false;
  }

  // Lockstep: exactly one dt with this command held.
  Observation o;
  o.flags.clipped_command = clipped;
  o.flags.lease_held = true;
  voltage = limit_command(voltage, o.flags);
  backend_->write(voltage);
  // What the plant got, after the backend's own dead zone, saturation and limits.
  double applied = backend_->applied_voltage(voltage);
  sim_time_ns_ += dt_ns_;
  last_sample_ = backend_->read(Tick{sim_time_ns_, sequence_, 1});
  note_fault();
  if (backend_->state() == BackendState::fault) {
    o.flags.fault_latched = true;
    backend_->write(0.0);
    applied = 0.0;
  }
  ++stats_.ticks;
  o.sequence = sequence_++;
  o.timestamp_ns = sim_time_ns_;
  o.state = last_sample_.state;
  o.applied_voltage = applied;
  publish(o);
  serialize_observation(id, reply);
  return true;
}

bool Daemon::on_stats(std::uint64_t id, std::string& reply) {
  v1::Envelope env;
  env.set_protocol_version(v1::PROTOCOL_VERSION_1);
  env.set_request_id(id);
  auto* st = env.mutable_stats();
  st->set_requests(stats_.requests);
  st->set_errors(stats_.errors);
  st->set_malformed(stats_.malformed);
  st->set_oversized(stats_.oversized);
  st->set_unsupported_version(stats_.unsupported_version);
  st->set_out_of_order(stats_.out_of_order);
  st->set_ticks(stats_.ticks);
  st->set_overruns(stats_.overruns);
  st->set_watchdog_fired(stats_.watchdog_fired);
  st->set_leases_granted(stats_.leases_granted);
  st->set_leases_lost(stats_.leases_lost);
  st->set_max_tick_latency_ns(std::uint64_t(std::max<std::int64_t>(0, stats_.max_tick_latency_ns)));
  st->set_commands_superseded(stats_.commands_superseded);
  st->set_permission_denied(stats_.permission_denied);
  st->set_telemetry_dropped(stats_.telemetry_dropped);
  st->set_telemetry_restarts(stats_.telemetry_restarts);
  st->set_stale_requests(stats_.stale_requests);
  st->set_connections(stats_.connections);
  env.SerializeToString(&reply);
  return true;
}

bool Daemon::run_reset_now() {
  ResetProgress progress = ResetProgress::in_progress;
  for (long i = 0; i < kMaxLockstepResetPeriods && progress == ResetProgress::in_progress; ++i) {
    sim_time_ns_ += dt_ns_;
    last_sample_ = backend_->read(Tick{sim_time_ns_, sequence_, 1});
    double v = 0.0;
    progress = backend_->reset_tick(last_sample_, v);
    backend_->write(v);
  }
  backend_->write(0.0);
  if (progress != ResetProgress::done) return false;
  // One period at 0 V, so that the state reported is in the frame the procedure set up.
  sim_time_ns_ += dt_ns_;
  last_sample_ = backend_->read(Tick{sim_time_ns_, sequence_, 1});
  return true;
}

// ---- real time ----

void Daemon::take_external_command(std::int64_t now_ns) {
  Backend::ExternalCommand c;
  if (!backend_->poll_external_command(c) || c.serial == external_serial_) return;
  external_serial_ = c.serial;
  if (has_holder_ && holder_ != kExternalPeer) {
    ++stats_.external_ignored;
    if (!external_refusal_logged_) {
      external_refusal_logged_ = true;
      spdlog::warn("{}: command ignored, another client holds the lease", kExternalName);
    }
    return;
  }
  if (backend_->state() == BackendState::fault || !std::isfinite(c.voltage)) return;
  if (!has_holder_) {
    peers_[std::string(kExternalPeer)].name = kExternalName;
    grant_lease(kExternalPeer);
    external_refusal_logged_ = false;
  }
  lease_last_ns_ = now_ns;
  double voltage = c.voltage;
  bool clipped = false;
  if (std::fabs(voltage) > info_.max_voltage) {
    voltage = std::copysign(info_.max_voltage, voltage);
    clipped = true;
  }
  if (command_valid_ && command_sequence_ == sequence_) ++stats_.commands_superseded;
  command_valid_ = true;
  command_voltage_ = voltage;
  command_clipped_ = clipped;
  command_sequence_ = sequence_;
}

void Daemon::tick(std::int64_t now_ns, std::uint32_t periods) {
  expire_lease(now_ns);
  // Sequence numbers count periods: after missed deadlines this tick is the last of `periods`,
  // so a gap shows the overrun, sequence * dt is plant time, and the watchdog counts them.
  sequence_ += periods - 1;
  last_sample_ = backend_->read(Tick{now_ns, sequence_, periods});
  note_fault();
  if (!resetting_) take_external_command(now_ns);
  Observation o;
  o.flags.lease_held = has_holder_;
  double v = 0.0;
  bool reset_done = false;
  bool backend_drives = false;  // the backend's own procedure: its voltage, not limited by us
  if (resetting_) {
    o.flags.resetting = true;
    if (has_holder_) lease_last_ns_ = now_ns;  // the holder is waiting for our reply
    if (reset_finished_) {
      // The first sample after the procedure: in the frame it set up (homing moves x = 0).
      resetting_ = reset_finished_ = false;
      reset_done = true;
      o.flags.resetting = false;
    } else if (backend_->reset_tick(last_sample_, v) == ResetProgress::done) {
      reset_finished_ = true;  // one period at 0 V, then the reply
      v = 0.0;
      note_fault();
    } else {
      backend_drives = true;
    }
  } else if (has_holder_ && command_valid_) {
    // The watchdog: a command is applied at most watchdog_ticks ticks, counted from the first
    // tick that applies it.
    if (sequence_ - command_sequence_ >= config_.watchdog_ticks) {
      o.flags.watchdog_fired = true;
      o.flags.clipped_command = command_voltage_ != 0.0;
      if (!watchdog_active_) {
        watchdog_active_ = true;
        ++stats_.watchdog_fired;
      }
    } else {
      watchdog_active_ = false;
      v = command_voltage_;
      o.flags.clipped_command = command_clipped_;
    }
  }
  // Homing drives to the switches, beyond the soft limit and before x means anything.
  if (!backend_drives) v = limit_command(v, o.flags);
  if (backend_->state() == BackendState::fault) {
    o.flags.fault_latched = true;
    o.flags.clipped_command = o.flags.clipped_command || v != 0.0;
    v = 0.0;
  }
  backend_->write(v);
  stats_.ticks += periods;
  o.sequence = sequence_++;
  o.timestamp_ns = now_ns;
  o.state = last_sample_.state;
  o.applied_voltage = backend_->applied_voltage(v);
  publish(o);
  answer_pending(pending_steps_);
  if (reset_done) {
    if (backend_->state() == BackendState::fault)
      answer_pending_error(pending_reset_, v1::ERROR_CODE_FAULT,
                           "reset failed: " + backend_->fault_reason());
    else
      answer_pending(pending_reset_);
  }
  supervise(now_ns);
}

std::string handle_request_bytes(Daemon& daemon, std::string_view request) {
  return handle_request_bytes(daemon, "fuzz", request, 0, Access::control);
}

std::string handle_request_bytes(Daemon& daemon, std::string_view peer, std::string_view request,
                                 std::int64_t now_ns, Access access) {
  std::string reply;
  daemon.handle(peer, request, now_ns, reply, access);
  daemon.deferred_replies().clear();
  return reply;
}

}  // namespace pendulum::lli
