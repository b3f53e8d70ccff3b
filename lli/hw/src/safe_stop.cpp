#include "pendulum/lli/hw/safe_stop.hpp"

#include <csignal>
#include <cstdlib>
#include <mutex>

namespace pendulum::lli::hw {
namespace {

struct Hook {
  SafeStopFn fn = nullptr;
  void* context = nullptr;
};
constexpr int kMaxHooks = 8;
// Written under the mutex, read lock-free by the handlers: a signal can arrive at any time, and
// a function pointer write is a single store on every platform we build for.
Hook g_hooks[kMaxHooks];
volatile std::sig_atomic_t g_running = 0;
std::mutex g_mutex;
bool g_installed = false;

constexpr int kFatalSignals[] = {SIGSEGV, SIGBUS, SIGILL, SIGFPE, SIGABRT};
// Termination signals are the daemon's to handle; they are only caught here while nobody else
// does, so that a program without a handler still stops the motor before it dies.
constexpr int kTerminationSignals[] = {SIGTERM, SIGINT, SIGHUP, SIGQUIT};

void handler(int sig) {
  run_safe_stop_hooks();
  std::signal(sig, SIG_DFL);
  std::raise(sig);
}

void at_exit() { run_safe_stop_hooks(); }

void install(bool with_atexit) {
  for (int sig : kFatalSignals) {
    struct sigaction sa{};
    sa.sa_handler = handler;
    sigemptyset(&sa.sa_mask);
    sa.sa_flags = SA_RESETHAND | SA_NODEFER;
    sigaction(sig, &sa, nullptr);
  }
  for (int sig : kTerminationSignals) {
    struct sigaction old{};
    if (sigaction(sig, nullptr, &old) != 0 || old.sa_handler != SIG_DFL) continue;
    struct sigaction sa{};
    sa.sa_handler = handler;
    sigemptyset(&sa.sa_mask);
    sa.sa_flags = SA_RESETHAND;
    sigaction(sig, &sa, nullptr);
  }
  if (with_atexit) std::atexit(at_exit);
}

}  // namespace

int register_safe_stop(SafeStopFn fn, void* context) {
  std::lock_guard lock(g_mutex);
  // Again on every registration: a handler someone installed in between (a test framework) must
  // not hide ours. atexit only once.
  install(!g_installed);
  g_installed = true;
  for (int i = 0; i < kMaxHooks; ++i) {
    if (g_hooks[i].fn == nullptr) {
      g_hooks[i].context = context;
      g_hooks[i].fn = fn;
      return i;
    }
  }
  return -1;
}

void unregister_safe_stop(int handle) {
  if (handle < 0 || handle >= kMaxHooks) return;
  std::lock_guard lock(g_mutex);
  g_hooks[handle].fn = nullptr;
  g_hooks[handle].context = nullptr;
}

void run_safe_stop_hooks() noexcept {
  if (g_running) return;  // a hook that faults must not recurse
  g_running = 1;
  for (const Hook& h : g_hooks) {
    const SafeStopFn fn = h.fn;
    if (fn) fn(h.context);
  }
  g_running = 0;
}

}  // namespace pendulum::lli::hw
