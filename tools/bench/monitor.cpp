#include "bench/monitor.hpp"

#include <chrono>
#include <map>
#include <memory>

#include "common/label_io.hpp"
#include "pitseg/drivers/publish/shm_reader.hpp"

namespace pitseg::bench {

namespace pub = drivers::publish;

Monitor::Monitor(MonitorConfig c) : c_(std::move(c)) {}

Monitor::~Monitor() { stop(); }

void Monitor::start() {
  stop_.store(false);
  thread_ = std::thread([this] { run(); });
}

void Monitor::stop() {
  stop_.store(true);
  if (thread_.joinable()) thread_.join();
}

std::optional<pitseg_status> Monitor::latest_status() const {
  const std::lock_guard<std::mutex> lock(status_m_);
  return latest_;
}

void Monitor::run() {
  // Truth frames by their first-packet stamp (the recording's own times).
  std::map<std::int64_t, std::uint64_t> truth_by_stamp;
  if (!c_.truth.empty() && std::filesystem::exists(c_.truth / "frames.csv")) {
    for (const tools::FrameRecord& r : tools::read_frames_csv(c_.truth / "frames.csv")) truth_by_stamp[r.stamp_utc_us] = r.frame;
    truth_frames = truth_by_stamp.size();
  }
  std::vector<std::uint8_t> truth_labels;
  auto one_ptr = std::make_unique<core::SegmentationMetrics>();
  core::SegmentationMetrics& one = *one_ptr;
  pub::ShmReader reader(c_.shm_name, std::chrono::milliseconds(c_.stale_ms));
  pub::ShmFrameCopy copy;
  copy.with_points = false;
  std::int64_t last_update = -1;
  std::int64_t paused_since = 0;
  frames.reserve(4096);
  while (!stop_.load()) {
    const std::int64_t now = mono_now_ns();
    const std::int64_t start = c_.log != nullptr ? c_.log->start_mono_ns.load() : 0;
    bool paused = false;
    if (start != 0) {
      const double t = static_cast<double>(now - start) * 1e-9;
      for (const FaultSpec& f : c_.faults) {
        if (f.kind == FaultKind::kConsumerStop && f.active(t)) paused = true;
      }
    }
    if (paused && paused_since == 0) paused_since = now;
    if (!paused && paused_since != 0) {
      paused_ms += static_cast<std::uint64_t>((now - paused_since) / 1'000'000);
      paused_since = 0;
    }
    bool got = false;
    if (!paused) {
      const pub::ShmReadStatus s = reader.read_latest(copy);
      if (s == pub::ShmReadStatus::kOk) {
        got = true;
        SeenFrame f;
        f.read_real_ns = real_now_ns();
        f.read_mono_ns = mono_now_ns();
        f.stamp_us = copy.meta.stamp_utc_us;
        f.frame_sequence = copy.meta.frame_sequence;
        f.publish_index = copy.meta.publish_index;
        f.flags = copy.meta.flags;
        f.packets_missing = copy.meta.packets_missing;
        f.host_last_real_ns = copy.meta.host_last_real_ns;
        f.publish_real_ns = copy.meta.publish_real_ns;
        f.t_queue_ns = copy.meta.t_queue_ns;
        f.t_nav_wait_ns = copy.meta.t_nav_wait_ns;
        f.t_total_ns = copy.meta.t_total_ns;
        f.t_deskew_ns = copy.meta.t_deskew_ns;
        f.t_map_ns = copy.meta.t_map_ns;
        f.t_roi_ns = copy.meta.t_roi_ns;
        f.t_registration_ns = copy.meta.t_registration_ns;
        f.t_background_ns = copy.meta.t_background_ns;
        f.t_fallback_ns = copy.meta.t_fallback_ns;
        f.t_handoff_ns = copy.meta.t_handoff_ns;
        f.fallback_reason = copy.meta.fallback_reason;
        if (c_.log != nullptr) {
          if (const auto sent = c_.log->find(f.stamp_us)) {
            f.matched = true;
            f.sent = *sent;
          }
        }
        if (f.matched && !truth_by_stamp.empty()) {
          auto it = truth_by_stamp.lower_bound(f.sent.orig_stamp_us - 1000);
          if (it != truth_by_stamp.end() && std::abs(it->first - f.sent.orig_stamp_us) <= 1000) {
            tools::read_labels(tools::frame_file(c_.truth, it->second, tools::kLabelExt), truth_labels);
            one.reset();
            if (one.accumulate({copy.labels.data(), copy.size()}, truth_labels) == core::AccumulateStatus::kOk) {
              f.scored = true;
              f.roi = one.pooled(core::Scope::kRoi);
              f.all = one.pooled(core::Scope::kAll);
              metrics.merge(one);
            }
          }
        }
        frames.push_back(f);
      } else if (s == pub::ShmReadStatus::kStale) {
        ++stale_reads;
      } else if (s == pub::ShmReadStatus::kWriterRestarted) {
        ++writer_restarts;
      } else if (s == pub::ShmReadStatus::kTorn) {
        ++torn;
      }
    }
    pitseg_status st{};
    const pub::ShmReadStatus ss = reader.read_status(st);
    if ((ss == pub::ShmReadStatus::kOk || ss == pub::ShmReadStatus::kStale) && st.update_mono_ns != last_update) {
      last_update = st.update_mono_ns;
      statuses.push_back({mono_now_ns(), st});
      const std::lock_guard<std::mutex> lock(status_m_);
      latest_ = st;
    }
    if (!got) std::this_thread::sleep_for(std::chrono::microseconds(500));
  }
  if (paused_since != 0) paused_ms += static_cast<std::uint64_t>((mono_now_ns() - paused_since) / 1'000'000);
  reader_missed = reader.missed();
}

}  // namespace pitseg::bench
