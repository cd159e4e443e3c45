#pragma once
/// @file
/// The daemon under test as a process: spawned pitsegd (or an attached one, by pid), its CPU
/// time and resident memory from /proc, and whether it is still alive.

#include <sys/types.h>

#include <cstdint>
#include <string>
#include <vector>

namespace pitseg::bench {

/// One /proc sample of a process.
struct ProcSample {
  std::int64_t mono_ns = 0;  ///< when taken (CLOCK_MONOTONIC)
  double cpu_s = 0.0;        ///< utime + stime, seconds
  std::uint64_t rss_kb = 0;  ///< VmRSS
};

/// Reads /proc/<pid>/stat and /proc/<pid>/status; false when the process is gone.
bool read_proc(pid_t pid, ProcSample& out);
/// Parses the utime + stime fields (14, 15) of a /proc/<pid>/stat line into clock ticks;
/// false when malformed (the comm field may hold spaces and parentheses).
bool parse_proc_stat_ticks(const std::string& stat_line, std::uint64_t& ticks);
/// The VmRSS value (kB) of a /proc/<pid>/status text; false when absent.
bool parse_vm_rss_kb(const std::string& status_text, std::uint64_t& kb);

/// A child process (fork + exec), stdout and stderr to a log file. Not thread-safe.
class ChildProcess {
 public:
  ChildProcess() = default;
  ~ChildProcess();
  ChildProcess(const ChildProcess&) = delete;
  ChildProcess& operator=(const ChildProcess&) = delete;
  /// Starts argv[0] (a path) with argv; throws std::runtime_error when it cannot.
  void start(const std::vector<std::string>& argv, const std::string& log_path);
  [[nodiscard]] pid_t pid() const noexcept { return pid_; }
  /// True while running (reaps it when it exited).
  bool alive();
  /// SIGTERM, wait up to timeout_ms, then SIGKILL. Returns the wait status text ("exit 0", "signal 9").
  std::string stop(int timeout_ms = 5000);
  /// "running", "exit N" or "signal N".
  [[nodiscard]] std::string exit_text() const;
  [[nodiscard]] bool exited() const noexcept { return reaped_; }
  [[nodiscard]] int wait_status() const noexcept { return status_; }

 private:
  pid_t pid_ = -1;
  bool reaped_ = false;
  int status_ = 0;
};

/// Where pitsegd is: next to this executable (build tree: ../daemon/pitsegd; installed: same
/// folder), else "pitsegd" from PATH.
[[nodiscard]] std::string find_pitsegd();

}  // namespace pitseg::bench
