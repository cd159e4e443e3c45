#pragma once
/// @file
/// The daemon's clocks: CLOCK_MONOTONIC for deadlines and intervals, CLOCK_REALTIME for stamps
/// shared with the drivers (kernel receive times) and consumers.

#include <time.h>

#include <cerrno>
#include <cstdint>

namespace pitseg::daemon {

inline constexpr std::int64_t kNsPerMs = 1'000'000;
inline constexpr std::int64_t kNsPerS = 1'000'000'000;

/// CLOCK_MONOTONIC, ns. Allocates: no. Thread-safe.
[[nodiscard]] inline std::int64_t mono_ns() noexcept {
  timespec ts{};
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return std::int64_t{ts.tv_sec} * kNsPerS + ts.tv_nsec;
}

/// CLOCK_REALTIME, ns since the Unix epoch. Allocates: no. Thread-safe.
[[nodiscard]] inline std::int64_t real_ns() noexcept {
  timespec ts{};
  clock_gettime(CLOCK_REALTIME, &ts);
  return std::int64_t{ts.tv_sec} * kNsPerS + ts.tv_nsec;
}

static_assert(sizeof(time_t) == 8, "64-bit time_t");

[[nodiscard]] inline timespec to_timespec(std::int64_t ns) noexcept {
  timespec ts{};
  ts.tv_sec = ns / kNsPerS;  // time_t and long are 64-bit on the targets (static_assert below)
  ts.tv_nsec = ns % kNsPerS;
  return ts;
}

/// Sleeps until the absolute CLOCK_MONOTONIC time deadline_ns (clock_nanosleep TIMER_ABSTIME:
/// no drift from the time spent before the call). Allocates: no.
inline void sleep_until_mono(std::int64_t deadline_ns) noexcept {
  const timespec ts = to_timespec(deadline_ns);
  while (clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &ts, nullptr) == EINTR) {
  }
}

}  // namespace pitseg::daemon
