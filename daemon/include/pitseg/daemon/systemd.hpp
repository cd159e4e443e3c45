#pragma once
/// @file
/// systemd service notification (sd_notify): READY, STATUS, WATCHDOG, STOPPING. Everything is a
/// no-op when the daemon was not started by systemd (no NOTIFY_SOCKET).

#include <cstdint>
#include <string>

namespace pitseg::daemon {

class SystemdNotifier {
 public:
  SystemdNotifier();
  [[nodiscard]] bool active() const noexcept { return active_; }
  /// WATCHDOG_USEC as ns (0: no watchdog configured).
  [[nodiscard]] std::int64_t watchdog_ns() const noexcept { return watchdog_ns_; }
  void ready(const std::string& status);
  void status(const std::string& status);
  void watchdog();
  void stopping();

 private:
  bool active_ = false;
  std::int64_t watchdog_ns_ = 0;
};

}  // namespace pitseg::daemon
