// Writes the fuzzer's seed corpus: valid programs (fuzz_input.hpp) of real pendulum.v1 requests
// covering every request type, both modes, lease contention, observe-only keys, ticks,
// disconnects and lease expiry, so that mutation starts from the daemon's deep paths.
//   make_corpus DIR
#include <cmath>
#include <filesystem>
#include <functional>
#include <fstream>
#include <iostream>
#include <string>
#include <vector>

#include "fuzz_input.hpp"
#include "pendulum/v1/lli.pb.h"

namespace v1 = pendulum::v1;
namespace fz = pendulum::lli::fuzz;

namespace {

std::uint64_t g_id[4] = {1, 1, 1, 1};

std::string env(int client, const std::function<void(v1::Envelope&)>& body) {
  v1::Envelope e;
  e.set_protocol_version(v1::PROTOCOL_VERSION_1);
  e.set_request_id(g_id[client]++);
  body(e);
  return fz::request(client, e.SerializeAsString());
}
std::string hello(int c) { return env(c, [](v1::Envelope& e) { e.mutable_hello()->set_client_name("seed"); }); }
std::string reset(int c, bool seed = false) {
  return env(c, [seed](v1::Envelope& e) {
    e.mutable_reset()->mutable_from_rest();
    if (seed) e.mutable_reset()->set_noise_seed(42);
  });
}
std::string reset_to(int c, double theta) {
  return env(c, [theta](v1::Envelope& e) {
    auto* s = e.mutable_reset()->mutable_state();
    s->set_x(0.1);
    s->set_theta(theta);
    s->set_thetadot(0.5);
  });
}
std::string step(int c, int a) { return env(c, [a](v1::Envelope& e) { e.mutable_step()->set_action_index(a); }); }
std::string volt(int c, double v) { return env(c, [v](v1::Envelope& e) { e.mutable_step()->set_voltage(v); }); }
std::string observe(int c) { return env(c, [](v1::Envelope& e) { e.mutable_observe(); }); }
std::string release(int c) { return env(c, [](v1::Envelope& e) { e.mutable_release(); }); }
std::string stats(int c) { return env(c, [](v1::Envelope& e) { e.mutable_stats_request(); }); }

}  // namespace

int main(int argc, char** argv) {
  if (argc != 2) {
    std::cerr << "usage: make_corpus DIR\n";
    return 2;
  }
  const std::filesystem::path dir = argv[1];
  std::filesystem::create_directories(dir);
  std::vector<std::pair<std::string, std::string>> seeds;
  auto add = [&](const std::string& name, const std::string& program) {
    seeds.emplace_back(name, program);
    for (auto& id : g_id) id = 1;
  };

  for (const bool rt : {false, true}) {
    const std::string m = rt ? "rt-" : "lockstep-";
    const std::string tick = rt ? fz::op(fz::kTick, 0, 0) : "";
    std::string episode = fz::header(rt) + hello(0) + reset(0, true);
    for (int k = 0; k < 12; ++k) episode += step(0, k % 3) + tick;
    episode += observe(0) + stats(0) + release(0);
    add(m + "episode", episode);
    add(m + "reset-to-state", fz::header(rt, true, 1, true) + reset_to(0, 3.0) + volt(0, 7.5) +
                                  tick + volt(0, -30.0) + tick + volt(0, NAN) + step(0, 5));
    add(m + "contention", fz::header(rt) + reset(0) + reset(1) + step(1, 2) + observe(1) +
                              step(0, 2) + tick + fz::op(fz::kDisconnect, 0) + reset(1) +
                              step(1, 0) + tick);
    add(m + "observe-only", fz::header(rt) + fz::request(2, hello(2).substr(3), true) +
                                fz::request(2, reset(2).substr(3), true) +
                                fz::request(2, observe(2).substr(3), true) + reset(3) + step(3, 2) +
                                tick);
    add(m + "lease-expiry", fz::header(rt) + reset(0) + step(0, 2) + tick +
                                fz::op(fz::kWait, 0, 100) + step(0, 2) + tick + reset(0) + step(0, 1));
    std::string flood = fz::header(rt, false, 3) + reset(0);
    for (int k = 0; k < 8; ++k) flood += volt(0, k - 4.0);  // 10x the tick rate: latest wins
    flood += tick + fz::op(fz::kTick, 0, 3) + fz::op(fz::kTick, 0, 1) + fz::op(fz::kMalformed);
    add(m + "flood", flood);
  }
  {
    v1::Envelope e;  // the error paths: bad version, out of order, reply bodies, empty
    std::string bad = fz::header(false);
    e.set_protocol_version(v1::PROTOCOL_VERSION_1);
    e.set_request_id(5);
    e.mutable_observe();
    bad += fz::request(0, e.SerializeAsString());
    e.set_request_id(3);
    bad += fz::request(0, e.SerializeAsString());  // out of order
    e.set_protocol_version(v1::ProtocolVersion(7));
    e.set_request_id(9);
    bad += fz::request(0, e.SerializeAsString());
    v1::Envelope r;
    r.set_protocol_version(v1::PROTOCOL_VERSION_1);
    r.set_request_id(10);
    r.mutable_observation()->set_applied_voltage(3);
    bad += fz::request(0, r.SerializeAsString());
    bad += fz::request(1, "") + fz::request(1, "\xff\xff\xff") + fz::op(fz::kMalformed);
    add("errors", bad);
  }
  for (const auto& [name, program] : seeds) {
    std::ofstream out(dir / name, std::ios::binary);
    out << program;
    if (!out) {
      std::cerr << "make_corpus: cannot write " << (dir / name).string() << "\n";
      return 1;
    }
  }
  std::cout << "make_corpus: " << seeds.size() << " seeds in " << dir.string() << "\n";
  return 0;
}
