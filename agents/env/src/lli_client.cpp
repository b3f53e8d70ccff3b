#include "pendulum/env/lli_client.hpp"

#include <zmq.hpp>

#include <chrono>

#include "pendulum/v1/lli.pb.h"

namespace pendulum::env {
namespace v1 = pendulum::v1;
namespace {

RemoteObservation convert(const v1::Observation& o) {
  RemoteObservation r;
  r.sequence = o.sequence();
  r.timestamp_ns = o.timestamp_ns();
  r.state = {o.state().x(), o.state().xdot(), o.state().theta(), o.state().thetadot()};
  r.applied_voltage = o.applied_voltage();
  const auto& f = o.flags();
  r.flags = {f.limit_reached(), f.watchdog_fired(), f.fault_latched(), f.clipped_command(),
             f.lease_held(), f.resetting()};
  return r;
}

}  // namespace

struct LliClient::Impl {
  Impl(const std::string& ep, int timeout) : endpoint(ep), timeout_ms(timeout),
      context(1), socket(context, zmq::socket_type::dealer) {
    socket.set(zmq::sockopt::linger, 0);
    socket.connect(endpoint);
  }
  std::string endpoint;
  int timeout_ms;
  std::string name;
  zmq::context_t context;
  zmq::socket_t socket;
  std::uint64_t request_id = 1;
  bool holds_lease = false;
  v1::Envelope request, reply;
  std::string buffer;

  std::string round_trip_bytes(const std::string& bytes, std::uint64_t expect_id, bool match_id) {
    socket.send(zmq::buffer(bytes), zmq::send_flags::none);
    const auto deadline = std::chrono::steady_clock::now() + std::chrono::milliseconds(timeout_ms);
    for (;;) {
      const auto left = std::chrono::duration_cast<std::chrono::milliseconds>(
          deadline - std::chrono::steady_clock::now());
      std::vector<zmq::pollitem_t> items{{socket.handle(), 0, ZMQ_POLLIN, 0}};
      if (left.count() <= 0 || zmq::poll(items, left) == 0)
        throw LliError(-1, "TIMEOUT",
                       "no reply from pendulum-lli at " + endpoint + " within " +
                           std::to_string(timeout_ms) + " ms (is the daemon running?)");
      zmq::message_t msg;
      if (!socket.recv(msg, zmq::recv_flags::dontwait)) continue;
      std::string bytes(static_cast<const char*>(msg.data()), msg.size());
      if (!match_id) return bytes;
      // A reply to an earlier request that timed out is stale: skip it.
      if (reply.ParseFromString(bytes) && reply.request_id() < expect_id && reply.request_id() != 0)
        continue;
      return bytes;
    }
  }

  const v1::Envelope& call() {
    const std::uint64_t id = request_id++;
    request.set_protocol_version(v1::PROTOCOL_VERSION_1);
    request.set_request_id(id);
    request.SerializeToString(&buffer);
    const std::string bytes = round_trip_bytes(buffer, id, true);
    if (!reply.ParseFromString(bytes))
      throw std::runtime_error("pendulum-lli at " + endpoint + ": undecodable reply");
    if (reply.has_error()) {
      if (reply.error().code() == v1::ERROR_CODE_NOT_LEASE_HOLDER ||
          reply.error().code() == v1::ERROR_CODE_BUSY)
        holds_lease = false;
      throw LliError(int(reply.error().code()), v1::ErrorCode_Name(reply.error().code()),
                     reply.error().message());
    }
    return reply;
  }

  RemoteObservation call_observation() {
    const auto& r = call();
    if (!r.has_observation())
      throw std::runtime_error("pendulum-lli at " + endpoint + ": expected an Observation");
    return convert(r.observation());
  }
};

LliClient::LliClient(const std::string& endpoint, int timeout_ms, std::string client_name)
    : impl_(std::make_unique<Impl>(endpoint, timeout_ms)) {
  impl_->name = std::move(client_name);
}

LliClient::~LliClient() {
  if (!impl_->holds_lease) return;
  try {
    impl_->timeout_ms = std::min(impl_->timeout_ms, 500);
    release();
  } catch (...) {
    // The daemon also ends the lease when this connection closes.
  }
}

const std::string& LliClient::endpoint() const { return impl_->endpoint; }
std::uint64_t LliClient::next_request_id() const { return impl_->request_id; }

RemoteInfo LliClient::hello() {
  impl_->request.mutable_hello()->set_client_name(impl_->name);
  const auto& r = impl_->call();
  if (!r.has_info()) throw std::runtime_error("pendulum-lli at " + impl_->endpoint + ": expected Info");
  const auto& i = r.info();
  RemoteInfo info;
  info.backend = i.backend() == v1::BACKEND_KIND_RIG ? "rig" : "twin";
  info.lockstep = i.mode() == v1::MODE_LOCKSTEP;
  info.protocol_version = i.protocol_version();
  info.build_version = i.build_version();
  info.dt = i.dt();
  info.amplitude = i.amplitude();
  info.max_voltage = i.max_voltage();
  info.soft_limit = i.soft_limit();
  info.track_limit = i.track_limit();
  info.arbitrary_reset = i.arbitrary_reset();
  info.watchdog_ticks = i.watchdog_ticks();
  info.lease_timeout_ms = i.lease_timeout_ms();
  info.telemetry_endpoint = i.telemetry_endpoint();
  if (i.has_model()) {
    const auto& m = i.model();
    sim::Parameters p;
    p.model = sim::parse_model_kind(m.kind());
    p.dt = m.dt();
    p.M_cart = m.m_cart();
    p.m_pole = m.m_pole();
    p.g = m.g();
    p.omega = m.omega();
    p.inv_tau = m.inv_tau();
    p.kU_over_tau = m.ku_over_tau();
    p.f_c = m.f_c();
    p.f_d = m.f_d();
    p.k_nu = m.k_nu();
    p.U = m.u();
    p.dry_sharpness = m.dry_sharpness();
    info.model = p;
    info.action_noise_percent = m.action_noise_percent();
    info.action_delay_s = m.action_delay_s();
  }
  info.lease_held_by_you = i.lease_held_by_you();
  info.lease_held_by_other = i.lease_held_by_other();
  return info;
}

RemoteObservation LliClient::reset_from_rest(std::optional<std::uint64_t> noise_seed) {
  auto* r = impl_->request.mutable_reset();
  r->Clear();
  r->mutable_from_rest();
  if (noise_seed) r->set_noise_seed(*noise_seed);
  auto o = impl_->call_observation();
  impl_->holds_lease = true;
  return o;
}

RemoteObservation LliClient::reset_to(const sim::State& start, std::optional<std::uint64_t> noise_seed) {
  auto* r = impl_->request.mutable_reset();
  r->Clear();
  auto* s = r->mutable_state();
  s->set_x(start.x);
  s->set_xdot(start.xdot);
  s->set_theta(start.theta);
  s->set_thetadot(start.thetadot);
  if (noise_seed) r->set_noise_seed(*noise_seed);
  auto o = impl_->call_observation();
  impl_->holds_lease = true;
  return o;
}

RemoteObservation LliClient::step(int action_index) {
  impl_->request.mutable_step()->set_action_index(action_index);
  return impl_->call_observation();
}

RemoteObservation LliClient::step_voltage(double voltage) {
  impl_->request.mutable_step()->set_voltage(voltage);
  return impl_->call_observation();
}

RemoteObservation LliClient::observe() {
  impl_->request.mutable_observe();
  return impl_->call_observation();
}

void LliClient::release() {
  impl_->request.mutable_release();
  const auto& r = impl_->call();
  if (!r.has_released()) throw std::runtime_error("pendulum-lli: expected Released");
  impl_->holds_lease = false;
}

RemoteStats LliClient::stats() {
  impl_->request.mutable_stats_request();
  const auto& r = impl_->call();
  if (!r.has_stats()) throw std::runtime_error("pendulum-lli: expected Stats");
  const auto& s = r.stats();
  return {s.requests(), s.errors(), s.malformed(), s.oversized(), s.unsupported_version(),
          s.out_of_order(), s.ticks(), s.overruns(), s.watchdog_fired(), s.leases_granted(),
          s.leases_lost(), s.max_tick_latency_ns()};
}

std::string LliClient::request_raw(const std::string& bytes) {
  return impl_->round_trip_bytes(bytes, 0, false);
}

// ---- observer ----

struct LliObserver::Impl {
  explicit Impl(const std::string& endpoint) : context(1), socket(context, zmq::socket_type::sub) {
    socket.set(zmq::sockopt::linger, 0);
    socket.set(zmq::sockopt::subscribe, "");
    socket.connect(endpoint);
  }
  zmq::context_t context;
  zmq::socket_t socket;
  v1::Envelope envelope;
};

LliObserver::LliObserver(const std::string& endpoint) : impl_(std::make_unique<Impl>(endpoint)) {}
LliObserver::~LliObserver() = default;

std::optional<RemoteObservation> LliObserver::next(int timeout_ms) {
  std::vector<zmq::pollitem_t> items{{impl_->socket.handle(), 0, ZMQ_POLLIN, 0}};
  if (zmq::poll(items, std::chrono::milliseconds(timeout_ms)) == 0) return std::nullopt;
  zmq::message_t msg;
  if (!impl_->socket.recv(msg, zmq::recv_flags::dontwait)) return std::nullopt;
  if (!impl_->envelope.ParseFromArray(msg.data(), int(msg.size())) ||
      !impl_->envelope.has_observation())
    return std::nullopt;
  return convert(impl_->envelope.observation());
}

// ---- plant ----

RemotePlant::RemotePlant(const std::string& endpoint, int timeout_ms, std::uint64_t noise_seed)
    : client_(endpoint, timeout_ms, "pendulum-agent"), info_(client_.hello()),
      pending_seed_(noise_seed) {}

sim::State RemotePlant::reset(const sim::State& start) {
  last_ = start == sim::State{} ? client_.reset_from_rest(pending_seed_)
                                : client_.reset_to(start, pending_seed_);
  pending_seed_.reset();
  return last_.state;
}

sim::PlantStep RemotePlant::step(int action_index) {
  last_ = client_.step(action_index);
  return {last_.state, last_.applied_voltage};
}

}  // namespace pendulum::env
