// The daemon's settings: the shipped files parse; unknown keys and bad values are refused with
// the file and the key named; command-line overrides apply.
#include <catch2/catch.hpp>

#include <filesystem>
#include <fstream>
#include <unistd.h>

#include "pendulum/lli/server.hpp"

using namespace pendulum::lli;

namespace {
Settings read(const std::string& yaml, std::vector<std::string> overrides = {}) {
  const std::string file = (std::filesystem::temp_directory_path() /
                            ("lli-test-settings-" + std::to_string(::getpid()) + ".yaml")).string();
  std::ofstream(file) << yaml;
  return read_settings(load_config_file(file, overrides), file);
}
}  // namespace

TEST_CASE("lli: the shipped lli configs parse", "[config]") {
  for (const char* name : {"lli-sim.yaml", "lli-sim-rt.yaml"}) {
    const std::string file = std::string(PENDULUM_SOURCE_ROOT) + "/config/" + name;
    INFO(file);
    const Settings s = read_settings(load_config_file(file), file);
    CHECK(s.backend == "twin");
    CHECK(s.server.control_endpoint.rfind("tcp://127.0.0.1:", 0) == 0);  // loopback by default
    CHECK(s.server.telemetry_endpoint.rfind("tcp://127.0.0.1:", 0) == 0);
    CHECK(s.daemon.watchdog_ticks == 2);
  }
}

TEST_CASE("lli: defaults: loopback, lockstep, twin, watchdog 2", "[config]") {
  const Settings s = read("{}");
  CHECK(s.daemon.mode == Mode::lockstep);
  CHECK(s.server.control_endpoint == "tcp://127.0.0.1:10010");
  CHECK(s.daemon.watchdog_ticks == 2);
}

TEST_CASE("lli: unknown keys and bad values are refused, naming file and key", "[config]") {
  CHECK_THROWS_WITH(read("modee: lockstep"),
                    Catch::Contains("lli-test-settings-") && Catch::Contains("'modee'"));
  CHECK_THROWS_WITH(read("control: {endpont: x}"), Catch::Contains("'control.endpont'"));
  CHECK_THROWS_WITH(read("mode: fast"), Catch::Contains("'mode'"));
  CHECK_THROWS_WITH(read("watchdog: {ticks: 0}"), Catch::Contains("'watchdog.ticks'"));
  CHECK_THROWS_WITH(read("lease: {timeout_ms: abc}"), Catch::Contains("'lease.timeout_ms'") && Catch::Contains("wrong type"));
  CHECK_THROWS_WITH(read("backend: fpga"), Catch::Contains("'backend'"));
  CHECK_THROWS_WITH(read("soft_limit_m: -1"), Catch::Contains("'soft_limit_m'"));
  CHECK_THROWS_WITH(read("log: {level: loud}"), Catch::Contains("'log.level'"));
  CHECK_THROWS_WITH(read("[1, 2]"), Catch::Contains("mapping"));
  CHECK_THROWS_WITH(read_settings(load_config_file("no-such-file.yaml"), "no-such-file.yaml"),
                    Catch::Contains("no-such-file.yaml"));
}

TEST_CASE("lli: overrides replace values and are checked like the file", "[config]") {
  const Settings s = read("mode: lockstep", {"mode=real_time", "watchdog.ticks=3",
                                             "control.endpoint=ipc:///tmp/x"});
  CHECK(s.daemon.mode == Mode::real_time);
  CHECK(s.daemon.watchdog_ticks == 3);
  CHECK(s.server.control_endpoint == "ipc:///tmp/x");
  CHECK_THROWS_WITH(read("{}", {"watchdog.tiks=3"}), Catch::Contains("'watchdog.tiks'"));
  CHECK_THROWS_WITH(read("{}", {"novalue"}), Catch::Contains("key.path=value"));
}
