#pragma once
// Last-resort motor stop for the ways a process can die without running destructors: fatal
// signals (SIGSEGV, SIGBUS, SIGILL, SIGFPE, SIGABRT, hence std::terminate) and exit(). Each hook
// must be async-signal-safe (an ioctl or a write on an fd opened beforehand). The handler runs the
// hooks, restores the default action and re-raises, so the crash is still reported as a crash.
// SIGTERM/SIGINT/SIGHUP/SIGQUIT are the daemon's (it deactivates the backend, whose deactivate()
// stops the motor); they are caught here only if their action is still the default when the first
// hook is registered, so a program that never installed a handler stops the motor too.
// systemd's ExecStopPost helper (pendulum-lli-safe-pins) covers SIGKILL and power-loss-free hangs.
namespace pendulum::lli::hw {

using SafeStopFn = void (*)(void* context) noexcept;

// Returns a handle for unregister_safe_stop, or -1 when the table (8 entries) is full. Installs
// the handlers on first use.
int register_safe_stop(SafeStopFn fn, void* context);
void unregister_safe_stop(int handle);
// Runs every registered hook now (what the handlers do); for tests and the atexit path.
void run_safe_stop_hooks() noexcept;

}  // namespace pendulum::lli::hw
