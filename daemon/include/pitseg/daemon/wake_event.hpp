#pragma once
/// @file
/// A binary event one thread waits on with an absolute CLOCK_MONOTONIC deadline and others set
/// (a futex: set() is one atomic exchange, plus a system call only when someone is asleep).

#include <atomic>
#include <cstdint>

namespace pitseg::daemon {

/// Several setters, one waiter. Allocates: no.
class WakeEvent {
 public:
  /// Wakes the waiter (or makes its next wait return at once). Never blocks. Async-signal-safe.
  void set() noexcept;
  /// Returns true when set (and clears it), false at the deadline (CLOCK_MONOTONIC, ns).
  bool wait_until(std::int64_t deadline_mono_ns) noexcept;

 private:
  std::atomic<std::uint32_t> state_{0};  // 0 clear, 1 set, 2 clear with a sleeper
};

}  // namespace pitseg::daemon
