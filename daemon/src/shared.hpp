#pragma once
// State shared by the pipeline's threads (internal). Each member says who writes it.

#include <atomic>
#include <cstdint>
#include <memory>
#include <mutex>
#include <vector>

#include "pitseg/config/daemon_config.hpp"
#include "pitseg/core/frame.hpp"
#include "pitseg/core/pose.hpp"
#include "pitseg/core/segmenter.hpp"
#include "pitseg/daemon/counters.hpp"
#include "pitseg/daemon/spsc_ring.hpp"
#include "pitseg/daemon/wake_event.hpp"
#include "pitseg/drivers/publish/wire.h"

namespace pitseg::daemon::detail {

/// A frame buffer of the pool, and when it became ready (lidar thread, before the push).
struct FrameSlot {
  core::Frame frame;
  std::int64_t ready_mono_ns = 0;
};

/// The core's output for one frame (core thread fills, publisher reads, then returns it).
struct Result {
  std::uint32_t frame = 0;  ///< index of the FrameSlot
  core::FrameReport report;
  std::uint32_t flags = 0;
  std::uint32_t skipped_before = 0;
  std::int64_t queue_ns = 0;
  std::int64_t nav_wait_ns = 0;
  std::int64_t core_done_mono_ns = 0;
  std::vector<std::uint8_t> labels;     ///< kMaxPointsPerFrame
  std::vector<float> roi_xy;            ///< x0, y0, x1, y1, ... (vehicle frame), capacity fixed
  std::size_t roi_vertices = 0;
};

/// One decoded navigation epoch on its way to the core.
struct NavEntry {
  core::PoseSample pose;
  std::int64_t arrival_mono_ns = 0;
};

/// Replay pacing: maps recording time to CLOCK_MONOTONIC, one anchor for both input threads.
class ReplayClock {
 public:
  explicit ReplayClock(double speed) : speed_(speed > 0.0 ? speed : 1.0) {}
  /// Waits until recording time rec_ns is due; false when stop was set meanwhile.
  bool wait_until(std::int64_t rec_ns, const std::atomic<bool>& stop) noexcept;

 private:
  double speed_;
  std::once_flag once_;
  std::atomic<bool> anchored_{false};
  std::int64_t anchor_rec_ns_ = 0;
  std::int64_t anchor_mono_ns_ = 0;
};

/// A pitseg_status copied under a seqlock (publisher writes, anyone reads).
class StatusBoard {
 public:
  void write(const pitseg_status& s) noexcept;
  [[nodiscard]] pitseg_status read() const noexcept;

 private:
  mutable std::atomic<std::uint32_t> seq_{0};
  std::array<std::atomic<std::uint64_t>, sizeof(pitseg_status) / 8> words_{};
};

struct Shared {
  explicit Shared(const config::DaemonConfig& c);

  config::DaemonConfig cfg;
  std::int64_t period_ns = 100'000'000;  ///< core grid (replay: divided by the speed)
  std::int64_t loop_span_us = 0;         ///< replay loop: time shift per pass

  std::vector<std::unique_ptr<FrameSlot>> frames;
  std::vector<std::unique_ptr<Result>> results;
  SpscRing<std::uint32_t> ready;           ///< lidar -> core: complete frames
  SpscRing<std::uint32_t> free_from_core;  ///< core -> lidar: skipped/dropped frames
  SpscRing<std::uint32_t> free_from_pub;   ///< publisher -> lidar: published frames
  SpscRing<NavEntry> nav;                  ///< nav -> core
  SpscRing<std::uint32_t> publish;         ///< core -> publisher: results
  SpscRing<std::uint32_t> results_free;    ///< publisher -> core

  WakeEvent core_wake;
  WakeEvent publisher_wake;

  std::atomic<bool> stop{false};
  std::atomic<bool> lidar_ended{false};     ///< lidar thread: the recording ended (replay)
  std::atomic<bool> nav_ended{false};       ///< nav thread: the capture ended or no nav
  std::atomic<bool> core_done{false};       ///< core: lidar ended and every frame handed on
  std::atomic<bool> finished{false};        ///< publisher: core done and everything published
  std::atomic<bool> published_any{false};
  std::atomic<bool> failed{false};          ///< a live source failed for good: exit non-zero

  std::atomic<std::int64_t> core_heartbeat_mono{0};
  std::atomic<std::uint32_t> core_flags{0};   ///< core: PITSEG_FLAG_* that apply now
  std::atomic<std::uint32_t> nav_fix{0};      ///< core: fix of the latest nav sample
  std::atomic<std::uint32_t> tiles_loaded{0}; ///< core
  std::atomic<std::uint64_t> epoch{0};        ///< publisher, set before start

  Counters counters;
  StatusBoard board;
  ReplayClock clock;
};

}  // namespace pitseg::daemon::detail
