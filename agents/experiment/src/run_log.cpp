#include "pendulum/experiment/run_log.hpp"

#include <fmt/format.h>
#include <sys/resource.h>
#include <unistd.h>

#include <chrono>
#include <csignal>
#include <stdexcept>

namespace pendulum::experiment {
namespace {

std::atomic<bool> g_stop{false};
extern "C" void on_stop_signal(int) { g_stop.store(true); }
struct sigaction g_previous_int {}, g_previous_term {};

}  // namespace

double monotonic_s() {
  return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
}

double process_cpu_s() {
  rusage u{};
  ::getrusage(RUSAGE_SELF, &u);
  return double(u.ru_utime.tv_sec + u.ru_stime.tv_sec) + 1e-6 * double(u.ru_utime.tv_usec + u.ru_stime.tv_usec);
}

std::string format_run_start(const RunStart& s) {
  return fmt::format("{} in {}{}: seed {}, {}, environment: {}{}", s.program, s.run_dir.string(),
                     s.resumed_at.empty() ? std::string() : ", resuming at " + s.resumed_at, s.seed, s.budget,
                     s.environment, s.details.empty() ? std::string() : "; " + s.details);
}

RunLog::RunLog(const std::filesystem::path& file, bool echo)
    : echo_(echo), tty_(::isatty(STDERR_FILENO) == 1) {
  file_ = std::fopen(file.c_str(), "a");
  if (!file_) throw std::runtime_error(file.string() + ": cannot open the log");
}

RunLog::~RunLog() {
  if (progress_shown_) std::fputs("\n", stderr);
  std::fclose(file_);
}

void RunLog::line(double wall_s, const std::string& text) {
  const std::string s = fmt::format("[{:9.2f} s] {}", wall_s, text);
  std::fprintf(file_, "%s\n", s.c_str());
  std::fflush(file_);
  if (echo_ || progress_shown_) std::fprintf(stderr, "%s%s", progress_shown_ ? "\r\033[K" : "", echo_ ? (s + "\n").c_str() : "");
  progress_shown_ = false;
}

void RunLog::progress(const std::string& text) {
  if (!tty_) return;
  std::fprintf(stderr, "\r\033[K%s", text.c_str());
  std::fflush(stderr);
  progress_shown_ = true;
}

StopSignal::StopSignal() {
  g_stop.store(false);
  struct sigaction sa {};
  sa.sa_handler = on_stop_signal;
  sigemptyset(&sa.sa_mask);
  ::sigaction(SIGINT, &sa, &g_previous_int);
  ::sigaction(SIGTERM, &sa, &g_previous_term);
}

StopSignal::~StopSignal() {
  ::sigaction(SIGINT, &g_previous_int, nullptr);
  ::sigaction(SIGTERM, &g_previous_term, nullptr);
}

const std::atomic<bool>& StopSignal::flag() const { return g_stop; }

}  // namespace pendulum::experiment
