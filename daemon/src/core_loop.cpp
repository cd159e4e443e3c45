#include "core_loop.hpp"

#include <algorithm>

#include "pitseg/daemon/clock.hpp"

namespace pitseg::daemon::detail {

namespace {

std::int64_t steady_clock_ns() noexcept { return mono_ns(); }

// Longest the start-up tile prefetch runs in one go (see drain_nav()).
constexpr std::int64_t kStartupSliceNs = 20 * kNsPerMs;

// Degraded states a frame's report shows.
std::uint32_t frame_flags(const core::FrameReport& r, const core::FrameMeta& m, bool have_map) noexcept {
  std::uint32_t f = 0;
  using R = core::FallbackReason;
  switch (r.fallback) {
    case R::kNone: break;
    case R::kNoNav:
    case R::kNavGap: f |= PITSEG_FLAG_NO_NAV; break;
    case R::kNavQuality: f |= PITSEG_FLAG_NO_RTK; break;
    case R::kNoMap: f |= PITSEG_FLAG_NO_MAP; break;
    case R::kLowCoverage: f |= PITSEG_FLAG_LOW_COVERAGE; break;
    case R::kRegistrationFailed: f |= PITSEG_FLAG_REGISTRATION_FAILED; break;
  }
  if (r.fallback != R::kNone) f |= PITSEG_FLAG_FALLBACK;
  const bool pose_ok = r.pose_status == core::PoseStatus::kInterpolated || r.pose_status == core::PoseStatus::kExtrapolated;
  if (!pose_ok) f |= PITSEG_FLAG_NO_NAV;
  if (pose_ok && static_cast<int>(r.fix) < static_cast<int>(core::NavFix::kRtkFloat)) f |= PITSEG_FLAG_NO_RTK;
  if (!have_map) f |= PITSEG_FLAG_NO_MAP;
  if (m.packets_missing > 0) f |= PITSEG_FLAG_FRAME_INCOMPLETE;
  return f;
}

// Flags that describe the current state, not one frame's accident.
constexpr std::uint32_t kPersistent = PITSEG_FLAG_NO_NAV | PITSEG_FLAG_NO_RTK | PITSEG_FLAG_NO_MAP |
                                      PITSEG_FLAG_REGISTRATION_FAILED | PITSEG_FLAG_FALLBACK |
                                      PITSEG_FLAG_LOW_COVERAGE | PITSEG_FLAG_NAV_LATE | PITSEG_FLAG_MAP_ERROR;

}  // namespace

CoreLoop::CoreLoop(Shared& s, const core::Rig& rig, std::unique_ptr<config::FileTileLoader> loader,
                   std::unique_ptr<core::PriorMap> map)
    : s_(s), rig_(rig), loader_(std::move(loader)), map_(std::move(map)), poses_([&] {
        core::PoseBufferConfig c;
        c.capacity = s.cfg.core.pose_buffer;
        return c;
      }()) {
  segmenter_ = std::make_unique<core::Segmenter>(config::to_segmenter_config(s_.cfg.core.segmenter), rig_,
                                                 map_.get(), &steady_clock_ns);
}

CoreLoop::~CoreLoop() = default;

void CoreLoop::release_frame(std::uint32_t i) noexcept {
  if (!s_.free_from_core.push(i)) s_.counters.add(Ctr::kFramesDropped);  // cannot happen: sized to the pool
}

void CoreLoop::drain_nav(std::int64_t now) noexcept {
  NavEntry e;
  while (s_.nav.pop(e)) {
    last_nav_mono_ = now;
    newest_nav_utc_us_ = std::max(newest_nav_utc_us_, e.pose.utc_us);
    s_.nav_fix.store(static_cast<std::uint32_t>(e.pose.fix), std::memory_order_relaxed);
    (void)poses_.push(e.pose);
  }
  if (!map_prefetched_ && !poses_.empty()) {
    // Start-up: the tiles around the first pose before the first frame needs them. The loop has
    // nothing else to do yet, so it loads tile after tile (~1 ms each) until the window is in,
    // a frame is waiting, or kStartupSliceNs has passed (the next tick is due: ticks, heartbeat
    // and a frame arriving meanwhile wait at most that long). Whatever is left, the first frame
    // loads (process()).
    const std::int64_t until = mono_ns() + kStartupSliceNs;
    const double x = poses_.oldest().position.x(), y = poses_.oldest().position.y();
    while (!map_prefetched_) {
      const core::MapUpdate u = segmenter_->prefetch_map_at(x, y, 1);
      map_prefetched_ = u.pending == 0 || any_frame_;
      if (have_pending_ || !s_.ready.empty() || mono_ns() >= until) break;
    }
  }
}

void CoreLoop::take_frames() noexcept {
  std::uint32_t i = 0;
  while (s_.ready.pop(i)) {
    if (have_pending_) {  // the newest frame wins
      release_frame(pending_);
      s_.counters.add(Ctr::kFramesSkipped);
      ++skipped_run_;
    }
    pending_ = i;
    pending_taken_mono_ = mono_ns();
    have_pending_ = true;
  }
}

bool CoreLoop::nav_covers(const core::Frame& f) const noexcept {
  if (s_.cfg.nav.source == config::NavSource::kNone || s_.nav_ended.load(std::memory_order_acquire)) return true;
  return newest_nav_utc_us_ >= f.meta.last_point_utc_us;
}

// Nav silent for nav_silent_ms, or never heard in the first 5 s: a frame is not held for it —
// the wait would only add nav_wait_ms to every frame's latency while nav is down. (At start-up
// the first samples may come after the first frames on a slow machine: those frames still wait.)
bool CoreLoop::nav_silent(std::int64_t now) const noexcept {
  if (s_.cfg.nav.source == config::NavSource::kNone || s_.nav_ended.load(std::memory_order_acquire)) return false;
  if (last_nav_mono_ == 0) return now - start_mono_ > std::int64_t{5000} * kNsPerMs;
  return now - last_nav_mono_ > std::int64_t{s_.cfg.core.nav_silent_ms} * kNsPerMs;
}

void CoreLoop::process(std::int64_t now) noexcept {
  FrameSlot& slot = *s_.frames[pending_];
  const core::Frame& f = slot.frame;
  have_pending_ = false;
  std::uint32_t ri = 0;
  if (!s_.results_free.pop(ri)) {  // the publisher is behind: drop rather than wait
    release_frame(pending_);
    s_.counters.add(Ctr::kFramesDropped);
    ++skipped_run_;
    return;
  }
  Result& r = *s_.results[ri];
  if (!map_prefetched_ && !poses_.empty()) {
    // The start-up prefetch has not finished (a slow machine, nav just arrived): finish it now,
    // so that the first frame sees the map `pitseg run` gives it (every tile near the first pose).
    map_prefetched_ = true;
    (void)segmenter_->prefetch_map_at(poses_.oldest().position.x(), poses_.oldest().position.y());
  }
  const bool covered = nav_covers(f);
  r.frame = pending_;
  r.queue_ns = pending_taken_mono_ - slot.ready_mono_ns;
  r.nav_wait_ns = now - pending_taken_mono_;
  r.report = segmenter_->segment(f.view(), poses_, std::span<std::uint8_t>(r.labels.data(), f.size()));
  r.core_done_mono_ns = mono_ns();
  // The frame's deadline: segmented and handed on within one period of becoming complete (before
  // the next frame is due).
  const bool late = r.core_done_mono_ns - slot.ready_mono_ns > s_.period_ns;
  if (late) s_.counters.add(Ctr::kDeadlineMisses);
  r.skipped_before = skipped_run_;
  skipped_run_ = 0;
  std::uint32_t flags = frame_flags(r.report, f.meta, map_ != nullptr);
  if (!covered) {
    flags |= PITSEG_FLAG_NAV_LATE;
    s_.counters.add(Ctr::kNavLate);
  }
  if (map_ != nullptr && map_->errors().size() != map_errors_) {
    s_.counters.add(Ctr::kMapErrors, map_->errors().size() - map_errors_);
    map_errors_ = map_->errors().size();
  }
  if (map_errors_ > 0) flags |= PITSEG_FLAG_MAP_ERROR;
  if (late) flags |= PITSEG_FLAG_DEADLINE_MISS;
  r.flags = flags;
  const auto poly = segmenter_->roi_polygon();
  r.roi_vertices = std::min(poly.size(), r.roi_xy.size() / 2);
  for (std::size_t k = 0; k < r.roi_vertices; ++k) {
    r.roi_xy[2 * k] = poly[k].x();
    r.roi_xy[2 * k + 1] = poly[k].y();
  }
  if (r.report.fallback != core::FallbackReason::kNone) s_.counters.add(Ctr::kFramesFallback);
  frame_flags_ = flags & kPersistent;
  last_frame_mono_ = now;
  any_frame_ = true;
  if (map_ != nullptr) s_.tiles_loaded.store(static_cast<std::uint32_t>(map_->tiles_loaded()), std::memory_order_relaxed);
  (void)s_.publish.push(ri);  // sized to the result pool: never full
  s_.publisher_wake.set();
  // Between frames, after the labels went out: the tiles the next frames will need.
  (void)segmenter_->prefetch_map();
}

void CoreLoop::tick(std::int64_t now) noexcept {
  s_.counters.add(Ctr::kCoreTicks);
  s_.core_heartbeat_mono.store(now, std::memory_order_release);
  const config::CoreLoopConfig& c = s_.cfg.core;
  std::uint32_t flags = frame_flags_;
  const std::int64_t since_frame = now - (any_frame_ ? last_frame_mono_ : start_mono_);
  if (since_frame > std::int64_t{c.sensor_silent_ms} * kNsPerMs) flags |= PITSEG_FLAG_SENSOR_SILENT;
  const bool nav_expected = s_.cfg.nav.source != config::NavSource::kNone && !s_.nav_ended.load();
  const std::int64_t since_nav = now - (last_nav_mono_ != 0 ? last_nav_mono_ : start_mono_);
  if (nav_expected && since_nav > std::int64_t{c.nav_silent_ms} * kNsPerMs) flags |= PITSEG_FLAG_NAV_SILENT;
  if (map_ == nullptr) flags |= PITSEG_FLAG_NO_MAP;
  if (!any_frame_ && s_.cfg.nav.source == config::NavSource::kNone) flags |= PITSEG_FLAG_NO_NAV;
  s_.core_flags.store(flags, std::memory_order_relaxed);
}

void CoreLoop::run() {
  const std::int64_t period = s_.period_ns;
  const double speed = s_.cfg.mode == config::DaemonMode::kReplay ? s_.cfg.replay.speed : 1.0;
  const auto tolerance = static_cast<std::int64_t>(static_cast<double>(s_.cfg.core.deadline_tolerance_ms) * kNsPerMs / speed);
  const auto nav_wait = static_cast<std::int64_t>(static_cast<double>(s_.cfg.core.nav_wait_ms) * kNsPerMs / speed);
  const bool wake_on_frame = s_.cfg.core.wake_on_frame;
  start_mono_ = mono_ns();
  next_tick_ = start_mono_ + period;
  tick(start_mono_);
  while (!s_.stop.load(std::memory_order_relaxed)) {
    std::int64_t wake_at = next_tick_;
    if (have_pending_) {
      wake_at = std::min(wake_at, nav_silent(mono_ns()) ? mono_ns() : s_.frames[pending_]->ready_mono_ns + nav_wait);
    }
    if (wake_on_frame || have_pending_) {
      (void)s_.core_wake.wait_until(wake_at);  // early on a frame or a nav sample
    } else {
      sleep_until_mono(wake_at);
    }
    std::int64_t now = mono_ns();
    // Scheduling latency: woken for a tick later than the tolerance.
    const bool tick_due = now >= next_tick_;
    if (tick_due && now - next_tick_ > tolerance) s_.counters.add(Ctr::kDeadlineMisses);
    drain_nav(now);
    if (wake_on_frame || tick_due) take_frames();
    bool processed = false;
    if (have_pending_) {
      const FrameSlot& slot = *s_.frames[pending_];
      if (nav_covers(slot.frame) || nav_silent(now) || now >= slot.ready_mono_ns + nav_wait) {
        process(now);
        processed = true;
        now = mono_ns();
      }
    }
    if (now >= next_tick_) {
      // Deadlines are absolute: the grid moves on to the next deadline still ahead, so lateness
      // never accumulates as drift. Whole periods in which the loop never ran count as misses
      // unless it was busy with a frame (whose own deadline is counted in process()).
      next_tick_ += period;
      if (now >= next_tick_) {
        const std::int64_t missed = (now - next_tick_) / period + 1;
        if (!processed) s_.counters.add(Ctr::kDeadlineMisses, static_cast<std::uint64_t>(missed));
        next_tick_ += missed * period;
      }
      tick(now);
    }
    if (s_.lidar_ended.load(std::memory_order_acquire) && !have_pending_ && s_.ready.empty() &&
        !s_.core_done.load(std::memory_order_relaxed)) {
      s_.core_done.store(true, std::memory_order_release);
      s_.publisher_wake.set();
    }
  }
  if (have_pending_) release_frame(pending_);
  s_.publisher_wake.set();
}

}  // namespace pitseg::daemon::detail
