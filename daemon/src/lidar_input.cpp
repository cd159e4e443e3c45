#include "lidar_input.hpp"

#include <spdlog/spdlog.h>

#include <algorithm>

#include "pitseg/daemon/clock.hpp"
#include "pitseg/drivers/net/pcap_source.hpp"
#include "pitseg/drivers/net/udp_source.hpp"
#include "pitseg/drivers/rsm1/msop.hpp"

namespace pitseg::daemon::detail {

namespace net = drivers::net;
namespace rsm1 = drivers::rsm1;

LidarInput::LidarInput(Shared& s) : s_(s) {
  open_source();
  rsm1::ReceiverConfig rc;
  rc.msop_port = msop_port_;
  rc.difop_port = s_.cfg.lidar.difop_port;
  if (auto* udp = dynamic_cast<net::UdpSource*>(source_.get()); udp != nullptr) {
    const auto ports = udp->bound_ports();
    if (ports.size() == 2) {
      rc.msop_port = ports[0];
      rc.difop_port = ports[1];
    }
  }
  msop_port_ = rc.msop_port;
  receiver_ = std::make_unique<rsm1::Receiver>(rc, *this);
  if (s_.cfg.mode != config::DaemonMode::kReplay) {
    description_ = "lidar UDP " + s_.cfg.lidar.bind_address + " MSOP " + std::to_string(rc.msop_port) +
                   " DIFOP " + std::to_string(rc.difop_port);
    if (!s_.cfg.lidar.multicast_group.empty()) description_ += " group " + s_.cfg.lidar.multicast_group;
  }
}

LidarInput::~LidarInput() = default;

void LidarInput::open_source() {
  const config::LidarInputConfig& c = s_.cfg.lidar;
  msop_port_ = c.msop_port;
  if (s_.cfg.mode == config::DaemonMode::kReplay) {
    // Paced here, not by the source: one clock for lidar and nav, and stop within 10 ms.
    source_ = std::make_unique<net::PcapSource>(net::PcapSourceConfig{c.pcap, {c.msop_port, c.difop_port}, 0.0});
    char speed[32];
    std::snprintf(speed, sizeof(speed), "%gx", s_.cfg.replay.speed);
    description_ = "lidar replay " + c.pcap + " at " + speed + (s_.cfg.replay.loop ? ", looping" : "");
    return;
  }
  net::UdpSourceConfig u;
  u.bind_address = c.bind_address;
  u.ports = {c.msop_port, c.difop_port};
  u.multicast_group = c.multicast_group;
  u.multicast_interface = c.multicast_interface;
  u.receive_buffer_bytes = c.receive_buffer_bytes;
  auto udp = std::make_unique<net::UdpSource>(u);
  if (udp->granted_receive_buffer() < c.receive_buffer_bytes / 2) {
    spdlog::warn("lidar: the kernel granted a {} byte receive buffer of the {} asked for (raise net.core.rmem_max)",
                 udp->granted_receive_buffer(), c.receive_buffer_bytes);
  }
  source_ = std::move(udp);
}

core::Frame* LidarInput::acquire_frame() noexcept {
  std::uint32_t i = 0;
  if (spare_count_ > 0) {
    i = spare_[--spare_count_];
  } else if (!s_.free_from_pub.pop(i) && !s_.free_from_core.pop(i)) {
    return nullptr;  // the assembler drops this frame and counts it
  }
  core::Frame& f = s_.frames[i]->frame;
  f.meta = core::FrameMeta{};
  return &f;
}

void LidarInput::frame_ready(core::Frame& frame) noexcept {
  std::uint32_t i = 0;
  while (i < s_.frames.size() && &s_.frames[i]->frame != &frame) ++i;
  if (i == s_.frames.size()) return;
  s_.frames[i]->ready_mono_ns = mono_ns();
  s_.counters.add(Ctr::kFramesReceived);
  if (!frame.meta.complete) s_.counters.add(Ctr::kFramesIncomplete);
  if (!s_.ready.push(i)) {
    s_.counters.add(Ctr::kFramesDropped);
    if (spare_count_ < std::size(spare_)) spare_[spare_count_++] = i;
    return;
  }
  if (s_.cfg.core.wake_on_frame) s_.core_wake.set();
}

void LidarInput::mirror_stats() noexcept {
  const rsm1::ReceiverStats& r = receiver_->stats();
  const rsm1::AssemblerStats& a = receiver_->assembler_stats();
  const net::SourceStats& src = source_->stats();
  Counters& c = s_.counters;
  c.set(Ctr::kDatagrams, r.datagrams);
  c.set(Ctr::kPacketsReceived, r.msop);
  c.set(Ctr::kMsopWrongLength, r.msop_wrong_length);
  c.set(Ctr::kMsopWrongMagic, r.msop_wrong_magic + r.msop_is_difop);
  c.set(Ctr::kDifopRejected, r.difop_wrong_length + r.difop_wrong_magic + r.difop_is_msop);
  c.set(Ctr::kOtherPort, r.other_port + src.other_port);
  c.set(Ctr::kBadPsn, a.bad_psn);
  c.set(Ctr::kDuplicates, a.duplicates);
  c.set(Ctr::kLateDropped, a.late_dropped);
  c.set(Ctr::kInconsistent, a.inconsistent);
  c.set(Ctr::kPacketsMissing, a.packets_missing);
  c.set(Ctr::kLidarSourceErrors, src.receive_errors + src.truncated + src.bad_header);
}

// Replay: waits until the datagram is due, shifts loop passes, stamps the host time.
bool LidarInput::replay_step(net::Datagram& d) noexcept {
  const std::int64_t shift_us = pass_ * s_.loop_span_us;
  if (!s_.clock.wait_until(d.stamp_ns + shift_us * 1000, s_.stop)) return false;
  if (shift_us != 0 && d.dst_port == msop_port_ && d.payload.size() == rsm1::kMsopLen) {
    std::copy(d.payload.begin(), d.payload.end(), patched_.begin());
    std::uint8_t* p = patched_.data();
    const std::int64_t t = static_cast<std::int64_t>(rsm1::load_be48(p + rsm1::kOffSeconds)) * 1'000'000 +
                           rsm1::load_be32(p + rsm1::kOffMicros) + shift_us;
    rsm1::store_be48(p + rsm1::kOffSeconds, static_cast<std::uint64_t>(t / 1'000'000));
    rsm1::store_be32(p + rsm1::kOffMicros, static_cast<std::uint32_t>(t % 1'000'000));
    d.payload = patched_;
  }
  d.stamp_ns = real_ns();  // the daemon received it now
  return true;
}

void LidarInput::run() {
  const bool replay = s_.cfg.mode == config::DaemonMode::kReplay;
  net::Datagram d;
  std::uint64_t n = 0;
  std::uint64_t no_buffer_seen = 0;
  while (!s_.stop.load(std::memory_order_relaxed)) {
    const net::ReadStatus st = source_->next(d, std::chrono::milliseconds(20));
    if (st == net::ReadStatus::kOk) {
      if (replay && !replay_step(d)) break;
      receiver_->on_datagram(d);
      if ((++n & 63U) == 0) mirror_stats();
    } else if (st == net::ReadStatus::kTimeout) {
      mirror_stats();
    } else {
      if (st == net::ReadStatus::kError) {
        spdlog::error("lidar: {}", source_->error());
        s_.counters.add(Ctr::kLidarSourceErrors);
        if (!replay) s_.failed.store(true);
      } else if (!source_->error().empty()) {
        spdlog::warn("lidar: {}", source_->error());
      }
      if (replay && s_.cfg.replay.loop && st == net::ReadStatus::kEnd && n > 0) {
        mirror_stats();
        ++pass_;
        try {
          open_source();
        } catch (const std::exception& e) {
          spdlog::error("lidar: reopening the capture for the next pass: {}", e.what());
          break;
        }
        continue;
      }
      break;
    }
    const std::uint64_t nb = receiver_->assembler_stats().frames_no_buffer;
    if (nb != no_buffer_seen) {
      // A frame the assembler had no buffer for arrived and was lost: received and dropped, so
      // that received = published + skipped + dropped holds under overload too.
      s_.counters.add(Ctr::kFramesReceived, nb - no_buffer_seen);
      s_.counters.add(Ctr::kFramesDropped, nb - no_buffer_seen);
      no_buffer_seen = nb;
    }
  }
  if (!s_.stop.load()) receiver_->flush();
  mirror_stats();
  const std::uint64_t nb = receiver_->assembler_stats().frames_no_buffer;
  if (nb != no_buffer_seen) {
    s_.counters.add(Ctr::kFramesReceived, nb - no_buffer_seen);
    s_.counters.add(Ctr::kFramesDropped, nb - no_buffer_seen);
  }
  s_.lidar_ended.store(true);
  s_.core_wake.set();
}

}  // namespace pitseg::daemon::detail
