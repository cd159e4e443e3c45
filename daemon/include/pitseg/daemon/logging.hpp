#pragma once
/// @file
/// Logging (spdlog): stderr, with journald's "<N>" priority prefixes and no timestamps when
/// stderr is the journal (JOURNAL_STREAM, i.e. under systemd); an optional file reopened on
/// SIGHUP; repeated faults counted and summarised at a bounded rate, never logged per event.

#include <cstdint>
#include <string>

#include "pitseg/config/daemon_config.hpp"
#include "pitseg/daemon/counters.hpp"

namespace pitseg::daemon {

/// Whether stderr is connected to the journal (JOURNAL_STREAM names stderr's device and inode).
[[nodiscard]] bool stderr_is_journal() noexcept;

/// Installs the default logger. journal: prefix priorities (default: stderr_is_journal()).
/// Throws std::runtime_error naming the log file when it cannot be opened.
void setup_logging(const config::LogConfig& config, bool journal);
/// Reopens the log file (log rotation, SIGHUP). Thread-safe.
void reopen_logs();

/// The journald priority of a spdlog level (trace/debug 7, info 6, warn 4, error 3, critical 2).
[[nodiscard]] int journal_priority(int spdlog_level) noexcept;

/// Logs fault counters that grew: the first increase at once, then at most one line per
/// counter per interval, each with the count since the last line and the total.
/// Not thread-safe (the supervisor calls it).
class FaultLog {
 public:
  explicit FaultLog(std::int64_t interval_ns) : interval_ns_(interval_ns) {}
  /// Returns the lines logged this call.
  int check(const CounterValues& now, std::int64_t mono_ns);

 private:
  std::int64_t interval_ns_;
  CounterValues logged_{};                             // value at the last line
  std::array<std::int64_t, kCounterCount> when_{};     // mono time of the last line
};

}  // namespace pitseg::daemon
