#include "pendulum/env/lli_client.hpp"

#include <zmq.hpp>

#include <atomic>
#include <chrono>
#include <cerrno>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <sstream>

#include "pendulum/v1/lli.pb.h"

namespace pendulum::env {
namespace v1 = pendulum::v1;
namespace {

std::string trim(const std::string& s) {
  const auto b = s.find_first_not_of(" \t\r");
  if (b == std::string::npos) return "";
  return s.substr(b, s.find_last_not_of(" \t\r") - b + 1);
}

bool valid_key(const std::string& k) {
  std::uint8_t raw[32];
  return k.size() == 40 && zmq_z85_decode(raw, k.c_str()) != nullptr;
}

// A socket with CURVE set up, plus a monitor that turns a failed handshake into an error now
// rather than a timeout later.
struct SecureSocket {
  SecureSocket(zmq::context_t& context, zmq::socket_type type, const CurveKeys& curve)
      : socket(context, type), monitor(context, zmq::socket_type::pair) {
    socket.set(zmq::sockopt::linger, 0);
    if (curve.enabled()) {
      socket.set(zmq::sockopt::curve_serverkey, curve.server_public_key);
      socket.set(zmq::sockopt::curve_publickey, curve.public_key);
      socket.set(zmq::sockopt::curve_secretkey, curve.secret_key);
    }
    static std::atomic<unsigned> counter{0};
    const std::string address = "inproc://pendulum-lli-client-monitor-" + std::to_string(counter++);
    if (zmq_socket_monitor(socket.handle(), address.c_str(),
                           ZMQ_EVENT_HANDSHAKE_FAILED_AUTH | ZMQ_EVENT_HANDSHAKE_FAILED_PROTOCOL |
                               ZMQ_EVENT_HANDSHAKE_FAILED_NO_DETAIL) == 0)
      monitor.connect(address);
  }
  ~SecureSocket() { zmq_socket_monitor(socket.handle(), nullptr, 0); }
  // Throws LliError(-2, AUTH_FAILED) if a handshake failed since the last look.
  void check(const std::string& endpoint, bool curve) {
    zmq::message_t event, address;
    if (!monitor.recv(event, zmq::recv_flags::dontwait)) return;
    if (event.more()) (void)monitor.recv(address, zmq::recv_flags::dontwait);
    std::uint16_t id = 0;
    std::uint32_t value = 0;
    if (event.size() >= 6) {
      std::memcpy(&id, event.data(), 2);
      std::memcpy(&value, static_cast<const char*>(event.data()) + 2, 4);
    }
    const std::string hint =
        curve ? " (is our key in the daemon's controller_keys_file / observer_keys_file, and "
                "PENDULUM_LLI_SERVER_KEY the daemon's .pub?)"
              : " (the daemon may require CURVE: set PENDULUM_LLI_SERVER_KEY and "
                "PENDULUM_LLI_CLIENT_KEY)";
    if (id == ZMQ_EVENT_HANDSHAKE_FAILED_AUTH)
      throw LliError(-2, "AUTH_FAILED", "pendulum-lli at " + endpoint + " refused this client's "
                     "CURVE key (ZAP status " + std::to_string(value) + ")" + hint);
    throw LliError(-2, "AUTH_FAILED", "security handshake with pendulum-lli at " + endpoint +
                   " failed (CURVE on one side only, or a wrong server key)" + hint);
  }
  zmq::socket_t socket;
  zmq::socket_t monitor;
};

// A signal (Ctrl-C) during the wait is no error: the program's handler has recorded the stop
// request, which the caller acts on at its next step. The request is on its way and only the reply
// says whether the plant moved, so a reply is still awaited (the deadline still holds).
int poll_through_signals(std::vector<zmq::pollitem_t>& items, std::chrono::milliseconds timeout) {
  try {
    return zmq::poll(items, timeout);
  } catch (const zmq::error_t& e) {
    if (e.num() != EINTR) throw;
    for (auto& item : items) item.revents = 0;
    return -1;
  }
}

}  // namespace

sim::State to_state(const v1::State& s) { return {s.x(), s.xdot(), s.theta(), s.thetadot()}; }

std::optional<sim::Parameters> model_of(const v1::Info& info) {
  if (!info.has_model()) return std::nullopt;
  const v1::ModelParameters& m = info.model();
  const auto* descriptor = m.GetDescriptor();
  const auto* reflection = m.GetReflection();
  sim::Parameters p;
  p.model = sim::parse_model_kind(m.kind());
  // ModelParameters names its fields as docs/model.md and sim::parameter_names() do.
  for (const auto& name : sim::parameter_names()) {
    const auto* field = descriptor->FindFieldByName(name);
    if (!field || field->cpp_type() != google::protobuf::FieldDescriptor::CPPTYPE_DOUBLE)
      throw std::logic_error("pendulum.v1.ModelParameters has no double field '" + name + "'");
    sim::set_parameter(p, name, reflection->GetDouble(m, field));
  }
  return p;
}

std::string_view backend_name(const v1::Info& info) {
  return info.backend() == v1::BACKEND_KIND_RIG ? "rig" : "twin";
}

bool lockstep(const v1::Info& info) { return info.mode() == v1::MODE_LOCKSTEP; }

CurveKeys CurveKeys::from_files(const std::string& server_pub_file, const std::string& client_key_file) {
  CurveKeys k;
  {
    std::ifstream in(server_pub_file);
    if (!in) throw std::runtime_error(server_pub_file + ": cannot read the daemon's public key");
    for (std::string line; std::getline(in, line);) {
      std::istringstream words(trim(line));
      std::string key;
      words >> key;
      if (valid_key(key)) {
        k.server_public_key = key;
        break;
      }
    }
    if (k.server_public_key.empty())
      throw std::runtime_error(server_pub_file + ": no CURVE public key (40 Z85 characters) in it");
  }
  std::ifstream in(client_key_file);
  if (!in) throw std::runtime_error(client_key_file + ": cannot read this client's key pair");
  for (std::string line; std::getline(in, line);) {
    const auto eq = line.find('=');
    if (eq == std::string::npos) continue;
    const std::string name = trim(line.substr(0, eq)), value = trim(line.substr(eq + 1));
    if (name == "public") k.public_key = value;
    if (name == "secret") k.secret_key = value;
  }
  if (!valid_key(k.public_key) || !valid_key(k.secret_key))
    throw std::runtime_error(client_key_file + ": not a CURVE key pair file (pendulum-lli keygen "
                             "writes one: 'public = ...' and 'secret = ...')");
  return k;
}

CurveKeys CurveKeys::from_environment() {
  const char* server = std::getenv("PENDULUM_LLI_SERVER_KEY");
  const char* client = std::getenv("PENDULUM_LLI_CLIENT_KEY");
  const bool s = server && *server, c = client && *client;
  if (!s && !c) return {};
  if (s != c)
    throw std::runtime_error("CURVE: set both PENDULUM_LLI_SERVER_KEY (the daemon's .pub) and "
                             "PENDULUM_LLI_CLIENT_KEY (this client's .key), or neither");
  return from_files(server, client);
}

struct LliClient::Impl {
  Impl(const std::string& ep, int timeout, CurveKeys keys)
      : endpoint(ep), timeout_ms(timeout), curve(std::move(keys)), context(1) {
    open();
  }
  void open() {
    link = std::make_unique<SecureSocket>(context, zmq::socket_type::dealer, curve);
    link->socket.connect(endpoint);
  }
  std::string endpoint;
  int timeout_ms;
  CurveKeys curve;
  std::string name;
  zmq::context_t context;
  std::unique_ptr<SecureSocket> link;
  std::uint64_t request_id = 1;
  bool holds_lease = false;
  v1::Envelope request, reply;
  std::string buffer;

  std::string round_trip_bytes(const std::string& bytes, std::uint64_t expect_id, bool match_id) {
    zmq::socket_t& socket = link->socket;
    link->check(endpoint, curve.enabled());
    socket.send(zmq::buffer(bytes), zmq::send_flags::none);
    const auto deadline = std::chrono::steady_clock::now() + std::chrono::milliseconds(timeout_ms);
    for (;;) {
      const auto left = std::chrono::duration_cast<std::chrono::milliseconds>(
          deadline - std::chrono::steady_clock::now());
      std::vector<zmq::pollitem_t> items{{socket.handle(), 0, ZMQ_POLLIN, 0},
                                         {link->monitor.handle(), 0, ZMQ_POLLIN, 0}};
      if (left.count() <= 0 || poll_through_signals(items, left) == 0)
        throw LliError(-1, "TIMEOUT",
                       "no reply from pendulum-lli at " + endpoint + " within " +
                           std::to_string(timeout_ms) + " ms (is the daemon running?)");
      if (items[1].revents & ZMQ_POLLIN) link->check(endpoint, curve.enabled());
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

  const v1::Observation& call_observation() {
    const auto& r = call();
    if (!r.has_observation())
      throw std::runtime_error("pendulum-lli at " + endpoint + ": expected an Observation");
    return r.observation();
  }
};

LliClient::LliClient(const std::string& endpoint, int timeout_ms, std::string client_name,
                     CurveKeys curve)
    : impl_(std::make_unique<Impl>(endpoint, timeout_ms, std::move(curve))) {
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
bool LliClient::holds_lease() const { return impl_->holds_lease; }

void LliClient::reconnect() {
  impl_->link.reset();
  impl_->holds_lease = false;
  impl_->open();
}

v1::Info LliClient::hello() {
  impl_->request.mutable_hello()->set_client_name(impl_->name);
  const auto& r = impl_->call();
  if (!r.has_info()) throw std::runtime_error("pendulum-lli at " + impl_->endpoint + ": expected Info");
  return r.info();
}

const v1::Observation& LliClient::reset_from_rest(std::optional<std::uint64_t> noise_seed) {
  auto* r = impl_->request.mutable_reset();
  r->Clear();
  r->mutable_from_rest();
  if (noise_seed) r->set_noise_seed(*noise_seed);
  const auto& o = impl_->call_observation();
  impl_->holds_lease = true;
  return o;
}

const v1::Observation& LliClient::reset_to(const sim::State& start, std::optional<std::uint64_t> noise_seed) {
  auto* r = impl_->request.mutable_reset();
  r->Clear();
  auto* s = r->mutable_state();
  s->set_x(start.x);
  s->set_xdot(start.xdot);
  s->set_theta(start.theta);
  s->set_thetadot(start.thetadot);
  if (noise_seed) r->set_noise_seed(*noise_seed);
  const auto& o = impl_->call_observation();
  impl_->holds_lease = true;
  return o;
}

const v1::Observation& LliClient::step(int action_index) {
  impl_->request.mutable_step()->set_action_index(action_index);
  return impl_->call_observation();
}

const v1::Observation& LliClient::step_voltage(double voltage) {
  impl_->request.mutable_step()->set_voltage(voltage);
  return impl_->call_observation();
}

const v1::Observation& LliClient::observe() {
  impl_->request.mutable_observe();
  return impl_->call_observation();
}

void LliClient::release() {
  impl_->request.mutable_release();
  const auto& r = impl_->call();
  if (!r.has_released()) throw std::runtime_error("pendulum-lli: expected Released");
  impl_->holds_lease = false;
}

v1::Stats LliClient::stats() {
  impl_->request.mutable_stats_request();
  const auto& r = impl_->call();
  if (!r.has_stats()) throw std::runtime_error("pendulum-lli: expected Stats");
  return r.stats();
}

std::string LliClient::request_raw(const std::string& bytes) {
  return impl_->round_trip_bytes(bytes, 0, false);
}

// ---- observer ----

struct LliObserver::Impl {
  Impl(const std::string& ep, const CurveKeys& curve)
      : endpoint(ep), curve_on(curve.enabled()), context(1),
        link(context, zmq::socket_type::sub, curve) {
    link.socket.set(zmq::sockopt::subscribe, "");
    link.socket.connect(endpoint);
  }
  std::string endpoint;
  bool curve_on;
  zmq::context_t context;
  SecureSocket link;
  v1::Envelope envelope;
};

LliObserver::LliObserver(const std::string& endpoint, CurveKeys curve)
    : impl_(std::make_unique<Impl>(endpoint, curve)) {}
LliObserver::~LliObserver() = default;

const v1::Observation* LliObserver::next(int timeout_ms) {
  std::vector<zmq::pollitem_t> items{{impl_->link.socket.handle(), 0, ZMQ_POLLIN, 0},
                                     {impl_->link.monitor.handle(), 0, ZMQ_POLLIN, 0}};
  if (poll_through_signals(items, std::chrono::milliseconds(timeout_ms)) <= 0) return nullptr;
  if (items[1].revents & ZMQ_POLLIN) impl_->link.check(impl_->endpoint, impl_->curve_on);
  zmq::message_t msg;
  if (!impl_->link.socket.recv(msg, zmq::recv_flags::dontwait)) return nullptr;
  if (!impl_->envelope.ParseFromArray(msg.data(), int(msg.size())) ||
      !impl_->envelope.has_observation())
    return nullptr;
  return &impl_->envelope.observation();
}

// ---- plant ----

RemotePlant::RemotePlant(const std::string& endpoint, int timeout_ms, std::uint64_t noise_seed,
                         std::string client_name)
    : client_(endpoint, timeout_ms, std::move(client_name)),
      info_(std::make_unique<const v1::Info>(client_.hello())), dt_(info_->dt()),
      amplitude_(info_->amplitude()), pending_seed_(noise_seed) {}

RemotePlant::~RemotePlant() = default;

sim::State RemotePlant::reset(const sim::State& start) {
  const v1::Observation& o = start == sim::State{} ? client_.reset_from_rest(pending_seed_)
                                                   : client_.reset_to(start, pending_seed_);
  pending_seed_.reset();
  return to_state(o.state());
}

sim::PlantStep RemotePlant::step(int action_index) {
  const v1::Observation& o = client_.step(action_index);
  return {to_state(o.state()), o.applied_voltage()};
}

}  // namespace pendulum::env
