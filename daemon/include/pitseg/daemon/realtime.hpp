#pragma once
/// @file
/// Optional real-time setup (config realtime.*): memory locking, SCHED_FIFO priority and CPU
/// affinity per thread. Each step fails softly: the caller logs the warning and runs on.

#include <string>

#include "pitseg/config/daemon_config.hpp"

namespace pitseg::daemon {

/// mlockall(MCL_CURRENT | MCL_FUTURE). "" on success, else a warning naming what to change.
[[nodiscard]] std::string lock_memory();
/// Names the calling thread ("pitseg-<name>", shown by top -H) and applies priority/affinity.
/// Returns "" or the warnings ("; "-separated).
[[nodiscard]] std::string setup_thread(const std::string& name, const config::ThreadRtConfig& rt);

}  // namespace pitseg::daemon
