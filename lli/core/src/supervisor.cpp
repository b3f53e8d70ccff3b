#include "pendulum/lli/supervisor.hpp"

#include <unistd.h>

#include <cerrno>
#include <cstddef>
#include <cstdlib>
#include <cstring>
#include <string>

namespace pendulum::lli {

SystemdNotifier::SystemdNotifier() {
  const char* path = std::getenv("NOTIFY_SOCKET");
  if (!path || !*path) return;
  const std::size_t n = std::strlen(path);
  if ((path[0] != '/' && path[0] != '@') || n >= sizeof(address_.sun_path)) return;
  address_.sun_family = AF_UNIX;
  std::memcpy(address_.sun_path, path, n);
  if (path[0] == '@') address_.sun_path[0] = '\0';  // the abstract namespace
  address_length_ = socklen_t(offsetof(sockaddr_un, sun_path) + n);
  fd_ = ::socket(AF_UNIX, SOCK_DGRAM | SOCK_CLOEXEC | SOCK_NONBLOCK, 0);
  if (fd_ < 0) return;
  const char* usec = std::getenv("WATCHDOG_USEC");
  const char* pid = std::getenv("WATCHDOG_PID");
  if (usec && *usec && (!pid || !*pid || std::strtol(pid, nullptr, 10) == long(::getpid()))) {
    const long long us = std::strtoll(usec, nullptr, 10);
    if (us > 0) watchdog_ns_ = std::int64_t(us) * 1000;
  }
}

SystemdNotifier::~SystemdNotifier() {
  if (fd_ >= 0) ::close(fd_);
}

void SystemdNotifier::notify(std::string_view message) noexcept {
  if (fd_ < 0) return;
  const ssize_t sent = ::sendto(fd_, message.data(), message.size(), MSG_DONTWAIT | MSG_NOSIGNAL,
                                reinterpret_cast<const sockaddr*>(&address_), address_length_);
  if (sent != ssize_t(message.size())) ++failed_;
}

}  // namespace pendulum::lli
