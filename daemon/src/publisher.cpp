#include "publisher.hpp"

#include <spdlog/spdlog.h>

#include <algorithm>
#include <cmath>

#include "pitseg/daemon/clock.hpp"

namespace pitseg::daemon::detail {

namespace pub = drivers::publish;

Publisher::Publisher(Shared& s)
    : s_(s),
      epoch_(pub::make_writer_epoch()),
      reference_offset_us_(config::to_segmenter_config(s.cfg.core.segmenter).reference_offset_us) {
  const config::OutputConfig& o = s_.cfg.output;
  if (o.shm.enabled) {
    pub::ShmWriterConfig c;
    c.name = o.shm.name;
    c.slots = o.shm.slots;
    c.max_points = o.shm.max_points;
    c.mode = static_cast<mode_t>(o.shm.mode);
    shm_ = std::make_unique<pub::ShmWriter>(c);
    epoch_ = shm_->epoch();
  }
  if (o.udp.enabled) {
    pub::UdpPublisherConfig c;
    c.address = o.udp.address;
    c.port = o.udp.port;
    c.multicast_interface = o.udp.multicast_interface;
    c.ttl = o.udp.ttl;
    c.max_datagram = o.udp.max_datagram;
    udp_ = std::make_unique<pub::UdpLabelPublisher>(c, epoch_);
  }
  if (!o.label_folder.empty()) folder_ = std::make_unique<LabelFolderSink>(o.label_folder);
  s_.epoch.store(epoch_);
}

Publisher::~Publisher() = default;

std::string Publisher::description() const {
  std::string d;
  const config::OutputConfig& o = s_.cfg.output;
  if (shm_) d += "shm " + o.shm.name + " (" + std::to_string(o.shm.slots) + " slots, " +
                 std::to_string(shm_->size() >> 20) + " MiB)";
  if (udp_) d += std::string(d.empty() ? "" : ", ") + "UDP " + o.udp.address + ":" + std::to_string(o.udp.port);
  if (folder_) d += std::string(d.empty() ? "" : ", ") + "labels " + o.label_folder;
  return d;
}

void Publisher::publish(std::uint32_t ri) noexcept {
  Result& r = *s_.results[ri];
  const core::Frame& f = s_.frames[r.frame]->frame;
  const core::FrameReport& rep = r.report;
  const std::int64_t start_mono = mono_ns();
  const std::span<const std::uint8_t> labels(r.labels.data(), f.size());

  pitseg_slot_meta m{};
  m.point_count = static_cast<std::uint32_t>(f.size());
  m.frame_sequence = f.meta.sequence;
  m.stamp_utc_us = f.meta.stamp_utc_us;
  m.last_point_utc_us = f.meta.last_point_utc_us;
  m.reference_utc_us = f.meta.stamp_utc_us + reference_offset_us_;
  m.host_first_real_ns = f.meta.host_first_ns;
  m.host_last_real_ns = f.meta.host_last_ns;
  m.flags = r.flags;
  m.valid_points = rep.valid;
  m.ground = rep.ground;
  m.nonground = rep.nonground;
  m.unclassified = rep.unclassified;
  m.in_roi = rep.in_roi;
  m.fallback_points = rep.fallback_points;
  m.packets_expected = f.meta.packets_expected;
  m.packets_received = f.meta.packets_received;
  m.packets_missing = f.meta.packets_missing;
  m.fallback_reason = static_cast<std::uint8_t>(rep.fallback);
  m.registration_status = static_cast<std::uint8_t>(rep.registration.status);
  m.pose_status = static_cast<std::uint8_t>(rep.pose_status);
  m.nav_fix = static_cast<std::uint8_t>(rep.fix);
  m.return_mode = static_cast<std::uint8_t>(f.meta.return_mode);
  m.stage1_ok = rep.registration.stage1_ok ? 1 : 0;
  m.stage2_ok = rep.registration.stage2_ok ? 1 : 0;
  m.frames_skipped_before = r.skipped_before;
  m.registration_rms_m = rep.registration.rms;
  m.correction[0] = rep.registration.tz;
  m.correction[1] = rep.registration.roll_deg;
  m.correction[2] = rep.registration.pitch_deg;
  m.correction[3] = rep.registration.tx;
  m.correction[4] = rep.registration.ty;
  m.correction[5] = rep.registration.yaw_deg;
  const Eigen::Vector3d p = rep.pose.translation();
  const Eigen::Quaterniond q(rep.pose.linear());
  m.position[0] = p.x();
  m.position[1] = p.y();
  m.position[2] = p.z();
  m.orientation[0] = q.w();
  m.orientation[1] = q.x();
  m.orientation[2] = q.y();
  m.orientation[3] = q.z();
  m.t_deskew_ns = rep.times.deskew;
  m.t_map_ns = rep.times.map;
  m.t_roi_ns = rep.times.roi;
  m.t_registration_ns = rep.times.registration;
  m.t_background_ns = rep.times.background;
  m.t_fallback_ns = rep.times.fallback;
  m.t_total_ns = rep.times.total;
  m.t_queue_ns = r.queue_ns;
  m.t_nav_wait_ns = r.nav_wait_ns;
  m.t_handoff_ns = start_mono - r.core_done_mono_ns;

  if (shm_) {
    pub::ShmFrame sf;
    sf.meta = m;
    sf.labels = labels;
    const core::FrameView v = f.view();
    sf.x = v.x;
    sf.y = v.y;
    sf.z = v.z;
    sf.intensity = v.intensity;
    sf.time_us = v.time_us;
    const std::uint64_t truncated = shm_->truncated();
    shm_->publish(sf, real_ns(), mono_ns());
    if (shm_->truncated() != truncated) s_.counters.add(Ctr::kShmTruncated);
  }
  if (udp_) {
    pitseg_udp_frame_end e{};
    e.flags = m.flags;
    e.stamp_utc_us = m.stamp_utc_us;
    e.host_last_real_ns = m.host_last_real_ns;
    e.publish_real_ns = real_ns();
    e.valid_points = m.valid_points;
    e.ground = m.ground;
    e.nonground = m.nonground;
    e.unclassified = m.unclassified;
    e.in_roi = m.in_roi;
    e.fallback_points = m.fallback_points;
    e.fallback_reason = m.fallback_reason;
    e.registration_status = m.registration_status;
    e.pose_status = m.pose_status;
    e.nav_fix = m.nav_fix;
    e.frames_skipped_before = m.frames_skipped_before;
    e.position[0] = static_cast<float>(p.x());
    e.position[1] = static_cast<float>(p.y());
    e.position[2] = static_cast<float>(p.z());
    const Eigen::Vector3d fwd = rep.pose.linear().col(0);
    e.yaw_deg = static_cast<float>(std::atan2(fwd.y(), fwd.x()) * 180.0 / 3.14159265358979323846);
    e.publish_index = published_;
    const std::uint64_t errors = udp_->stats().send_errors;
    (void)udp_->publish_frame(f.meta.sequence, e, labels);
    s_.counters.set(Ctr::kUdpDatagrams, udp_->stats().datagrams);
    if (udp_->stats().send_errors != errors) s_.counters.add(Ctr::kUdpSendErrors, udp_->stats().send_errors - errors);
  }
  const std::int64_t done_real = real_ns();
  const std::int64_t done_mono = mono_ns();
  // Latency: the frame's last packet received -> its labels in shared memory and on the wire.
  const std::int64_t latency = done_real - f.meta.host_last_ns;
  summary_.latency.record(latency);
  interval_latency_.record(latency);
  summary_.core_time.record(rep.times.total);
  interval_core_.record(rep.times.total);
  summary_.nav_wait.record(r.nav_wait_ns);
  if (summary_.first_publish_mono_ns == 0) summary_.first_publish_mono_ns = done_mono;
  summary_.last_publish_mono_ns = done_mono;
  ++published_;
  s_.counters.add(Ctr::kFramesPublished);
  s_.published_any.store(true, std::memory_order_release);

  if (folder_) {
    const bool fallback = rep.fallback != core::FallbackReason::kNone;
    const char* reg = fallback ? core::to_string(rep.fallback) : core::to_string(rep.registration.status);
    const bool ok = folder_->write_frame(f.meta.sequence, f.meta.stamp_utc_us, f.meta.valid_points, fallback, reg, labels) &&
                    folder_->write_roi(f.meta.sequence, std::span<const float>(r.roi_xy.data(), 2 * r.roi_vertices));
    if (!ok) s_.counters.add(Ctr::kLabelWriteErrors);
  }
  // Back to their pools.
  if (!s_.free_from_pub.push(r.frame)) s_.counters.add(Ctr::kFramesDropped);
  (void)s_.results_free.push(ri);
}

void Publisher::compose_status(std::int64_t now, bool final) noexcept {
  const CounterValues c = s_.counters.snapshot();
  const double dt = std::max(1e-3, static_cast<double>(now - last_status_mono_) * 1e-9);
  auto delta = [&](Ctr k) { return value(c, k) - value(last_counters_, k); };
  pitseg_status st{};
  st.update_mono_ns = now;
  st.update_real_ns = real_ns();
  std::uint32_t flags = s_.core_flags.load(std::memory_order_relaxed);
  if (delta(Ctr::kDeadlineMisses) > 0) flags |= PITSEG_FLAG_DEADLINE_MISS;
  if (delta(Ctr::kFramesSkipped) + delta(Ctr::kFramesDropped) > 0) flags |= PITSEG_FLAG_FRAMES_LOST;
  if (s_.lidar_ended.load()) flags |= PITSEG_FLAG_INPUT_ENDED;
  if (final || s_.stop.load()) flags |= PITSEG_FLAG_STOPPING;
  st.flags = flags;
  switch (s_.cfg.mode) {
    case config::DaemonMode::kLive: st.mode = PITSEG_MODE_LIVE; break;
    case config::DaemonMode::kReplay: st.mode = PITSEG_MODE_REPLAY; break;
    case config::DaemonMode::kBench: st.mode = PITSEG_MODE_BENCH; break;
  }
  st.frames_received = value(c, Ctr::kFramesReceived);
  st.frames_published = value(c, Ctr::kFramesPublished);
  st.frames_skipped = value(c, Ctr::kFramesSkipped);
  st.frames_dropped = value(c, Ctr::kFramesDropped);
  st.deadline_misses = value(c, Ctr::kDeadlineMisses);
  st.packets_received = value(c, Ctr::kPacketsReceived);
  st.packets_missing = value(c, Ctr::kPacketsMissing);
  st.packets_rejected = value(c, Ctr::kMsopWrongLength) + value(c, Ctr::kMsopWrongMagic) + value(c, Ctr::kDifopRejected) +
                        value(c, Ctr::kOtherPort) + value(c, Ctr::kBadPsn) + value(c, Ctr::kDuplicates) +
                        value(c, Ctr::kLateDropped) + value(c, Ctr::kInconsistent);
  st.nav_samples = value(c, Ctr::kNavSamples);
  st.nav_rejected = value(c, Ctr::kNavRejected) + value(c, Ctr::kNavRingFull);
  st.frames_fallback = value(c, Ctr::kFramesFallback);
  st.output_errors = value(c, Ctr::kUdpSendErrors) + value(c, Ctr::kLabelWriteErrors);
  const double interval_s = static_cast<double>(s_.cfg.output.status_interval_ms) * 1e-3;
  if (final && dt < 0.5 * interval_s) {
    // A short last interval says little: keep the previous rates and percentiles.
    const pitseg_status prev = s_.board.read();
    st.frame_rate_hz = prev.frame_rate_hz;
    st.publish_rate_hz = prev.publish_rate_hz;
    st.nav_rate_hz = prev.nav_rate_hz;
    st.latency_p50_ms = prev.latency_p50_ms;
    st.latency_p99_ms = prev.latency_p99_ms;
    st.latency_max_ms = prev.latency_max_ms;
    st.core_p99_ms = prev.core_p99_ms;
  } else {
    st.frame_rate_hz = static_cast<float>(static_cast<double>(delta(Ctr::kFramesReceived)) / dt);
    st.publish_rate_hz = static_cast<float>(static_cast<double>(delta(Ctr::kFramesPublished)) / dt);
    st.nav_rate_hz = static_cast<float>(static_cast<double>(delta(Ctr::kNavSamples)) / dt);
    st.latency_p50_ms = static_cast<float>(interval_latency_.percentile_ms(0.5));
    st.latency_p99_ms = static_cast<float>(interval_latency_.percentile_ms(0.99));
    st.latency_max_ms = static_cast<float>(interval_latency_.max_ms());
    st.core_p99_ms = static_cast<float>(interval_core_.percentile_ms(0.99));
  }
  st.nav_fix = static_cast<std::uint8_t>(s_.nav_fix.load(std::memory_order_relaxed));
  st.tiles_loaded = s_.tiles_loaded.load(std::memory_order_relaxed);
  if (shm_) shm_->write_status(st);
  if (udp_ && !udp_->publish_status(published_, st)) s_.counters.add(Ctr::kUdpSendErrors);
  s_.board.write(st);
  interval_latency_.clear();
  interval_core_.clear();
  last_counters_ = c;
  last_status_mono_ = now;
}

void Publisher::run() {
  const std::int64_t interval = std::int64_t{s_.cfg.output.status_interval_ms} * kNsPerMs;
  const std::int64_t heartbeat = std::min<std::int64_t>(s_.period_ns, 100 * kNsPerMs);
  last_status_mono_ = mono_ns();
  last_counters_ = s_.counters.snapshot();
  std::int64_t next_status = last_status_mono_ + interval;
  compose_status(last_status_mono_, false);
  for (;;) {
    const std::int64_t now0 = mono_ns();
    (void)s_.publisher_wake.wait_until(std::min(next_status, now0 + heartbeat));
    std::uint32_t ri = 0;
    while (s_.publish.pop(ri)) publish(ri);
    const std::int64_t now = mono_ns();
    if (shm_) shm_->heartbeat(s_.core_heartbeat_mono.load(std::memory_order_acquire));
    if (now >= next_status) {
      compose_status(now, false);
      next_status += interval;
      if (next_status <= now) next_status = now + interval;
    }
    const bool done = s_.core_done.load(std::memory_order_acquire) && s_.publish.empty();
    if (done || s_.stop.load(std::memory_order_relaxed)) {
      while (s_.publish.pop(ri)) publish(ri);
      compose_status(mono_ns(), true);
      if (shm_) shm_->mark_stopped();
      if (done) s_.finished.store(true, std::memory_order_release);
      return;
    }
  }
}

}  // namespace pitseg::daemon::detail
