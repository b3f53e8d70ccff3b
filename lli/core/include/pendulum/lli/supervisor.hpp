#pragma once
// What the service manager is told, in systemd's notification protocol (sd_notify(3)): READY=1,
// STATUS=..., WATCHDOG=1, EXTEND_TIMEOUT_USEC=..., STOPPING=1. The daemon's loop sends them itself
// (Daemon::set_supervisor), so WATCHDOG=1 proves that the loop progresses, whatever the backend.
// An interface so that tests see every message; SystemdNotifier talks to systemd.
#include <sys/socket.h>
#include <sys/un.h>

#include <cstdint>
#include <string_view>

namespace pendulum::lli {

class Supervisor {
 public:
  virtual ~Supervisor() = default;
  // One notification, e.g. "WATCHDOG=1" or "READY=1\nSTATUS=serving". Never blocks, never throws.
  virtual void notify(std::string_view message) noexcept = 0;
  // The service manager's watchdog period (systemd's WatchdogSec), 0 if there is none.
  virtual std::int64_t watchdog_ns() const noexcept = 0;
};

// $NOTIFY_SOCKET (a path, or @name for the abstract namespace) and $WATCHDOG_USEC (if
// $WATCHDOG_PID is unset or ours), as sd_notify(3) documents them. One datagram socket opened at
// construction; messages go out with MSG_DONTWAIT, so a busy service manager loses a message but
// never stalls the control loop, and nothing is allocated per message (libsystemd's sd_notify
// opens a socket per call and may block). Outside systemd every call does nothing.
class SystemdNotifier final : public Supervisor {
 public:
  SystemdNotifier();
  ~SystemdNotifier() override;
  SystemdNotifier(const SystemdNotifier&) = delete;
  SystemdNotifier& operator=(const SystemdNotifier&) = delete;
  bool enabled() const { return fd_ >= 0; }
  void notify(std::string_view message) noexcept override;
  std::int64_t watchdog_ns() const noexcept override { return watchdog_ns_; }
  std::uint64_t failed_sends() const { return failed_; }

 private:
  int fd_ = -1;
  sockaddr_un address_{};
  socklen_t address_length_ = 0;
  std::int64_t watchdog_ns_ = 0;
  std::uint64_t failed_ = 0;
};

}  // namespace pendulum::lli
