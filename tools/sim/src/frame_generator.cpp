#include "pitseg/sim/frame_generator.hpp"

#include <cmath>
#include <cstring>

#include "pitseg/core/frame.hpp"
#include "pitseg/core/labels.hpp"
#include "pitseg/drivers/rsm1/encoder.hpp"

namespace pitseg::sim {

namespace {
constexpr std::uint8_t kWaveStrongest = 0x04;
constexpr std::uint8_t kSyncPtp = 0x02;
}  // namespace

FrameGenerator::FrameGenerator(const ScanPattern& pattern, const World& world,
                               const LidarModel& lidar, const PoseTable& poses,
                               const Eigen::Isometry3d& vehicle_from_lidar,
                               std::int64_t start_utc_us, std::uint64_t run_seed, bool survey)
    : pattern_(pattern),
      world_(world),
      lidar_(lidar),
      poses_(poses),
      vehicle_from_lidar_(vehicle_from_lidar),
      start_utc_us_(start_utc_us),
      seed_(run_seed),
      survey_(survey) {}

void FrameGenerator::generate(std::size_t frame, FrameObjects& scratch, FrameData& out) const {
  constexpr std::size_t kPoints = ScanPattern::kFirings * ScanPattern::kChannels;
  constexpr std::size_t kMsop = drivers::rsm1::kMsopLen;
  out.frame = frame;
  out.packets.resize(ScanPattern::kPackets * kMsop);
  out.packet_utc_us.resize(ScanPattern::kPackets);
  out.labels.assign(kPoints, 0);
  out.semantics.assign(kPoints, 0);
  out.valid = 0;
  const std::int64_t t_frame = frame_start_us(frame);
  out.stamp_utc_us = t_frame;
  const double rel0 = static_cast<double>(t_frame - start_utc_us_) * 1e-6;
  world_.objects().prepare(rel0, rel0 + 0.1, survey_, scratch);
  const LidarSpec& ls = lidar_.spec();
  drivers::rsm1::MsopBuilder builder;
  for (std::size_t psn = 1; psn <= ScanPattern::kPackets; ++psn) {
    const std::int64_t t_pkt = t_frame + ScanPattern::packet_offset_us(psn);
    out.packet_utc_us[psn - 1] = t_pkt;
    const double minutes = static_cast<double>(t_pkt - start_utc_us_) * 1e-6 / 60.0;
    const int temp = static_cast<int>(std::lround(ls.temperature_c + ls.temperature_drift_c_per_min * minutes));
    builder.clear();
    builder.set_header(static_cast<std::uint16_t>(psn), kWaveStrongest, kSyncPtp, t_pkt, temp);
    for (std::size_t b = 0; b < ScanPattern::kBlocks; ++b) {
      const std::uint8_t off = ScanPattern::block_offset_us(b);
      builder.set_block(b, off, 0);
      const std::size_t k = (psn - 1) * ScanPattern::kBlocks + b;
      const double tf = static_cast<double>(t_pkt + off - start_utc_us_) * 1e-6;
      const Eigen::Isometry3d sensor = poses_.at(tf) * vehicle_from_lidar_;
      const Eigen::Matrix3d& r = sensor.linear();
      const Eigen::Vector3d o = sensor.translation();
      const double origin[3] = {o.x(), o.y(), o.z()};
      Rng rng(hash_seed(seed_, frame, k));
      for (std::size_t c = 0; c < ScanPattern::kChannels; ++c) {
        const auto& ds = pattern_.direction(k, c);
        const Eigen::Vector3d dw = r * Eigen::Vector3d(ds[0], ds[1], ds[2]);
        const double dir[3] = {dw.x(), dw.y(), dw.z()};
        WorldHit hit;
        const bool any = world_.cast(scratch, origin, dir, 0.05, ls.max_range_m + 2.0, tf, hit);
        const double dust = lidar_.dust_distance(any ? hit.t : 1e9, rng);
        if (dust > 0.0) {
          hit.t = dust;
          hit.nx = -dir[0];
          hit.ny = -dir[1];
          hit.nz = -dir[2];
          hit.semantic = Semantic::kDust;
          hit.cls = 2;
          hit.reflectivity = 0.08F;
          hit.retro = false;
          const double x = origin[0] + dust * dir[0];
          const double y = origin[1] + dust * dir[1];
          const auto& tr = world_.terrain();
          hit.drivable = tr.contains(x, y) && (tr.flags_at(x, y) & kFlagDrivable) != 0;
        }
        const Measurement m = lidar_.measure(any || dust > 0.0 ? &hit : nullptr, dir, rng);
        builder.set_channel_raw(b, c, m.range_raw, pattern_.elevation_raw(k, c),
                                pattern_.azimuth_raw(k, c), m.intensity);
        const std::size_t idx = (psn - 1) * core::kPointsPerPacket + b * ScanPattern::kChannels + c;
        out.labels[idx] = m.label;
        out.semantics[idx] = static_cast<std::uint16_t>(m.semantic);
        if (m.range_raw != 0) ++out.valid;
      }
    }
    std::memcpy(out.packets.data() + (psn - 1) * kMsop, builder.bytes().data(), kMsop);
  }
}

}  // namespace pitseg::sim
