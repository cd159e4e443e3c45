#pragma once
/// @file
/// pitsegd's threads and what connects them (DESIGN.md "Data flow"):
///
///   lidar thread   source -> rsm1::Receiver -> frame pool  --ready ring-->  core thread
///   nav thread     source -> parser -> PoseSample          --nav ring---->  core thread
///   core thread    10 Hz loop, Segmenter                   --publish ring-> publisher thread
///   publisher      shared memory, UDP, label folder; returns frames and result buffers
///
/// Every ring is a lock-free SPSC ring of indices into preallocated pools (or of small values);
/// an empty pool drops and counts, nothing allocates or blocks per frame.

#include <cstdint>
#include <memory>
#include <string>

#include "pitseg/config/daemon_config.hpp"
#include "pitseg/daemon/counters.hpp"
#include "pitseg/daemon/latency_histogram.hpp"
#include "pitseg/drivers/publish/wire.h"

namespace pitseg::daemon {

/// What the pipeline measured over its whole run (read after join()).
struct RunSummary {
  LatencyHistogram latency;       ///< last packet received -> published (shm and UDP written)
  LatencyHistogram core_time;     ///< Segmenter::segment()
  LatencyHistogram nav_wait;      ///< time a frame waited for nav to cover it
  std::int64_t first_publish_mono_ns = 0;
  std::int64_t last_publish_mono_ns = 0;
};

class Pipeline {
 public:
  /// Loads the rig and the map, opens the sources and the outputs, preallocates every pool.
  /// Throws std::runtime_error naming the file, field or address that failed.
  explicit Pipeline(const config::DaemonConfig& config);
  /// Stops and joins the threads if still running.
  ~Pipeline();
  Pipeline(const Pipeline&) = delete;
  Pipeline& operator=(const Pipeline&) = delete;

  /// Starts the four threads (real-time settings applied per thread, failing softly).
  void start();
  /// Asks every thread to stop; returns at once. Thread-safe.
  void request_stop() noexcept;
  /// Waits for the threads (after request_stop() or the end of a replay).
  void join();

  /// Replay: the recording has been read, segmented and published to the end; or a live source
  /// failed for good (see failed()). Thread-safe.
  [[nodiscard]] bool finished() const noexcept;
  /// A live source failed and cannot recover (the daemon should exit non-zero). Thread-safe.
  [[nodiscard]] bool failed() const noexcept;
  /// At least one frame was published (systemd READY). Thread-safe.
  [[nodiscard]] bool published_any() const noexcept;
  /// CLOCK_MONOTONIC of the core loop's latest tick (the watchdog's health check). Thread-safe.
  [[nodiscard]] std::int64_t core_heartbeat_mono_ns() const noexcept;
  /// The latest status the publisher composed (rates over the last status interval).
  /// Thread-safe; allocates: no.
  [[nodiscard]] pitseg_status status() const noexcept;
  [[nodiscard]] CounterValues counters() const noexcept;
  /// Writer epoch of the outputs (shared memory and UDP).
  [[nodiscard]] std::uint64_t epoch() const noexcept;
  /// Whole-run measurements; valid after join().
  [[nodiscard]] const RunSummary& summary() const noexcept;
  /// Which inputs and outputs are in use, for the start-up log.
  [[nodiscard]] std::string describe() const;

  struct Impl;

 private:
  std::unique_ptr<Impl> impl_;
};

/// Status flags as words, e.g. "NO_RTK,FALLBACK" ("" when none).
[[nodiscard]] std::string format_flags(std::uint32_t flags);
/// One line for systemd STATUS and the log: rates, latency, losses, degraded states.
[[nodiscard]] std::string format_status_line(const pitseg_status& status);

}  // namespace pitseg::daemon
