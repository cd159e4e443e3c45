#include "pitseg/daemon/systemd.hpp"

#include <systemd/sd-daemon.h>

#include <cstdlib>

namespace pitseg::daemon {

SystemdNotifier::SystemdNotifier() {
  active_ = std::getenv("NOTIFY_SOCKET") != nullptr;
  std::uint64_t usec = 0;
  if (sd_watchdog_enabled(0, &usec) > 0) watchdog_ns_ = static_cast<std::int64_t>(usec) * 1000;
}

void SystemdNotifier::ready(const std::string& status) {
  if (active_) (void)sd_notifyf(0, "READY=1\nSTATUS=%s", status.c_str());
}

void SystemdNotifier::status(const std::string& status) {
  if (active_) (void)sd_notifyf(0, "STATUS=%s", status.c_str());
}

void SystemdNotifier::watchdog() {
  if (active_) (void)sd_notify(0, "WATCHDOG=1");
}

void SystemdNotifier::stopping() {
  if (active_) (void)sd_notify(0, "STOPPING=1");
}

}  // namespace pitseg::daemon
