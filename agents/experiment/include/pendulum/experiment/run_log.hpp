#pragma once
// What a training program needs besides its algorithm: the run log, the terminal progress line,
// the stop request (SIGINT/SIGTERM), and the clocks.
#include <atomic>
#include <cstdio>
#include <filesystem>
#include <string>

namespace pendulum::experiment {

// Monotonic wall seconds (steady_clock) and this process's CPU seconds (user + system).
double monotonic_s();
double process_cpu_s();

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
