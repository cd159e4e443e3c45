#include "pitseg/core/deskew.hpp"

#include <algorithm>

namespace pitseg::core {

namespace {
// out = r * in + t over [begin, end): one straight loop, vectorised (in its own function GCC 12
// vectorises it; inlined into the packet walk it did not).
[[gnu::noinline]] void transform_range(const float* __restrict x, const float* __restrict y,
                                       const float* __restrict z, float* __restrict ox,
                                       float* __restrict oy, float* __restrict oz,
                                       std::size_t begin, std::size_t end,
                                       const Eigen::Isometry3d& t) noexcept {
  const Eigen::Matrix3f r = t.linear().cast<float>();
  const float r00 = r(0, 0), r01 = r(0, 1), r02 = r(0, 2);
  const float r10 = r(1, 0), r11 = r(1, 1), r12 = r(1, 2);
  const float r20 = r(2, 0), r21 = r(2, 1), r22 = r(2, 2);
  const auto tx = static_cast<float>(t.translation().x());
  const auto ty = static_cast<float>(t.translation().y());
  const auto tz = static_cast<float>(t.translation().z());
  for (std::size_t i = begin; i < end; ++i) {
    const float px = x[i], py = y[i], pz = z[i];
    ox[i] = r00 * px + r01 * py + r02 * pz + tx;
    oy[i] = r10 * px + r11 * py + r12 * pz + ty;
    oz[i] = r20 * px + r21 * py + r22 * pz + tz;
  }
}
// The same in place (three distinct arrays, each read and written at the same index).
[[gnu::noinline]] void transform_in_place(float* __restrict x, float* __restrict y,
                                          float* __restrict z, std::size_t n,
                                          const Eigen::Isometry3d& t) noexcept {
  const Eigen::Matrix3f r = t.linear().cast<float>();
  const float r00 = r(0, 0), r01 = r(0, 1), r02 = r(0, 2);
  const float r10 = r(1, 0), r11 = r(1, 1), r12 = r(1, 2);
  const float r20 = r(2, 0), r21 = r(2, 1), r22 = r(2, 2);
  const auto tx = static_cast<float>(t.translation().x());
  const auto ty = static_cast<float>(t.translation().y());
  const auto tz = static_cast<float>(t.translation().z());
  for (std::size_t i = 0; i < n; ++i) {
    const float px = x[i], py = y[i], pz = z[i];
    x[i] = r00 * px + r01 * py + r02 * pz + tx;
    y[i] = r10 * px + r11 * py + r12 * pz + ty;
    z[i] = r20 * px + r21 * py + r22 * pz + tz;
  }
}
}  // namespace

void transform_points(std::span<float> x, std::span<float> y, std::span<float> z, std::size_t n,
                      const Eigen::Isometry3d& t) noexcept {
  transform_in_place(x.data(), y.data(), z.data(), std::min({n, x.size(), y.size(), z.size()}), t);
}

std::uint32_t deskew_to_map(const FrameView& f, std::span<const std::uint32_t> valid,
                            const PoseBuffer& poses, const Eigen::Isometry3d& reference,
                            const Eigen::Isometry3d& vehicle_from_lidar, bool deskew,
                            std::span<float> mx, std::span<float> my, std::span<float> mz) noexcept {
  const std::int64_t stamp = f.meta != nullptr ? f.meta->stamp_utc_us : 0;
  const Eigen::Isometry3d ref_lidar = reference * vehicle_from_lidar;
  std::uint32_t without_pose = 0;
  const std::size_t n = std::min({f.size(), mx.size(), my.size(), mz.size()});
  // Packet by packet: one pose for the packet (at its first valid point's time), then every point
  // of the packet in one straight loop; the invalid points among them are transformed too
  // (cheaper than skipping them, and never read).
  std::size_t k = 0;
  while (k < valid.size()) {
    const std::size_t packet = valid[k] / kPointsPerPacket;
    const std::size_t begin = packet * kPointsPerPacket;
    Eigen::Isometry3d t = ref_lidar;
    if (deskew) {
      const PoseQuery q = poses.at(stamp + f.time_us[valid[k]]);
      if (q.ok()) {
        t = q.pose * vehicle_from_lidar;
      } else {
        ++without_pose;
      }
    }
    // Past this packet's valid points (sorted): a binary search, not a walk over each of them.
    k = static_cast<std::size_t>(
        std::lower_bound(valid.begin() + static_cast<std::ptrdiff_t>(k), valid.end(),
                         static_cast<std::uint32_t>(begin + kPointsPerPacket)) - valid.begin());
    transform_range(f.x.data(), f.y.data(), f.z.data(), mx.data(), my.data(), mz.data(), begin,
                    std::min(begin + kPointsPerPacket, n), t);
  }
  return without_pose;
}

}  // namespace pitseg::core
