#pragma once
// What a training program needs besides its algorithm: the run log, the terminal progress line,
// the stop request (SIGINT/SIGTERM), and the clocks.
#include <atomic>
#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <string>

namespace pendulum::experiment {

// Monotonic wall seconds (steady_clock) and this process's CPU seconds (user + system).
double monotonic_s();
double process_cpu_s();

// What a run's log starts with, alike for every agent:
//   pendulum-dqn train in runs/a: seed 1, 100000 steps, environment: local twin; batch 64, ...
//   pendulum-qlearn train in runs/b, resuming at episode 30, step 24000: seed 1, 500 episodes, ...
struct RunStart {
  std::string program;             // e.g. "pendulum-dqn train"
  std::filesystem::path run_dir;
  std::string resumed_at;          // empty for a new run, else where it continues ("step 1500")
  std::uint64_t seed = 0;
  std::string budget;              // "100000 steps", "500 episodes or 400000 steps"
  std::string environment;         // env::Environment::description() or the like
  std::string details;             // the algorithm's own settings; may be empty
};
std::string format_run_start(const RunStart& s);

// train.log plus stderr: every line is stamped with the run's wall time; the terminal progress
// line (shown only when stderr is a terminal) is erased before a log line and redrawn by the next
// progress() call.
class RunLog {
 public:
  explicit RunLog(const std::filesystem::path& file, bool echo = true);
  ~RunLog();
  RunLog(const RunLog&) = delete;
  RunLog& operator=(const RunLog&) = delete;
  void line(double wall_s, const std::string& text);
  void start(double wall_s, const RunStart& s) { line(wall_s, format_run_start(s)); }
  void progress(const std::string& text);  // no-op unless stderr is a terminal
  bool terminal() const { return tty_; }

 private:
  std::FILE* file_ = nullptr;
  bool echo_, tty_;
  bool progress_shown_ = false;
};

// SIGINT and SIGTERM set one flag (sigaction, no SA_RESTART needed: the loops poll it); the
// previous handlers come back when the guard goes. One guard at a time per process.
class StopSignal {
 public:
  StopSignal();
  ~StopSignal();
  StopSignal(const StopSignal&) = delete;
  StopSignal& operator=(const StopSignal&) = delete;
  const std::atomic<bool>& flag() const;
  bool requested() const { return flag().load(std::memory_order_relaxed); }
};

}  // namespace pendulum::experiment
