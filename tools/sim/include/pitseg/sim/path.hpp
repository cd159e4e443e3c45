#pragma once
/// @file
/// A drivable path: a route of road legs at a lane offset, smoothed where legs join (turning
/// through an intersection), with a speed profile limited by curvature and acceleration.

#include <vector>

#include "pitseg/sim/road_network.hpp"
#include "pitseg/sim/scenario.hpp"

namespace pitseg::sim {

class Path {
 public:
  static constexpr double kStep = 0.25;  ///< sample spacing, m

  /// lane_offset: + left of the direction of travel. Throws std::invalid_argument for an empty
  /// route.
  Path(const RoadNetwork& roads, const std::vector<RouteLeg>& route, double lane_offset);
  /// A straight line from (x, y) along heading (ENU yaw, rad) of the given length.
  Path(double x, double y, double heading, double length);

  [[nodiscard]] double length() const noexcept { return length_; }
  /// Position and heading (ENU yaw, rad) at arc length s (clamped).
  void at(double s, double& x, double& y, double& heading) const noexcept;
  /// Signed curvature at s (1/m, + left).
  [[nodiscard]] double curvature(double s) const noexcept;
  /// Sample points (every kStep).
  [[nodiscard]] const std::vector<double>& xs() const noexcept { return x_; }
  [[nodiscard]] const std::vector<double>& ys() const noexcept { return y_; }

  /// Speed (m/s) along the path for a drive: cruise, slower in curves, accel-limited, stops at
  /// the end. One value per sample.
  [[nodiscard]] std::vector<double> speed_profile(double cruise, double start, double lat_acc,
                                                  double accel) const;

 private:
  void finish();
  std::vector<double> x_, y_, h_, k_;
  double length_ = 0.0;
};

}  // namespace pitseg::sim
