#pragma once
/// @file
/// Obstacle-level scoring for `pitseg eval`: the truth's object points of a frame (trucks,
/// shovels, pickups, cones, barriers, rocks, people) grouped into obstacles, and whether most of
/// each obstacle's points were labelled non-ground. The target: every obstacle of 0.3 m
/// or more has most of its points non-ground. Point metrics can meet their targets while one
/// small obstacle reads as ground; this counts obstacles, not points.

#include <array>
#include <cstdint>
#include <span>
#include <string>
#include <unordered_map>
#include <vector>

#include "pitseg/core/frame.hpp"
#include "pitseg/core/metrics.hpp"

namespace pitseg::tools {

struct ObstacleOptions {
  /// Points of one class in voxels of this side that touch (26-neighbourhood) are one obstacle:
  /// two cones 3 m apart stay two, a truck's body and its tyres one.
  float link_m = 0.3F;
  std::uint32_t min_points = 10;  ///< fewer returns: not judged (a far glimpse, not an obstacle seen)
  float min_height_m = 0.3F;      ///< judged from this height up (vertical extent of its points)
  /// The vehicle's up in the lidar frame (the rig's mount), for the heights; the sensor's +z
  /// when unknown.
  std::array<float, 3> up{0.0F, 0.0F, 1.0F};
  /// Semantic ids that are obstacles (indexes < core::kMaxSemanticIds).
  std::array<bool, core::kMaxSemanticIds> is_obstacle{};
};

/// The simulator's and DESIGN.md's object classes, by name (truck, shovel, light_vehicle, cone,
/// barrier, rock, person) where the truth names its ids, else by their ids 8 ... 14.
[[nodiscard]] std::array<bool, core::kMaxSemanticIds> obstacle_classes(
    const std::vector<std::string>& class_names);

/// Per class, over the frames scored.
struct ObstacleClassTally {
  std::uint64_t judged = 0;  ///< obstacles with min_points returns or more, min_height_m tall or more
  std::uint64_t held = 0;    ///< of those, more than half their points labelled other than ground
  std::uint64_t points = 0;     ///< the judged obstacles' points
  std::uint64_t nonground = 0;  ///< of those, labelled other than ground
  std::uint64_t low = 0;        ///< obstacles with min_points or more but lower (not judged)
  std::uint64_t low_held = 0;
  void merge(const ObstacleClassTally& o) noexcept {
    judged += o.judged;
    held += o.held;
    points += o.points;
    nonground += o.nonground;
    low += o.low;
    low_held += o.low_held;
  }
};

/// A judged obstacle whose points were mostly labelled ground.
struct ObstacleMiss {
  std::uint64_t frame = 0;
  std::uint16_t semantic = 0;
  std::uint32_t points = 0;
  float nonground_share = 0.0F;
  float height_m = 0.0F;
  float range_m = 0.0F;  ///< of its nearest point
  float x = 0, y = 0, z = 0;  ///< its points' mean, lidar frame
};

struct ObstacleTally {
  bool scored = false;  ///< at least one frame with points was scored
  ObstacleOptions options;  ///< what the obstacles were grouped and judged with
  std::array<ObstacleClassTally, core::kMaxSemanticIds> by_class{};
  std::vector<ObstacleMiss> misses;  ///< every miss, in frame order
  [[nodiscard]] ObstacleClassTally total() const noexcept {
    ObstacleClassTally t;
    for (const auto& c : by_class) t.merge(c);
    return t;
  }
};

/// Groups and judges one frame's obstacles. Reuses its scratch between frames.
class ObstacleScorer {
 public:
  explicit ObstacleScorer(const ObstacleOptions& options) : options_(options) {}
  /// points, truth, pred and sem are one frame's, in the same point order (sizes checked by the
  /// caller). Only truth non-ground points (class 2) of an obstacle class count; a prediction
  /// other than ground (1) counts as non-ground, as in scope B.
  void score(std::uint64_t frame, const core::FrameView& points, std::span<const std::uint8_t> truth,
             std::span<const std::uint8_t> pred, std::span<const std::uint16_t> sem, ObstacleTally& out);

 private:
  std::uint32_t find(std::uint32_t v) noexcept;

  ObstacleOptions options_;
  std::vector<std::uint32_t> idx_;      // the frame's obstacle points
  std::vector<std::uint32_t> voxel_of_;  // per entry of idx_
  std::unordered_map<std::uint64_t, std::uint32_t> voxels_;
  std::vector<std::uint64_t> keys_;     // per voxel
  std::vector<std::uint32_t> parent_;   // union-find over voxels
  struct Group {
    std::uint32_t points = 0, nonground = 0;
    float lo = 0, hi = 0, range = 0;
    double sx = 0, sy = 0, sz = 0;
    std::uint16_t semantic = 0;
  };
  std::vector<Group> groups_;  // per root voxel
};

}  // namespace pitseg::tools
