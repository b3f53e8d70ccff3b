#pragma once
// Runs the real pendulum-lli binary on free loopback ports (port '*', read back from its ready
// file) for integration tests.
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <filesystem>
#include <fstream>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

#include "../emulation.hpp"

namespace pendulum::lli::testing {

class DaemonProcess {
 public:
  DaemonProcess(const std::string& config, std::vector<std::string> extra = {},
                const std::string& transport = "tcp") {
    static int counter = 0;
    const auto dir = std::filesystem::temp_directory_path();
    const std::string tag = std::to_string(::getpid()) + "-" + std::to_string(counter++);
    ready_ = (dir / ("pendulum-lli-test-ready-" + tag)).string();
    std::filesystem::remove(ready_);
    std::vector<std::string> args{PENDULUM_LLI_BIN, "--config", config, "--ready-file", ready_,
                                  "--log-level", "warn"};
    if (transport == "tcp") {
      args.insert(args.end(), {"--control", "tcp://127.0.0.1:*", "--telemetry", "tcp://127.0.0.1:*"});
    } else if (transport.rfind("tcp://127.0.0.1:", 0) == 0) {
      // A fixed port (restart tests): telemetry on the next port.
      const int port = std::stoi(transport.substr(16));
      args.insert(args.end(), {"--control", transport, "--telemetry",
                               "tcp://127.0.0.1:" + std::to_string(port + 1)});
    } else {
      const std::string base = "ipc://" + (dir / ("pendulum-lli-test-" + tag)).string();
      args.insert(args.end(), {"--control", base + "-control", "--telemetry", base + "-telemetry"});
    }
    args.insert(args.end(), extra.begin(), extra.end());
    pid_ = ::fork();
    if (pid_ < 0) throw std::runtime_error("fork failed");
    if (pid_ == 0) {
      std::vector<char*> argv;
      for (auto& a : args) argv.push_back(a.data());
      argv.push_back(nullptr);
      ::execv(argv[0], argv.data());
      ::_exit(127);
    }
    const auto deadline = std::chrono::steady_clock::now() + pendulum::testing::scaled(std::chrono::seconds(20));
    while (!std::filesystem::exists(ready_)) {
      if (!running()) throw std::runtime_error("pendulum-lli exited during start-up");
      if (std::chrono::steady_clock::now() > deadline)
        throw std::runtime_error("pendulum-lli did not become ready");
      std::this_thread::sleep_for(std::chrono::milliseconds(10));
    }
    std::ifstream in(ready_);
    for (std::string line; std::getline(in, line);) {
      const auto eq = line.find('=');
      if (line.substr(0, eq) == "control_endpoint") control = line.substr(eq + 1);
      if (line.substr(0, eq) == "telemetry_endpoint") telemetry = line.substr(eq + 1);
    }
  }
  ~DaemonProcess() {
    if (pid_ > 0 && running()) {
      ::kill(pid_, SIGKILL);
      ::waitpid(pid_, nullptr, 0);
    }
    std::filesystem::remove(ready_);
  }
  bool running() {
    if (exited_) return false;
    int status = 0;
    if (::waitpid(pid_, &status, WNOHANG) == pid_) {
      exited_ = true;
      status_ = status;
      return false;
    }
    return true;
  }
  // SIGTERM, then the exit code (-1 if it had to be killed or died of a signal).
  int stop() {
    if (running()) {
      ::kill(pid_, SIGTERM);
      const auto deadline = std::chrono::steady_clock::now() + pendulum::testing::scaled(std::chrono::seconds(10));
      while (running() && std::chrono::steady_clock::now() < deadline)
        std::this_thread::sleep_for(std::chrono::milliseconds(5));
      if (running()) {
        ::kill(pid_, SIGKILL);
        ::waitpid(pid_, nullptr, 0);
        exited_ = true;
        return -1;
      }
    }
    return WIFEXITED(status_) ? WEXITSTATUS(status_) : -1;
  }

  std::string control, telemetry;

 private:
  pid_t pid_ = -1;
  bool exited_ = false;
  int status_ = 0;
  std::string ready_;
};

}  // namespace pendulum::lli::testing
