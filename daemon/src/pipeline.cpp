#include "pitseg/daemon/pipeline.hpp"

#include <spdlog/spdlog.h>

#include <cmath>
#include <stdexcept>
#include <thread>

#include "core_loop.hpp"
#include "lidar_input.hpp"
#include "nav_input.hpp"
#include "pitseg/config/map_files.hpp"
#include "pitseg/config/rig_yaml.hpp"
#include "pitseg/daemon/clock.hpp"
#include "pitseg/daemon/realtime.hpp"
#include "pitseg/drivers/net/pcap_source.hpp"
#include "pitseg/drivers/publish/flag_names.hpp"
#include "pitseg/drivers/rsm1/msop.hpp"
#include "publisher.hpp"
#include "shared.hpp"

namespace pitseg::daemon {

std::string format_flags(std::uint32_t flags) { return drivers::publish::flag_names(flags); }

std::string format_status_line(const pitseg_status& st) {
  static constexpr const char* kFix[] = {"none", "dead-reckoning", "single", "dgps", "rtk-float", "rtk-fixed"};
  char buf[512];
  std::snprintf(buf, sizeof(buf),
                "%.1f frames/s in, %.1f/s published, latency p50 %.1f p99 %.1f ms, core p99 %.1f ms, "
                "skipped %llu, dropped %llu, deadline misses %llu, nav %.1f/s %s",
                static_cast<double>(st.frame_rate_hz), static_cast<double>(st.publish_rate_hz),
                static_cast<double>(st.latency_p50_ms), static_cast<double>(st.latency_p99_ms),
                static_cast<double>(st.core_p99_ms), static_cast<unsigned long long>(st.frames_skipped),
                static_cast<unsigned long long>(st.frames_dropped), static_cast<unsigned long long>(st.deadline_misses),
                static_cast<double>(st.nav_rate_hz), st.nav_fix < 6 ? kFix[st.nav_fix] : "?");
  const std::string flags = format_flags(st.flags);
  return std::string(buf) + "; " + (flags.empty() ? "ok" : "degraded: " + flags);
}

namespace {

// Replay loop: the time shift per pass, from the capture's first and last MSOP sensor times,
// rounded up to whole frames.
std::int64_t loop_span_us(const std::string& pcap, std::uint16_t msop_port) {
  namespace net = drivers::net;
  net::PcapSource src({pcap, {msop_port}, 0.0});
  net::Datagram d;
  std::int64_t first = 0, last = 0;
  bool any = false;
  while (src.next(d, std::chrono::milliseconds(0)) == net::ReadStatus::kOk) {
    drivers::rsm1::MsopHeader h;
    if (drivers::rsm1::decode_msop_header(d.payload, h) != drivers::rsm1::MsopStatus::kOk) continue;
    const std::int64_t t = h.time_us();
    if (!any) first = last = t;
    first = std::min(first, t);
    last = std::max(last, t);
    any = true;
  }
  if (!any) throw std::runtime_error(pcap + ": no MSOP packets (replay.loop needs a lidar capture)");
  constexpr std::int64_t kFrameUs = 100'000;
  return (last - first + kFrameUs + kFrameUs - 1) / kFrameUs * kFrameUs;
}

}  // namespace

struct Pipeline::Impl {
  explicit Impl(const config::DaemonConfig& cfg) : s(cfg) {
    const core::Rig rig = config::load_rig(cfg.rig);
    std::unique_ptr<config::FileTileLoader> loader;
    std::unique_ptr<core::PriorMap> map;
    if (!cfg.map.empty()) {
      const config::MapFolderInfo info = config::load_map_info(cfg.map);
      const double d = std::hypot(info.meta.origin.latitude_deg - rig.origin.latitude_deg,
                                  info.meta.origin.longitude_deg - rig.origin.longitude_deg);
      if (d > 1e-7) {
        throw std::runtime_error("map: the map's origin (" + cfg.map + "/map.yaml) differs from the rig's (" +
                                 cfg.rig + "): they must describe the same site frame");
      }
      loader = std::make_unique<config::FileTileLoader>(cfg.map);
      map = std::make_unique<core::PriorMap>(info.meta, *loader);
      map_description = "map " + cfg.map + " (" + std::to_string(info.meta.tiles.size()) + " tiles of " +
                        std::to_string(info.meta.tile_size()) + " m)";
    } else {
      map_description = "no map (every frame falls back)";
    }
    if (cfg.mode == config::DaemonMode::kReplay && cfg.replay.loop) {
      s.loop_span_us = loop_span_us(cfg.lidar.pcap, cfg.lidar.msop_port);
    }
    core = std::make_unique<detail::CoreLoop>(s, rig, std::move(loader), std::move(map));
    publisher = std::make_unique<detail::Publisher>(s);
    nav = std::make_unique<detail::NavInput>(s, rig);
    lidar = std::make_unique<detail::LidarInput>(s);
  }

  template <typename Body>
  std::thread spawn(const std::string& name, const config::ThreadRtConfig& rt, Body body) {
    return std::thread([name, rt, body]() {
      const std::string w = setup_thread(name, rt);
      if (!w.empty()) spdlog::warn("realtime: {}", w);
      try {
        body();
      } catch (const std::exception& e) {
        spdlog::critical("{} thread: {}", name, e.what());
      }
    });
  }

  detail::Shared s;
  std::string map_description;
  std::unique_ptr<detail::CoreLoop> core;
  std::unique_ptr<detail::Publisher> publisher;
  std::unique_ptr<detail::NavInput> nav;
  std::unique_ptr<detail::LidarInput> lidar;
  std::vector<std::thread> threads;
  bool started = false;
};

Pipeline::Pipeline(const config::DaemonConfig& config) : impl_(std::make_unique<Impl>(config)) {}

Pipeline::~Pipeline() {
  request_stop();
  join();
}

void Pipeline::start() {
  Impl& m = *impl_;
  if (m.started) return;
  m.started = true;
  const config::RealtimeConfig& rt = m.s.cfg.realtime;
  detail::CoreLoop* core = m.core.get();
  detail::Publisher* pub = m.publisher.get();
  detail::NavInput* nav = m.nav.get();
  detail::LidarInput* lidar = m.lidar.get();
  m.threads.push_back(m.spawn("core", rt.core, [core] { core->run(); }));
  m.threads.push_back(m.spawn("publish", rt.publish, [pub] { pub->run(); }));
  m.threads.push_back(m.spawn("nav", rt.nav, [nav] { nav->run(); }));
  m.threads.push_back(m.spawn("lidar", rt.lidar, [lidar] { lidar->run(); }));
}

void Pipeline::request_stop() noexcept {
  impl_->s.stop.store(true);
  impl_->s.core_wake.set();
  impl_->s.publisher_wake.set();
}

void Pipeline::join() {
  for (auto& t : impl_->threads) {
    if (t.joinable()) t.join();
  }
  impl_->threads.clear();
}

bool Pipeline::finished() const noexcept {
  return impl_->s.finished.load(std::memory_order_acquire) || impl_->s.failed.load(std::memory_order_acquire);
}
bool Pipeline::failed() const noexcept { return impl_->s.failed.load(std::memory_order_acquire); }
bool Pipeline::published_any() const noexcept { return impl_->s.published_any.load(std::memory_order_acquire); }
std::int64_t Pipeline::core_heartbeat_mono_ns() const noexcept {
  return impl_->s.core_heartbeat_mono.load(std::memory_order_acquire);
}
pitseg_status Pipeline::status() const noexcept { return impl_->s.board.read(); }
CounterValues Pipeline::counters() const noexcept { return impl_->s.counters.snapshot(); }
std::uint64_t Pipeline::epoch() const noexcept { return impl_->publisher->epoch(); }
const RunSummary& Pipeline::summary() const noexcept { return impl_->publisher->summary(); }

std::string Pipeline::describe() const {
  const Impl& m = *impl_;
  return std::string("mode ") + config::to_string(m.s.cfg.mode) + "; " + m.lidar->description() + "; " +
         m.nav->description() + "; " + m.map_description + "; out: " + m.publisher->description();
}

}  // namespace pitseg::daemon
