#pragma once
/// @file
/// The daemon's counters: one relaxed atomic each, written by the thread that owns the event,
/// read by the publisher (status outputs) and the supervisor (logs, systemd STATUS).

#include <array>
#include <atomic>
#include <cstddef>
#include <cstdint>

namespace pitseg::daemon {

/// Every counter. "Fault" counters are summarised in the log when they move.
enum class Ctr : std::size_t {
  kFramesReceived,     ///< frames the assembler delivered
  kFramesPublished,
  kFramesSkipped,      ///< older complete frames the core passed over
  kFramesDropped,      ///< no free frame or result buffer
  kFramesIncomplete,   ///< delivered with packets missing
  kFramesFallback,     ///< labelled wholly by the fallback
  kDeadlineMisses,
  kCoreTicks,
  kNavLate,            ///< frames segmented before nav covered them (extrapolated)
  kPacketsReceived,    ///< MSOP packets accepted
  kPacketsMissing,
  kDatagrams,          ///< datagrams read from the lidar source
  kMsopWrongLength,
  kMsopWrongMagic,
  kDifopRejected,
  kOtherPort,
  kBadPsn,
  kDuplicates,
  kLateDropped,
  kInconsistent,       ///< off the frame's timeline (corrupt psn/time/mode), not confirmed
  kLidarSourceErrors,  ///< socket errors, truncated capture records
  kNavSamples,         ///< epochs decoded
  kNavUnusable,        ///< epochs that give no pose (no fix, no heading, implausible)
  kNavRejected,        ///< sentences/frames/CAN frames the parser rejected
  kNavRingFull,        ///< samples dropped: the core did not keep up
  kNavLinkErrors,      ///< serial disconnects, CAN socket errors
  kUdpDatagrams,
  kUdpSendErrors,
  kLabelWriteErrors,
  kShmTruncated,
  kMapErrors,          ///< tiles that failed to load
  kCount
};

inline constexpr std::size_t kCounterCount = static_cast<std::size_t>(Ctr::kCount);

/// Name for logs; fault: worth a log line when it grows.
struct CounterInfo {
  const char* name;
  bool fault;
};
[[nodiscard]] const CounterInfo& counter_info(Ctr c) noexcept;

using CounterValues = std::array<std::uint64_t, kCounterCount>;

/// Allocates: no. Thread-safe (relaxed: counts, not synchronisation).
class Counters {
 public:
  void add(Ctr c, std::uint64_t n = 1) noexcept {
    v_[static_cast<std::size_t>(c)].fetch_add(n, std::memory_order_relaxed);
  }
  /// For counters mirrored from a driver's own statistics (one writer thread).
  void set(Ctr c, std::uint64_t value) noexcept {
    v_[static_cast<std::size_t>(c)].store(value, std::memory_order_relaxed);
  }
  [[nodiscard]] std::uint64_t get(Ctr c) const noexcept {
    return v_[static_cast<std::size_t>(c)].load(std::memory_order_relaxed);
  }
  [[nodiscard]] CounterValues snapshot() const noexcept {
    CounterValues out{};
    for (std::size_t i = 0; i < kCounterCount; ++i) out[i] = v_[i].load(std::memory_order_relaxed);
    return out;
  }

 private:
  std::array<std::atomic<std::uint64_t>, kCounterCount> v_{};
};

[[nodiscard]] inline std::uint64_t value(const CounterValues& v, Ctr c) noexcept {
  return v[static_cast<std::size_t>(c)];
}

}  // namespace pitseg::daemon
