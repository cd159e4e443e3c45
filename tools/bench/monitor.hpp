#pragma once
/// @file
/// The bench's consumer side: a thread that reads pitsegd's shared memory (frames and the status
/// block) as a consumer would, stamps what it saw, and scores labels against the recording's
/// ground truth as frames arrive.

#include <atomic>
#include <cstdint>
#include <filesystem>
#include <mutex>
#include <optional>
#include <thread>
#include <vector>

#include "bench/faults.hpp"
#include "bench/feeder.hpp"
#include "pitseg/core/metrics.hpp"
#include "pitseg/drivers/publish/wire.h"

namespace pitseg::bench {

/// One frame copied out of shared memory.
struct SeenFrame {
  std::int64_t stamp_us = 0;         ///< meta.stamp_utc_us
  std::uint64_t frame_sequence = 0;
  std::uint64_t publish_index = 0;
  std::uint32_t flags = 0;
  std::uint32_t packets_missing = 0;
  std::int64_t host_last_real_ns = 0;  ///< daemon: receive time of the frame's last packet
  std::int64_t publish_real_ns = 0;    ///< daemon: labels written
  std::int64_t read_real_ns = 0;       ///< bench: copy complete
  std::int64_t read_mono_ns = 0;
  bool matched = false;                ///< found among the frames the feeder sent
  SentFrame sent;                      ///< valid when matched
  bool scored = false;                 ///< its truth frame was found and scored
  core::Confusion roi;                 ///< scored: this frame's scope A (inside the true road)
  core::Confusion all;                 ///< scored: scope B (all valid points)
  // The daemon's own account of the frame (slot metadata), for the latency breakdown.
  std::int64_t t_queue_ns = 0;         ///< frame complete -> the core took it
  std::int64_t t_nav_wait_ns = 0;      ///< the core waited for nav to cover the frame
  std::int64_t t_total_ns = 0;         ///< segment()
  std::int64_t t_deskew_ns = 0;
  std::int64_t t_map_ns = 0;           ///< tiles around the vehicle (a load that was not prefetched shows here)
  std::int64_t t_roi_ns = 0;
  std::int64_t t_registration_ns = 0;
  std::int64_t t_background_ns = 0;
  std::int64_t t_fallback_ns = 0;
  std::int64_t t_handoff_ns = 0;       ///< core done -> the publisher started
  std::uint8_t fallback_reason = 0;
};

/// A status block as the bench saw it change.
struct StatusSample {
  std::int64_t seen_mono_ns = 0;
  pitseg_status status{};
};

struct MonitorConfig {
  std::string shm_name = "/pitseg";
  const FrameLog* log = nullptr;        ///< to match frames to what was sent
  std::vector<FaultSpec> faults;        ///< consumer-stop windows
  std::filesystem::path truth;          ///< truth/ folder; empty: no scoring
  std::int64_t stale_ms = 500;
};

/// Reads until stop(). Not copyable; results are read after stop().
class Monitor {
 public:
  explicit Monitor(MonitorConfig c);
  ~Monitor();
  Monitor(const Monitor&) = delete;
  Monitor& operator=(const Monitor&) = delete;
  void start();
  void stop();
  /// The newest status seen (thread-safe, while running).
  [[nodiscard]] std::optional<pitseg_status> latest_status() const;

  std::vector<SeenFrame> frames;
  std::vector<StatusSample> statuses;
  core::SegmentationMetrics metrics;   ///< pooled over the scored frames
  std::uint64_t truth_frames = 0;      ///< frames in the truth folder
  std::uint64_t reader_missed = 0;     ///< frames the reader saw publish_index skip over
  std::uint64_t stale_reads = 0;
  std::uint64_t writer_restarts = 0;
  std::uint64_t torn = 0;
  std::uint64_t paused_ms = 0;         ///< consumer-stop: time not reading

 private:
  void run();
  MonitorConfig c_;
  std::atomic<bool> stop_{false};
  std::thread thread_;
  mutable std::mutex status_m_;
  std::optional<pitseg_status> latest_;
};

}  // namespace pitseg::bench
