// A full episode through the real pendulum-lli binary on the simulated rig, with the agents'
// remote environment as the client: protocol, daemon, rig backend, encoders and physics at once.
#include <catch2/catch.hpp>

#include <fcntl.h>
#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cmath>
#include <fstream>
#include <string>
#include <thread>

#include "../emulation.hpp"
#include "pendulum/env/make_environment.hpp"
#include "temp_dir.hpp"

extern char** environ;

namespace {

struct Daemon {
  pid_t pid = -1;
  std::string control;
  Daemon(const std::string& config, const std::filesystem::path& ready) {
    std::vector<std::string> args{PENDULUM_LLI_BINARY, "--config", config,
                                  "--control", "tcp://127.0.0.1:*", "--telemetry", "tcp://127.0.0.1:*",
                                  "--ready-file", ready.string(), "--log-level", "warn"};
    std::vector<char*> argv;
    for (auto& a : args) argv.push_back(a.data());
    argv.push_back(nullptr);
    REQUIRE(posix_spawn(&pid, argv[0], nullptr, nullptr, argv.data(), environ) == 0);
    // 15 s for homing on the simulated rig (times PENDULUM_TIME_SCALE under an emulator).
    const auto deadline = std::chrono::steady_clock::now() + pendulum::testing::scaled(std::chrono::seconds(15));
    while (!std::filesystem::exists(ready) && std::chrono::steady_clock::now() < deadline)
      std::this_thread::sleep_for(std::chrono::milliseconds(50));
    REQUIRE(std::filesystem::exists(ready));
    std::ifstream in(ready);
    for (std::string line; std::getline(in, line);)
      if (line.rfind("control_endpoint=", 0) == 0) control = line.substr(17);
    REQUIRE_FALSE(control.empty());
  }
  int stop() {
    int status = 0;
    if (pid > 0) {
      kill(pid, SIGTERM);
      waitpid(pid, &status, 0);
      pid = -1;
    }
    return status;
  }
  ~Daemon() { stop(); }
};

}  // namespace

TEST_CASE("rig: daemon: a bang-bang episode and a reset from rest on the simulated rig", "[rig][daemon]") {
  TempDir tmp;
  Daemon d(std::string(PENDULUM_SOURCE_ROOT) + "/config/lli-rig-sim.yaml", tmp.path / "ready");
  pendulum::env::EnvironmentSpec spec;
  spec.endpoint = d.control;
  spec.timeout_ms = int(20000 * pendulum::testing::time_scale());  // the reset waits for the swing to settle
  auto env = pendulum::env::make_environment(spec);
  REQUIRE(env->plant().amplitude() == Approx(7.1));

  auto obs = env->reset();  // (x, xdot, cos, sin, thetadot): at rest, centred
  CHECK(std::fabs(obs[0]) < 0.02);
  CHECK(obs[2] > 0.99);
  int steps = 0;
  double max_height = -1.0;  // -cos(theta): 1 upright
  bool ended = false;
  while (!ended && steps < 800) {
    // Bang-bang energy pumping: push against the swing's horizontal velocity; stay central.
    const double cos_t = obs[2], thetadot = obs[4];
    int a = thetadot * cos_t > 0 ? 0 : 2;
    if (std::fabs(obs[0]) > 0.25) a = obs[0] > 0 ? 0 : 2;
    const auto tr = env->step(a);
    obs = tr.observation;
    max_height = std::fmax(max_height, -obs[2]);
    ended = tr.terminated || tr.truncated;
    ++steps;
    CHECK(std::fabs(tr.applied_voltage) <= 7.1 + 1e-9);
  }
  CHECK(steps == 800);
  // This crude policy pumps the swing to about 65 degrees (a limit cycle at 7.1 V with one step of
  // delay); past 45 degrees shows the commands and the encoder path work end to end.
  CHECK(max_height > -std::cos(M_PI / 4));
  // The rig's reset: back to the middle and wait until the pendulum hangs still.
  obs = env->reset();
  CHECK(std::fabs(obs[0]) < 0.02);
  CHECK(obs[2] > 0.995);
  CHECK(std::fabs(obs[4]) < 0.2);
  const int status = d.stop();
  CHECK(WIFEXITED(status));
  CHECK(WEXITSTATUS(status) == 0);
}

TEST_CASE("rig: daemon: bad rig configuration names the file and key", "[rig][daemon]") {
  TempDir tmp;
  const auto cfg = tmp.path / "bad.yaml";
  std::ofstream(cfg) << "backend: rig\nmode: lockstep\nrig:\n  hardware: simulated\n  homing:\n    hold: 3\n";
  std::vector<std::string> args{PENDULUM_LLI_BINARY, "--config", cfg.string()};
  std::vector<char*> argv;
  for (auto& a : args) argv.push_back(a.data());
  argv.push_back(nullptr);
  const auto err = tmp.path / "err.txt";
  posix_spawn_file_actions_t fa;
  posix_spawn_file_actions_init(&fa);
  posix_spawn_file_actions_addopen(&fa, 2, err.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
  pid_t pid;
  REQUIRE(posix_spawn(&pid, argv[0], &fa, nullptr, argv.data(), environ) == 0);
  int status = 0;
  waitpid(pid, &status, 0);
  posix_spawn_file_actions_destroy(&fa);
  CHECK(WIFEXITED(status));
  CHECK(WEXITSTATUS(status) == 2);
  const std::string text = slurp(err);
  CHECK_THAT(text, Catch::Contains("bad.yaml") && Catch::Contains("rig.homing.hold"));
}
