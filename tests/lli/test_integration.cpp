// The real pendulum-lli binary on loopback sockets, driven by the agents' client (agents/env).
#include <catch2/catch.hpp>
#include <zmq.hpp>

#include <cmath>
#include <cstdio>
#include <fstream>
#include <random>
#include <sstream>
#include <vector>

#include "daemon_process.hpp"
#include "pendulum/env/lli_client.hpp"
#include "pendulum/env/make_environment.hpp"
#include "pendulum/v1/lli.pb.h"

using namespace pendulum;
using pendulum::lli::testing::DaemonProcess;
namespace v1 = pendulum::v1;

namespace {

const std::string kSim = std::string(PENDULUM_SOURCE_ROOT) + "/config/lli-sim.yaml";
const std::string kRealTime = std::string(PENDULUM_SOURCE_ROOT) + "/config/lli-sim-rt.yaml";

// A deterministic swing-up-ish policy that reads the observation, so any difference in the
// observations would change the actions and show.
int policy(const sim::Observation& o) {
  if (o[0] > 0.1) return 0;  // keep the cart near the centre, so episodes run long
  if (o[0] < -0.1) return 2;
  return o[4] * o[2] > 0.0 ? 0 : 2;  // pump energy into the swing
}

}  // namespace

TEST_CASE("lli: a lockstep episode through the daemon equals the in-process twin bit for bit",
          "[integration]") {
  const std::string transport = GENERATE(as<std::string>{}, "tcp", "ipc");
  DaemonProcess daemon(kSim, {"--set", "twin.action_noise_percent=1"}, transport);
  env::EnvironmentSpec spec;
  spec.seed = 7;
  spec.action_noise_percent = 1.0;
  spec.task.measurement_noise_sigma_theta = 0.003;
  auto local = env::make_environment(spec);
  spec.endpoint = daemon.control;
  auto remote = env::make_environment(spec);
  CHECK(remote->plant().dt() == local->plant().dt());
  CHECK(remote->plant().amplitude() == 12.0);

  int steps = 0;
  for (int episode = 0; episode < 2; ++episode) {
    sim::Observation ol, orr;
    if (episode == 0) {
      ol = local->reset();
      orr = remote->reset();
    } else {  // the evaluation protocol's explicit start
      const sim::State start{0, 0, 10.0 * M_PI / 180.0, 0};
      ol = local->reset(start);
      orr = remote->reset(start);
    }
    REQUIRE(ol == orr);
    for (int i = 0; i < 400; ++i) {
      const int a = policy(ol);
      const auto tl = local->step(a);
      const auto tr = remote->step(a);
      INFO("episode " << episode << " step " << i);
      REQUIRE(tl.observation == tr.observation);
      REQUIRE(tl.reward == tr.reward);
      REQUIRE(tl.terminated == tr.terminated);
      REQUIRE(tl.truncated == tr.truncated);
      REQUIRE(tl.state == tr.state);
      REQUIRE(tl.applied_voltage == tr.applied_voltage);
      ol = tl.observation;
      ++steps;
      if (tl.terminated || tl.truncated) break;
    }
  }
  CHECK(steps == 800);  // both episodes ran their 400 steps: a long comparison, not a short one
  remote.reset();
  CHECK(daemon.stop() == 0);
}

TEST_CASE("lli: a second client is refused the lease and can observe", "[integration][lease]") {
  DaemonProcess daemon(kSim);
  env::LliClient a(daemon.control, 5000, "controller"), b(daemon.control, 5000, "observer");
  const auto info = a.hello();
  CHECK(env::lockstep(info));
  CHECK(env::backend_name(info) == "twin");
  CHECK(info.telemetry_endpoint() == daemon.telemetry);
  const auto model = env::model_of(info);
  REQUIRE(model);
  CHECK(model->U == 12.0);
  a.reset_from_rest();
  try {
    b.reset_from_rest();
    FAIL("the second client got the lease");
  } catch (const env::LliError& e) {
    CHECK(e.code_name() == "ERROR_CODE_BUSY");
    CHECK(std::string(e.what()).find("controller") != std::string::npos);
  }
  CHECK_THROWS_AS(b.step(2), env::LliError);
  CHECK(b.hello().lease_held_by_other());

  env::LliObserver observer(daemon.telemetry);
  // PUB/SUB joins asynchronously: step until the observer hears something.
  const v1::Observation* seen = nullptr;
  v1::Observation last;
  for (int i = 0; i < 200 && !seen; ++i) {
    last = a.step(2);
    seen = observer.next(20);
  }
  REQUIRE(seen);
  CHECK(seen->flags().lease_held());
  CHECK(b.observe().sequence() == last.sequence());
  a.release();
  CHECK_FALSE(b.hello().lease_held_by_other());
  b.reset_from_rest();
  CHECK(daemon.stop() == 0);
}

TEST_CASE("lli: random bytes, truncated envelopes, wrong versions and extra frames each get an error "
          "and the daemon keeps serving", "[integration][input]") {
  DaemonProcess daemon(kSim);
  env::LliClient client(daemon.control);
  const auto before = client.stats();
  std::mt19937_64 rng(3);
  std::uniform_int_distribution<int> len(1, 300), byte(0, 255);
  v1::Envelope reply;
  int errors = 0;
  for (int i = 0; i < 300; ++i) {
    std::string garbage(std::size_t(len(rng)), '\0');
    for (auto& c : garbage) c = char(byte(rng));
    REQUIRE(reply.ParseFromString(client.request_raw(garbage)));
    errors += reply.has_error();
  }
  CHECK(errors > 250);  // the rest decoded as some valid request and was answered as such
  v1::Envelope step;
  step.set_protocol_version(1);
  step.set_request_id(1'000'000);
  step.mutable_step()->set_action_index(2);
  const std::string bytes = step.SerializeAsString();
  for (std::size_t n = 1; n < bytes.size(); ++n) {
    REQUIRE(reply.ParseFromString(client.request_raw(bytes.substr(0, n))));
    REQUIRE(reply.has_error());
  }
  step.set_protocol_version(7);
  step.set_request_id(2'000'000);
  REQUIRE(reply.ParseFromString(client.request_raw(step.SerializeAsString())));
  CHECK(reply.error().code() == v1::ERROR_CODE_UNSUPPORTED_VERSION);
  REQUIRE(reply.ParseFromString(client.request_raw(std::string(5000, 'x'))));
  CHECK(reply.error().code() == v1::ERROR_CODE_OVERSIZED);
  {
    zmq::context_t ctx;
    zmq::socket_t raw(ctx, zmq::socket_type::dealer);
    raw.set(zmq::sockopt::linger, 0);
    raw.connect(daemon.control);
    raw.send(zmq::str_buffer("a"), zmq::send_flags::sndmore);
    raw.send(zmq::str_buffer("b"), zmq::send_flags::sndmore);
    raw.send(zmq::str_buffer("c"), zmq::send_flags::none);
    zmq::message_t m;
    std::vector<zmq::pollitem_t> items{{raw.handle(), 0, ZMQ_POLLIN, 0}};
    REQUIRE(zmq::poll(items, std::chrono::milliseconds(5000)) == 1);
    REQUIRE(raw.recv(m));
    REQUIRE(reply.ParseFromArray(m.data(), int(m.size())));
    CHECK(reply.error().code() == v1::ERROR_CODE_MALFORMED);
  }
  // Our client's own ids were overtaken by the raw ones above; a fresh connection is clean.
  env::LliClient fresh(daemon.control);
  const auto after = fresh.stats();
  CHECK(after.malformed() > before.malformed());
  CHECK(after.unsupported_version() == before.unsupported_version() + 1);
  CHECK(after.oversized() == before.oversized() + 1);
  fresh.reset_from_rest();
  CHECK(fresh.step(2).applied_voltage() == 12.0);
  CHECK(daemon.running());
  CHECK(daemon.stop() == 0);
}

TEST_CASE("lli: real time: one observation per dt, and the watchdog zeroes a command after the "
          "configured ticks", "[integration][realtime]") {
  // A long lease timeout: on a loaded machine the 1 s default may expire while we watch the
  // telemetry, and release() below would then fail for a reason this test is not about.
  DaemonProcess daemon(kRealTime, {"--set", "watchdog.ticks=3", "--set", "twin.action_delay_s=0",
                                   "--set", "lease.timeout_ms=30000"});
  env::LliObserver observer(daemon.telemetry);
  env::LliClient client(daemon.control, 5000, "rt-client");
  const auto info = client.hello();
  CHECK_FALSE(env::lockstep(info));
  CHECK(info.watchdog_ticks() == 3);
  REQUIRE(observer.next(5000));  // subscribed
  client.reset_from_rest();
  const v1::Observation applied = client.step(2);  // answered at the tick that applies it
  CHECK(applied.applied_voltage() == 12.0);
  std::vector<v1::Observation> seen;
  while (seen.empty() || seen.back().sequence() < applied.sequence() + 8) {
    const auto* o = observer.next(5000);
    REQUIRE(o);
    if (o->sequence() >= applied.sequence()) seen.push_back(*o);
  }
  for (const auto& o : seen) {
    INFO("sequence " << o.sequence() << " (command first applied at " << applied.sequence() << ")");
    if (o.sequence() < applied.sequence() + 3) {
      CHECK(o.applied_voltage() == 12.0);
      CHECK_FALSE(o.flags().watchdog_fired());
    } else {
      CHECK(o.applied_voltage() == 0.0);
      CHECK(o.flags().watchdog_fired());
    }
  }
  // The period, from the daemon's own timestamps (averaged: the machine may be busy).
  const auto& first = seen.front();
  const auto& last = seen.back();
  const double period_s = double(last.timestamp_ns() - first.timestamp_ns()) * 1e-9 /
                          double(last.sequence() - first.sequence());
  CHECK(period_s == Approx(info.dt()).epsilon(0.2));

  // A REQ client (empty delimiter frame) gets its real-time step answered at the tick too.
  client.release();
  zmq::context_t ctx;
  zmq::socket_t req(ctx, zmq::socket_type::req);
  req.set(zmq::sockopt::linger, 0);
  req.set(zmq::sockopt::rcvtimeo, 5000);
  req.connect(daemon.control);
  v1::Envelope e, r;
  e.set_protocol_version(1);
  e.set_request_id(1);
  e.mutable_reset()->mutable_from_rest();
  req.send(zmq::buffer(e.SerializeAsString()));
  zmq::message_t m;
  REQUIRE(req.recv(m));
  REQUIRE(r.ParseFromArray(m.data(), int(m.size())));
  REQUIRE(r.has_observation());
  e.set_request_id(2);
  e.mutable_step()->set_action_index(0);
  req.send(zmq::buffer(e.SerializeAsString()));
  REQUIRE(req.recv(m));
  REQUIRE(r.ParseFromArray(m.data(), int(m.size())));
  REQUIRE(r.has_observation());
  CHECK(r.request_id() == 2);
  CHECK(r.observation().applied_voltage() == -12.0);
  CHECK(daemon.stop() == 0);
}

TEST_CASE("lli: a client killed mid-episode leaves the daemon running at 0 V, and a new client takes "
          "the lease", "[integration][realtime][lease]") {
  // A lease timeout far beyond the test: only the disconnect can end the lease in time.
  DaemonProcess daemon(kRealTime, {"--set", "lease.timeout_ms=600000"});
  const pid_t child = ::fork();
  REQUIRE(child >= 0);
  if (child == 0) {
    try {
      env::LliClient controller(daemon.control, 5000, "doomed");
      controller.reset_from_rest();
      for (;;) controller.step(2);
    } catch (...) {
    }
    ::_exit(3);
  }
  env::LliObserver observer(daemon.telemetry);
  bool driven = false;
  for (int i = 0; i < 200 && !driven; ++i) {
    const auto o = observer.next(1000);
    driven = o && o->flags().lease_held() && o->applied_voltage() != 0.0;
  }
  REQUIRE(driven);
  ::kill(child, SIGKILL);
  ::waitpid(child, nullptr, 0);
  bool released = false;
  for (int i = 0; i < 100 && !released; ++i) {  // 100 ticks = 5 s
    const auto o = observer.next(1000);
    released = o && !o->flags().lease_held() && o->applied_voltage() == 0.0;
  }
  CHECK(released);
  CHECK(daemon.running());
  env::LliClient next(daemon.control, 5000, "successor");
  next.reset_from_rest();
  CHECK(next.stats().leases_lost() >= 1);
  CHECK(daemon.stop() == 0);
}

TEST_CASE("lli: pendulum-lli refuses a bad config naming the key, and exits with 2", "[integration][config]") {
  const std::string file = (std::filesystem::temp_directory_path() /
                            ("lli-bad-config-" + std::to_string(::getpid()) + ".yaml")).string();
  std::ofstream(file) << "mode: lockstep\nwatchdog: {tick: 3}\n";
  FILE* p = ::popen((std::string(PENDULUM_LLI_BIN) + " --config " + file + " 2>&1").c_str(), "r");
  REQUIRE(p);
  std::string out;
  char buf[256];
  while (std::fgets(buf, sizeof buf, p)) out += buf;
  const int status = ::pclose(p);
  CHECK(WEXITSTATUS(status) == 2);
  CHECK(out.find("lli-bad-config-") != std::string::npos);
  CHECK(out.find("'watchdog.tick'") != std::string::npos);
}

TEST_CASE("lli: the daemon's Info carries every parameter of its twin's model, read back by name",
          "[integration]") {
  // Each parameter 10 % off its default (dt stays: it is the control period), so that a parameter
  // the daemon did not send, or the client did not read, shows as the default.
  const sim::Parameters defaults{};
  sim::Parameters expected = defaults;
  std::vector<std::string> sets;
  for (const auto& name : sim::parameter_names()) {
    if (name == "dt") continue;
    sim::set_parameter(expected, name, 0.9 * sim::get_parameter(defaults, name));
    std::ostringstream value;
    value.precision(17);
    value << sim::get_parameter(expected, name);
    sets.insert(sets.end(), {"--set", "twin.model." + name + "=" + value.str()});
  }
  DaemonProcess daemon(kSim, sets);
  env::LliClient client(daemon.control);
  const auto model = env::model_of(client.hello());
  REQUIRE(model);
  CHECK(model->model == expected.model);
  for (const auto& name : sim::parameter_names()) {
    INFO(name);
    CHECK(sim::get_parameter(*model, name) == sim::get_parameter(expected, name));
  }
  CHECK(daemon.stop() == 0);
}
