#pragma once
// Test helper: a small recording folder (docs/formats.md "A recording") of a truck driving along
// an analytic haul road, written with the drivers' own encoders so the daemon and `pitseg run`
// read it as they would a simulator run:
//   lidar.pcap       MSOP packets (M1 single return, 630 per frame, 10 Hz), point times per packet
//   nav.gpchc        $GPCHC at nav_rate_hz, RTK fixed, from PoseConverter::to_nav_sample()
//   nav.candump.log  the same epochs as CGI-610 CAN frames (when with_can)
//   rig.yaml         the scene rig (lidar 4 m ahead, 3.5 m up, pitched 10 deg down)
// World (map frame = ENU, the road runs east): road z = 0 for |y| <= 10 m, berms rising at 1:2 to
// 2 m at |y| = 14 m, a bench at z = 2 m beyond, and a 4 x 4 x 4 m box (a parked truck) on the road
// at x = box_x .. box_x + 4, y = -1 .. 3. The truck drives along y = 0 at speed_mps.

#include <Eigen/Geometry>
#include <cmath>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <limits>
#include <numbers>
#include <string>
#include <vector>

#include "pitseg/config/rig_yaml.hpp"
#include "pitseg/core/rig.hpp"
#include "pitseg/drivers/can/candump.hpp"
#include "pitseg/drivers/cgi610/can_encoder.hpp"
#include "pitseg/drivers/cgi610/encoder.hpp"
#include "pitseg/drivers/cgi610/pose_converter.hpp"
#include "pitseg/drivers/net/pcap_writer.hpp"
#include "pitseg/drivers/rsm1/encoder.hpp"

namespace pitseg::test {

struct RecordingSpec {
  int frames = 30;
  double speed_mps = 5.0;
  double start_x = 0.0;                          // vehicle x at the first frame
  double box_x = 40.0;                           // world x of the parked truck's near face
  double nav_rate_hz = 20.0;
  double nav_lead_s = 1.0;                       // nav starts this long before the lidar
  double nav_tail_s = 1.0;                       // and ends this long after it
  std::int64_t t0_us = 1'715'652'000'000'000;    // 2024-05-14T02:00:00Z, first packet
  bool with_can = false;
};

inline core::Rig recording_rig() {
  core::Rig rig;
  rig.origin = {-23.36, 119.73, 600.0};
  rig.vehicle_from_lidar = Eigen::Isometry3d::Identity();
  rig.vehicle_from_lidar.linear() = core::rotation_from_rpy_deg(0.0, 10.0, 0.0);
  rig.vehicle_from_lidar.translation() = Eigen::Vector3d(4.0, 0.0, 3.5);
  return rig;
}

// Distance along direction d from o to the scene (infinity: no hit). Vehicle-independent world.
inline double cast_world(const Eigen::Vector3d& o, const Eigen::Vector3d& d, double box_x) {
  double best = std::numeric_limits<double>::infinity();
  auto take = [&](double t) {
    if (t > 1e-6 && t < best) best = t;
  };
  if (d.z() < 0.0) {
    const double t = -o.z() / d.z();
    if (std::abs(o.y() + t * d.y()) <= 10.0) take(t);
    const double tb = (2.0 - o.z()) / d.z();
    if (std::abs(o.y() + tb * d.y()) >= 14.0) take(tb);
  }
  for (const double side : {1.0, -1.0}) {  // slope z = 0.5 (side * y - 10) for 10 <= side * y <= 14
    const double den = d.z() - 0.5 * side * d.y();
    if (std::abs(den) > 1e-12) {
      const double t = (0.5 * (side * o.y() - 10.0) - o.z()) / den;
      const double y = side * (o.y() + t * d.y());
      if (y >= 10.0 && y <= 14.0) take(t);
    }
  }
  const double lo[3] = {box_x, -1.0, 0.0};
  const double hi[3] = {box_x + 4.0, 3.0, 4.0};
  double t0 = 0.0, t1 = std::numeric_limits<double>::infinity();
  bool box = true;
  for (int a = 0; a < 3 && box; ++a) {
    if (std::abs(d[a]) < 1e-12) {
      box = o[a] >= lo[a] && o[a] <= hi[a];
      continue;
    }
    double ta = (lo[a] - o[a]) / d[a], tb = (hi[a] - o[a]) / d[a];
    if (ta > tb) std::swap(ta, tb);
    t0 = std::max(t0, ta);
    t1 = std::min(t1, tb);
    box = t0 <= t1;
  }
  if (box) take(t0);
  return best;
}

inline Eigen::Isometry3d vehicle_pose(const RecordingSpec& s, std::int64_t utc_us) {
  Eigen::Isometry3d t = Eigen::Isometry3d::Identity();
  t.translation().x() = s.start_x + s.speed_mps * static_cast<double>(utc_us - s.t0_us) * 1e-6;
  return t;
}

/// Writes the recording; returns the frame stamps (first packet's sensor time, µs).
inline std::vector<std::int64_t> write_recording(const std::filesystem::path& dir, const RecordingSpec& s) {
  namespace fs = std::filesystem;
  fs::create_directories(dir);
  const core::Rig rig = recording_rig();
  {
    std::ofstream r(dir / "rig.yaml");
    r << config::format_rig(rig);
  }
  constexpr double kDeg = std::numbers::pi / 180.0;
  std::vector<std::int64_t> stamps;
  drivers::net::PcapWriter pcap({(dir / "lidar.pcap").string()});
  drivers::rsm1::MsopBuilder b;
  for (int f = 0; f < s.frames; ++f) {
    const std::int64_t stamp = s.t0_us + std::int64_t{f} * 100'000;
    stamps.push_back(stamp);
    if (f % 10 == 0) {
      drivers::rsm1::DifopInfo info;
      const auto difop = drivers::rsm1::make_difop(info);
      pcap.write_udp(0xC0A801C8, 7788, 0xC0A80166, 7788, difop, stamp * 1000);
    }
    for (std::uint16_t psn = 1; psn <= 630; ++psn) {
      const std::int64_t pt = stamp + static_cast<std::int64_t>((psn - 1) * 158.7);
      b.clear();
      b.set_header(psn, 0x04, 0x02, pt, 40);
      const Eigen::Isometry3d map_from_lidar = vehicle_pose(s, pt) * rig.vehicle_from_lidar;
      for (std::size_t blk = 0; blk < 25; ++blk) {
        b.set_block(blk, static_cast<std::uint8_t>(blk * 6), 0);
        for (std::size_t ch = 0; ch < 5; ++ch) {
          const std::size_t k = (psn - 1U) * 125U + blk * 5U + ch;
          const double az = -60.0 + 120.0 * static_cast<double>(k % 375) / 374.0;
          const double el = 12.5 - 25.0 * static_cast<double>(k / 375) / 209.0;
          const Eigen::Vector3d ds(std::cos(el * kDeg) * std::cos(az * kDeg), std::cos(el * kDeg) * std::sin(az * kDeg),
                                   std::sin(el * kDeg));
          const double t = cast_world(map_from_lidar.translation(), map_from_lidar.linear() * ds, s.box_x);
          if (!(t <= 190.0)) {
            b.set_channel_raw(blk, ch, 0, 32768, 32768, 0);
            continue;
          }
          b.set_channel(blk, ch, t, el, az, 100);
        }
      }
      pcap.write_udp(0xC0A801C8, 6699, 0xC0A80166, 6699, b.bytes(), pt * 1000 + 200'000);
    }
  }
  pcap.close();

  // Navigation: what the unit reports for the true pose, on its own time grid.
  const drivers::cgi610::PoseConverter conv(rig);
  const auto step_us = static_cast<std::int64_t>(std::llround(1e6 / s.nav_rate_hz));
  const std::int64_t first = s.t0_us - static_cast<std::int64_t>(s.nav_lead_s * 1e6);
  const std::int64_t last = s.t0_us + std::int64_t{s.frames} * 100'000 + static_cast<std::int64_t>(s.nav_tail_s * 1e6);
  std::ofstream nav(dir / "nav.gpchc", std::ios::binary);
  std::ofstream can;
  if (s.with_can) can.open(dir / "nav.candump.log");
  drivers::cgi610::CanConfig cc;
  cc.leap_seconds = rig.leap_seconds;
  std::array<drivers::can::CanFrame, drivers::cgi610::kMaxCanFramesPerEpoch> frames{};
  for (std::int64_t t = first - first % step_us; t <= last; t += step_us) {
    drivers::cgi610::NavSample n =
        conv.to_nav_sample(vehicle_pose(s, t), t, Eigen::Vector3d(s.speed_mps, 0.0, 0.0));
    nav << drivers::cgi610::format_gpchc(n);
    if (s.with_can) {
      n.source = drivers::cgi610::NavSource::kCan;
      const std::size_t k = drivers::cgi610::encode_can_epoch(n, cc, frames);
      for (std::size_t i = 0; i < k; ++i) {
        frames[i].stamp_ns = t * 1000 + 2'000'000 + static_cast<std::int64_t>(i) * 250'000;
        can << drivers::can::format_candump_line(frames[i], "can0") << '\n';
      }
    }
  }
  return stamps;
}

}  // namespace pitseg::test
