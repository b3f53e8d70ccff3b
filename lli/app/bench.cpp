// `pendulum-lli bench`: what a lockstep step costs over the wire, next to what it costs
// in-process and what a bare ZeroMQ round trip costs, so the protocol's overhead is visible.
#include "bench.hpp"

#include <fmt/core.h>
#include <spdlog/spdlog.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <thread>
#include <vector>

#include "pendulum/lli/server.hpp"
#include "pendulum/lli/twin.hpp"

namespace pendulum::lli {
namespace {

using steady = std::chrono::steady_clock;
constexpr int kWarmup = 1000;
constexpr int kEpisodeSteps = 800;

struct Summary {
  double median_us, p99_us, steps_per_s;
};

Summary summarise(std::vector<double>& ns, double wall_s) {
  std::sort(ns.begin(), ns.end());
  const auto at = [&](double q) { return ns[std::size_t(q * double(ns.size() - 1))] / 1e3; };
  return {at(0.5), at(0.99), double(ns.size()) / wall_s};
}

void print(const std::string& what, const Summary& s) {
  fmt::print("{:<44} median {:7.2f} us   p99 {:7.2f} us   {:9.0f} steps/s\n", what, s.median_us,
             s.p99_us, s.steps_per_s);
}

// The action sequence every case uses: deterministic, all three actions, swings the pendulum.
int action_at(int i) { return (i / 8) % 2 == 0 ? 2 : 0; }

Summary bench_in_process(int steps) {
  TwinBackend twin{TwinConfig{}};
  (void)twin.activate();
  ResetProgress progress;
  Sample reached;
  std::vector<double> ns;
  ns.reserve(std::size_t(steps));
  const auto start = steady::now();
  for (int i = 0; i < steps + kWarmup; ++i) {
    if (i % kEpisodeSteps == 0) (void)twin.start_reset(ResetRequest{}, progress, reached);
    const auto t0 = steady::now();
    twin.write(sim::action_sign(action_at(i)) * 12.0);
    (void)twin.read(Tick{});
    if (i >= kWarmup) ns.push_back(double((steady::now() - t0).count()));
  }
  return summarise(ns, std::chrono::duration<double>(steady::now() - start).count() *
                           double(steps) / double(steps + kWarmup));
}

std::string envelope_bytes(std::uint64_t id, int action, bool reset) {
  pendulum::v1::Envelope e;
  e.set_protocol_version(pendulum::v1::PROTOCOL_VERSION_1);
  e.set_request_id(id);
  if (reset) e.mutable_reset()->mutable_from_rest();
  else e.mutable_step()->set_action_index(action);
  return e.SerializeAsString();
}

Summary bench_handle(int steps) {
  DaemonConfig config;
  Daemon daemon(config, std::make_unique<TwinBackend>(TwinConfig{}));
  std::string reply;
  std::vector<double> ns;
  ns.reserve(std::size_t(steps));
  std::uint64_t id = 1;
  const auto start = steady::now();
  for (int i = 0; i < steps + kWarmup; ++i) {
    if (i % kEpisodeSteps == 0) daemon.handle("bench", envelope_bytes(id++, 1, true), 0, reply);
    const std::string request = envelope_bytes(id++, action_at(i), false);
    const auto t0 = steady::now();
    daemon.handle("bench", request, 0, reply);
    if (i >= kWarmup) ns.push_back(double((steady::now() - t0).count()));
  }
  return summarise(ns, std::chrono::duration<double>(steady::now() - start).count() *
                           double(steps) / double(steps + kWarmup));
}

// Round trips of a DEALER against `endpoint`; `reset_every` 0 sends opaque echo payloads.
Summary bench_client(zmq::context_t& ctx, const std::string& endpoint, int steps, bool protocol) {
  zmq::socket_t s(ctx, zmq::socket_type::dealer);
  s.set(zmq::sockopt::linger, 0);
  s.connect(endpoint);
  std::vector<double> ns;
  ns.reserve(std::size_t(steps));
  std::uint64_t id = 1;
  zmq::message_t reply;
  const auto round_trip = [&](const std::string& bytes) {
    s.send(zmq::buffer(bytes), zmq::send_flags::none);
    if (!s.recv(reply)) throw std::runtime_error("bench: no reply from " + endpoint);
  };
  const std::string echo(64, 'x');
  const auto start = steady::now();
  for (int i = 0; i < steps + kWarmup; ++i) {
    if (protocol && i % kEpisodeSteps == 0) round_trip(envelope_bytes(id++, 1, true));
    const std::string request = protocol ? envelope_bytes(id++, action_at(i), false) : echo;
    const auto t0 = steady::now();
    round_trip(request);
    if (i >= kWarmup) ns.push_back(double((steady::now() - t0).count()));
  }
  if (protocol) {
    pendulum::v1::Envelope e;
    if (!e.ParseFromArray(reply.data(), int(reply.size())) || !e.has_observation())
      throw std::runtime_error("bench: the daemon did not answer with observations");
  }
  return summarise(ns, std::chrono::duration<double>(steady::now() - start).count() *
                           double(steps) / double(steps + kWarmup));
}

// A bare ROUTER that echoes every message: the floor under any protocol.
void echo_server(zmq::socket_t& router, const std::atomic<bool>& stop) {
  std::vector<zmq::pollitem_t> items{{router.handle(), 0, ZMQ_POLLIN, 0}};
  while (!stop) {
    zmq::poll(items, std::chrono::milliseconds(50));
    zmq::message_t id, body;
    while (router.recv(id, zmq::recv_flags::dontwait)) {
      (void)router.recv(body);
      router.send(id, zmq::send_flags::sndmore);
      router.send(body, zmq::send_flags::none);
    }
  }
}

void bench_transport(zmq::context_t& ctx, const std::string& bind, int steps) {
  {
    zmq::socket_t router(ctx, zmq::socket_type::router);
    router.set(zmq::sockopt::linger, 0);
    router.bind(bind);
    const std::string endpoint = router.get(zmq::sockopt::last_endpoint);
    std::atomic<bool> stop{false};
    std::thread t([&] { echo_server(router, stop); });
    const Summary s = bench_client(ctx, endpoint, steps, false);
    stop = true;
    t.join();
    print("raw ZeroMQ DEALER/ROUTER echo, " + bind.substr(0, bind.find(':')), s);
  }
  {
    DaemonConfig dconfig;
    Daemon daemon(dconfig, std::make_unique<TwinBackend>(TwinConfig{}));
    ServerConfig sconfig;
    sconfig.control_endpoint = bind;
    sconfig.telemetry_endpoint = bind.rfind("ipc://", 0) == 0 ? bind + "-telemetry"
                                                              : "tcp://127.0.0.1:*";
    sconfig.stats_interval_s = 0;
    base::MonotonicClock clock;
    Server server(sconfig, daemon, clock, ctx);
    std::atomic<bool> stop{false};
    std::thread t([&] { server.run(stop); });
    const Summary s = bench_client(ctx, server.control_endpoint(), steps, true);
    stop = true;
    t.join();
    print("lockstep step via pendulum-lli, " + bind.substr(0, bind.find(':')), s);
  }
}

}  // namespace

int run_bench(const BenchOptions& options) {
  spdlog::set_level(spdlog::level::warn);
  zmq::context_t ctx(1);
  fmt::print("pendulum-lli bench: {} round trips per case (after {} warm-up), twin full model, "
             "U = 12 V\n", options.steps, kWarmup);
  if (!options.endpoint.empty()) {
    print("lockstep step via " + options.endpoint, bench_client(ctx, options.endpoint, options.steps, true));
    return 0;
  }
  print("in-process twin step (no protocol)", bench_in_process(options.steps));
  print("Daemon::handle step (decode+step+encode)", bench_handle(options.steps));
  bench_transport(ctx, "tcp://127.0.0.1:*", options.steps);
  bench_transport(ctx, "ipc:///tmp/pendulum-lli-bench-" + std::to_string(::getpid()), options.steps);
  return 0;
}

}  // namespace pendulum::lli
