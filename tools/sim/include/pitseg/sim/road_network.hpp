#pragma once
/// @file
/// Haul road centrelines sampled at fixed stations: position, heading, elevation, edge offsets
/// (irregular, multi-scale), berm heights; projection of a point onto a road (station s, signed
/// lateral offset d, + = left). Built once per scenario; immutable and thread-safe afterwards.

#include <array>
#include <cstddef>
#include <cstdint>
#include <string>
#include <utility>
#include <vector>

#include "pitseg/sim/scenario.hpp"

namespace pitseg::sim {

/// A point in a road's frame.
struct RoadCoord {
  double s = 0.0;  ///< station along the centreline, m
  double d = 0.0;  ///< lateral offset, + left, m
  bool on_span = false;  ///< 0 <= s <= length (outside: the road does not exist there)
};

class Road {
 public:
  static constexpr double kStep = 0.5;  ///< station spacing, m

  /// parent: the road this one branches from (nullptr for a free road).
  Road(const RoadSpec& spec, std::size_t index, std::uint64_t seed, const Road* parent);

  [[nodiscard]] const RoadSpec& spec() const noexcept { return spec_; }
  [[nodiscard]] std::size_t index() const noexcept { return index_; }
  [[nodiscard]] double length() const noexcept { return length_; }
  [[nodiscard]] std::size_t stations() const noexcept { return x_.size(); }
  [[nodiscard]] double station_x(std::size_t i) const noexcept { return x_[i]; }
  [[nodiscard]] double station_y(std::size_t i) const noexcept { return y_[i]; }

  /// Centreline position at station s (clamped to the road).
  void point(double s, double& x, double& y) const noexcept;
  /// World position of (s, d).
  void to_world(double s, double d, double& x, double& y) const noexcept;
  /// Centreline point and the heading's cosine / sine at s (clamped), without trigonometry.
  void frame(double s, double& x, double& y, double& cos_h, double& sin_h) const noexcept;
  /// 1 / tan of a side's berm flank angle and of its face angle (+1 left, -1 right).
  [[nodiscard]] double berm_cot(int side) const noexcept { return side > 0 ? cot_[0] : cot_[1]; }
  [[nodiscard]] double face_cot(int side) const noexcept { return side > 0 ? cot_[2] : cot_[3]; }
  /// Heading (ENU yaw, rad) of the centreline at s.
  [[nodiscard]] double heading(double s) const noexcept;
  /// Centreline elevation at s.
  [[nodiscard]] double elevation(double s) const noexcept;
  /// Longitudinal grade (dz/ds) at s.
  [[nodiscard]] double grade(double s) const noexcept;
  /// Signed curvature (1/m, + = left) at s.
  [[nodiscard]] double curvature(double s) const noexcept;
  /// Distance from the centreline to the running-surface edge on a side (+1 left, -1 right).
  [[nodiscard]] double half_width(double s, int side) const noexcept;
  /// Berm height on a side at s (varies along the road).
  [[nodiscard]] double berm_height(double s, int side) const noexcept;
  /// Corrugation strength 0..1 at s.
  [[nodiscard]] double washboard_mask(double s) const noexcept;
  /// Smooth design surface (no roughness): elevation + crossfall + crown at (s, d). A branch
  /// follows its parent's surface at its mouth and its own beyond (x, y: the same point).
  [[nodiscard]] double design_z(double s, double d, double x, double y) const noexcept;
  /// The road's own design surface at (s, d), ignoring any parent.
  [[nodiscard]] double own_design_z(double s, double d) const noexcept;
  /// Station where a branch leaves its parent's running surface (0 for a free road).
  [[nodiscard]] double mouth() const noexcept { return mouth_; }
  [[nodiscard]] const SideSpec& side(int side) const noexcept {
    return side > 0 ? spec_.left : spec_.right;
  }
  /// Lane centre offsets used for ruts.
  [[nodiscard]] const std::vector<double>& lanes() const noexcept { return lanes_; }

  /// Projects (x, y) starting from station hint (any station near the answer).
  [[nodiscard]] RoadCoord project(double x, double y, std::size_t hint) const noexcept;
  /// Stations where the distance to (x, y) has a local minimum (one per nearby leg of the road)
  /// no more than `within` metres farther than the nearest; (distance, station), nearest
  /// first, at most max_count. Exhaustive (slow; for coarse hints).
  void local_minima(double x, double y, double within, std::size_t max_count,
                    std::vector<std::pair<double, std::size_t>>& out) const;
  /// Exhaustive nearest station (slow; for hints and tests).
  [[nodiscard]] std::size_t nearest_station(double x, double y) const noexcept;
  [[nodiscard]] std::uint64_t seed() const noexcept { return seed_; }

 private:
  [[nodiscard]] double lerp(const std::vector<double>& v, double s) const noexcept;
  RoadSpec spec_;
  const Road* parent_ = nullptr;
  std::size_t parent_hint_ = 0;
  double mouth_ = 0.0;
  std::size_t index_;
  std::uint64_t seed_;
  double length_ = 0.0;
  std::vector<double> x_, y_, heading_, cos_, sin_, z_, grade_, curv_;
  std::array<double, 4> cot_{};
  std::vector<double> hw_left_, hw_right_, berm_left_, berm_right_, washboard_;
  std::vector<double> lanes_;
};

/// All roads of a scenario, in file order (a branch's parent comes first).
class RoadNetwork {
 public:
  RoadNetwork(const std::vector<RoadSpec>& specs, std::uint64_t seed);
  [[nodiscard]] const std::vector<Road>& roads() const noexcept { return roads_; }
  /// Index of the road with this id; throws std::out_of_range when unknown.
  [[nodiscard]] std::size_t index_of(const std::string& id) const;
  [[nodiscard]] const Road& road(const std::string& id) const { return roads_[index_of(id)]; }
  /// Widest distance from a centreline that any side profile reaches (terrain influence).
  [[nodiscard]] double max_extent() const noexcept { return max_extent_; }

 private:
  std::vector<Road> roads_;
  double max_extent_ = 0.0;
};

/// Distance beyond the road edge at which a side's profile reaches its last flat bench.
[[nodiscard]] double side_extent(const SideSpec& s) noexcept;

}  // namespace pitseg::sim
