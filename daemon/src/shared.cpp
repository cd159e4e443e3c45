#include "shared.hpp"

#include <algorithm>
#include <cmath>
#include <cstring>

#include "pitseg/daemon/clock.hpp"

namespace pitseg::daemon::detail {

bool ReplayClock::wait_until(std::int64_t rec_ns, const std::atomic<bool>& stop) noexcept {
  if (!anchored_.load(std::memory_order_acquire)) {
    std::call_once(once_, [&] {
      anchor_rec_ns_ = rec_ns;
      anchor_mono_ns_ = mono_ns();
      anchored_.store(true, std::memory_order_release);
    });
  }
  const double offset = static_cast<double>(rec_ns - anchor_rec_ns_) / speed_;
  const std::int64_t due = anchor_mono_ns_ + static_cast<std::int64_t>(std::llround(offset));
  constexpr std::int64_t kSlice = 10 * kNsPerMs;  // stop is noticed within this
  for (;;) {
    if (stop.load(std::memory_order_relaxed)) return false;
    const std::int64_t now = mono_ns();
    if (now >= due - 20'000) return true;  // within 20 us: not worth a sleep
    sleep_until_mono(std::min(due, now + kSlice));
  }
}

void StatusBoard::write(const pitseg_status& s) noexcept {
  std::array<std::uint64_t, sizeof(pitseg_status) / 8> w{};
  std::memcpy(w.data(), &s, sizeof(s));
  seq_.fetch_add(1, std::memory_order_acq_rel);
  for (std::size_t i = 0; i < w.size(); ++i) words_[i].store(w[i], std::memory_order_release);
  seq_.fetch_add(1, std::memory_order_release);
}

pitseg_status StatusBoard::read() const noexcept {
  pitseg_status s{};
  std::array<std::uint64_t, sizeof(pitseg_status) / 8> w{};
  for (int attempt = 0; attempt < 1000; ++attempt) {
    const std::uint32_t before = seq_.load(std::memory_order_acquire);
    if ((before & 1U) != 0) continue;
    for (std::size_t i = 0; i < w.size(); ++i) w[i] = words_[i].load(std::memory_order_acquire);
    if (seq_.load(std::memory_order_acquire) == before) break;
  }
  std::memcpy(&s, w.data(), sizeof(s));
  return s;
}

namespace {
std::int64_t period_for(const config::DaemonConfig& c) {
  const double p = static_cast<double>(c.core.period_ms) * static_cast<double>(kNsPerMs);
  return static_cast<std::int64_t>(c.mode == config::DaemonMode::kReplay ? p / c.replay.speed : p);
}
}  // namespace

Shared::Shared(const config::DaemonConfig& c)
    : cfg(c),
      period_ns(period_for(c)),
      ready(c.core.frame_pool + 1),
      free_from_core(c.core.frame_pool + 1),
      free_from_pub(c.core.frame_pool + 1),
      nav(c.core.nav_ring),
      publish(c.core.result_pool + 1),
      results_free(c.core.result_pool + 1),
      clock(c.mode == config::DaemonMode::kReplay ? c.replay.speed : 1.0) {
  frames.reserve(c.core.frame_pool);
  for (std::uint32_t i = 0; i < c.core.frame_pool; ++i) {
    frames.push_back(std::make_unique<FrameSlot>());
    // Every frame starts on the "free from core" ring: the lidar thread pops it when it needs one.
    (void)free_from_core.push(i);
  }
  const std::size_t roi_capacity = 2 * core::SegmenterConfig{}.roi.max_polygon_vertices;
  results.reserve(c.core.result_pool);
  for (std::uint32_t i = 0; i < c.core.result_pool; ++i) {
    auto r = std::make_unique<Result>();
    r->labels.assign(core::kMaxPointsPerFrame, 0);
    r->roi_xy.assign(roi_capacity, 0.0F);
    results.push_back(std::move(r));
    (void)results_free.push(i);
  }
}

}  // namespace pitseg::daemon::detail
