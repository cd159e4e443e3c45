#include "pitseg/core/deskew.hpp"

#include <algorithm>

namespace pitseg::core {

namespace {
// A rigid transform as 12 floats, for the per-point loops.
struct Affine3f {
  float r00, r01, r02, r10, r11, r12, r20, r21, r22, tx, ty, tz;
  explicit Affine3f(const Eigen::Isometry3d& t) noexcept {
    const Eigen::Matrix3f r = t.linear().cast<float>();
    r00 = r(0, 0), r01 = r(0, 1), r02 = r(0, 2);
    r10 = r(1, 0), r11 = r(1, 1), r12 = r(1, 2);
    r20 = r(2, 0), r21 = r(2, 1), r22 = r(2, 2);
    tx = static_cast<float>(t.translation().x());
    ty = static_cast<float>(t.translation().y());
    tz = static_cast<float>(t.translation().z());
  }
};

// out = r * in + t over [begin, end): one straight loop, vectorised (in its own function GCC 12
// vectorises it; inlined into the packet walk it did not). Out of place, and in place below:
// the arrays must not overlap otherwise, and restrict says so (without it GCC 12 does not
// vectorise: six arrays are more run-time overlap checks than it makes).
[[gnu::noinline]] void transform_range(const float* __restrict x, const float* __restrict y,
                                       const float* __restrict z, float* __restrict ox,
                                       float* __restrict oy, float* __restrict oz,
                                       std::size_t begin, std::size_t end, const Affine3f a) noexcept {
  for (std::size_t i = begin; i < end; ++i) {
    const float px = x[i], py = y[i], pz = z[i];
    ox[i] = a.r00 * px + a.r01 * py + a.r02 * pz + a.tx;
    oy[i] = a.r10 * px + a.r11 * py + a.r12 * pz + a.ty;
    oz[i] = a.r20 * px + a.r21 * py + a.r22 * pz + a.tz;
  }
}
[[gnu::noinline]] void transform_in_place(float* __restrict x, float* __restrict y, float* __restrict z,
                                          std::size_t n, const Affine3f a) noexcept {
  for (std::size_t i = 0; i < n; ++i) {
    const float px = x[i], py = y[i], pz = z[i];
    x[i] = a.r00 * px + a.r01 * py + a.r02 * pz + a.tx;
    y[i] = a.r10 * px + a.r11 * py + a.r12 * pz + a.ty;
    z[i] = a.r20 * px + a.r21 * py + a.r22 * pz + a.tz;
  }
}
}  // namespace

void transform_points(std::span<float> x, std::span<float> y, std::span<float> z, std::size_t n,
                      const Eigen::Isometry3d& t) noexcept {
  n = std::min({n, x.size(), y.size(), z.size()});
  transform_in_place(x.data(), y.data(), z.data(), n, Affine3f(t));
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
                    std::min(begin + kPointsPerPacket, n), Affine3f(t));
  }
  return without_pose;
}

}  // namespace pitseg::core
