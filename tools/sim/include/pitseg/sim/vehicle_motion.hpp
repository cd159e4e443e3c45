#pragma once
/// @file
/// The ego vehicle's true motion: along a Path at its speed profile, following the terrain
/// through four wheels and a quarter-car suspension (so potholes and ruts jolt the body), plus
/// the scenario's body shake. Sampled into a PoseTable (map <- vehicle) at 1 kHz.

#include <Eigen/Geometry>
#include <cstdint>
#include <vector>

#include "pitseg/sim/heightfield.hpp"
#include "pitseg/sim/path.hpp"
#include "pitseg/sim/scenario.hpp"

namespace pitseg::sim {

/// Uniformly sampled poses; at() interpolates (linear position, slerp rotation).
class PoseTable {
 public:
  PoseTable() = default;
  PoseTable(double t0, double dt, std::vector<Eigen::Vector3d> pos,
            std::vector<Eigen::Quaterniond> rot);
  /// Pose at t seconds since the run start (clamped to the table).
  [[nodiscard]] Eigen::Isometry3d at(double t) const noexcept;
  /// Velocity in the map frame (central difference), m/s.
  [[nodiscard]] Eigen::Vector3d velocity(double t) const noexcept;
  /// Acceleration in the map frame, m/s².
  [[nodiscard]] Eigen::Vector3d acceleration(double t) const noexcept;
  /// Angular velocity in the body frame, rad/s.
  [[nodiscard]] Eigen::Vector3d angular_velocity(double t) const noexcept;
  [[nodiscard]] double t0() const noexcept { return t0_; }
  [[nodiscard]] double t1() const noexcept {
    return t0_ + dt_ * static_cast<double>(pos_.size() - 1);
  }
  [[nodiscard]] bool empty() const noexcept { return pos_.empty(); }

 private:
  double t0_ = 0.0;
  double dt_ = 0.001;
  std::vector<Eigen::Vector3d> pos_;
  std::vector<Eigen::Quaterniond> rot_;
};

/// Simulates the drive from t = -lead_s to duration + tail_s (seconds since the run start). The
/// vehicle leaves the route's start at t = -lead_s at the drive's start speed, so at the first
/// frame it is already moving (no jump in speed or acceleration). Deterministic for a seed.
[[nodiscard]] PoseTable simulate_drive(const DriveSpec& drive, const Path& path,
                                       const Heightfield& terrain, double duration_s,
                                       std::uint64_t seed, double lead_s = 1.0,
                                       double tail_s = 1.0);

/// Rotation of a rigid body of the given wheelbase / track resting on the terrain at (x, y)
/// heading yaw, and the height of its reference point (rear axle centre when rear_origin,
/// else the footprint centre).
void rest_on_terrain(const Heightfield& terrain, double x, double y, double yaw, double wheelbase,
                     double track, bool rear_origin, Eigen::Matrix3d& rot, double& z);

/// Rotation from yaw and the ground slopes along (gx) and across (gy, + = left side higher).
[[nodiscard]] Eigen::Matrix3d rotation_on_slope(double yaw, double gx, double gy);

}  // namespace pitseg::sim
