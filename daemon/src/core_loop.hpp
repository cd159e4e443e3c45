#pragma once
// The core thread: the fixed-rate loop on absolute CLOCK_MONOTONIC deadlines. Each period it
// takes the newest complete frame (older ones are skipped and counted), holds it briefly until
// nav covers its last point, segments it and hands the labels to the publisher. It owns the
// PoseBuffer, the prior map and the Segmenter.

#include <memory>

#include "pitseg/config/map_files.hpp"
#include "pitseg/core/map/prior_map.hpp"
#include "pitseg/core/pose.hpp"
#include "pitseg/core/rig.hpp"
#include "pitseg/core/segmenter.hpp"
#include "shared.hpp"

namespace pitseg::daemon::detail {

class CoreLoop {
 public:
  /// map may be null (every frame falls back, NO_MAP).
  CoreLoop(Shared& s, const core::Rig& rig, std::unique_ptr<config::FileTileLoader> loader,
           std::unique_ptr<core::PriorMap> map);
  ~CoreLoop();
  CoreLoop(const CoreLoop&) = delete;
  CoreLoop& operator=(const CoreLoop&) = delete;

  void run();

 private:
  void drain_nav(std::int64_t now) noexcept;
  void take_frames() noexcept;
  [[nodiscard]] bool nav_covers(const core::Frame& f) const noexcept;
  [[nodiscard]] bool nav_silent(std::int64_t now) const noexcept;
  void process(std::int64_t now) noexcept;
  void tick(std::int64_t now) noexcept;
  void release_frame(std::uint32_t i) noexcept;

  Shared& s_;
  core::Rig rig_;
  std::unique_ptr<config::FileTileLoader> loader_;
  std::unique_ptr<core::PriorMap> map_;
  core::PoseBuffer poses_;
  std::unique_ptr<core::Segmenter> segmenter_;

  bool have_pending_ = false;
  std::uint32_t pending_ = 0;
  std::int64_t pending_taken_mono_ = 0;
  std::uint32_t skipped_run_ = 0;   // frames skipped since the last one segmented
  std::int64_t next_tick_ = 0;
  std::int64_t start_mono_ = 0;
  std::int64_t last_frame_mono_ = 0;
  std::int64_t last_nav_mono_ = 0;
  std::int64_t newest_nav_utc_us_ = 0;  // newest epoch received, usable or not
  std::uint32_t frame_flags_ = 0;       // degraded states of the latest frame
  std::size_t map_errors_ = 0;
  bool map_prefetched_ = false;         // the tiles around the first pose were loaded
  bool any_frame_ = false;
};

}  // namespace pitseg::daemon::detail
