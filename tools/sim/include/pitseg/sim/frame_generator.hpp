#pragma once
/// @file
/// Simulates one 10 Hz lidar frame: 630 MSOP packets of 25 timed firings, each firing cast from
/// the sensor pose at its own time (motion distortion), and the frame's ground truth. A frame
/// depends only on (run seed, frame number): frames can be made on any thread, in any order.

#include <Eigen/Geometry>
#include <cstdint>
#include <vector>

#include "pitseg/sim/lidar_model.hpp"
#include "pitseg/sim/object_scene.hpp"
#include "pitseg/sim/scan_pattern.hpp"
#include "pitseg/sim/vehicle_motion.hpp"
#include "pitseg/sim/world.hpp"

namespace pitseg::sim {

/// One frame's output.
struct FrameData {
  std::size_t frame = 0;
  std::int64_t stamp_utc_us = 0;               ///< first packet's sensor time
  std::vector<std::uint8_t> packets;           ///< 630 x 1210 bytes, MSOP in psn order
  std::vector<std::int64_t> packet_utc_us;     ///< 630 packet times
  std::vector<std::uint8_t> labels;            ///< 78,750 truth label bytes
  std::vector<std::uint16_t> semantics;        ///< 78,750 semantic ids
  std::uint32_t valid = 0;                     ///< points with a return
};

class FrameGenerator {
 public:
  FrameGenerator(const ScanPattern& pattern, const World& world, const LidarModel& lidar,
                 const PoseTable& poses, const Eigen::Isometry3d& vehicle_from_lidar,
                 std::int64_t start_utc_us, std::uint64_t run_seed, bool survey);
  /// Fills out (resizing its buffers on first use). scratch: this thread's object snapshot.
  void generate(std::size_t frame, FrameObjects& scratch, FrameData& out) const;
  /// Sensor time of frame f's first packet.
  [[nodiscard]] std::int64_t frame_start_us(std::size_t f) const noexcept {
    return start_utc_us_ + static_cast<std::int64_t>(f) * ScanPattern::kFrameUs;
  }

 private:
  const ScanPattern& pattern_;
  const World& world_;
  const LidarModel& lidar_;
  const PoseTable& poses_;
  Eigen::Isometry3d vehicle_from_lidar_;
  std::int64_t start_utc_us_;
  std::uint64_t seed_;
  bool survey_;
};

}  // namespace pitseg::sim
