#include "pitseg/core/rig.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>

namespace pitseg::core {

Eigen::Matrix3d rotation_from_rpy_deg(double roll, double pitch, double yaw) {
  constexpr double k = std::numbers::pi / 180.0;
  return (Eigen::AngleAxisd(yaw * k, Eigen::Vector3d::UnitZ()) *
          Eigen::AngleAxisd(pitch * k, Eigen::Vector3d::UnitY()) *
          Eigen::AngleAxisd(roll * k, Eigen::Vector3d::UnitX()))
      .toRotationMatrix();
}

Eigen::Vector3d rpy_deg_from_rotation(const Eigen::Matrix3d& r) {
  constexpr double k = 180.0 / std::numbers::pi;
  const double cos_pitch = std::hypot(r(0, 0), r(1, 0));
  const double pitch = std::atan2(-r(2, 0), cos_pitch);
  if (cos_pitch < 1e-9) {
    // Pitch ±90°: roll and yaw turn about the same axis and only their difference (sum) is
    // defined; the elements the general case divides by are rounding noise. Yaw 0 takes it all.
    const double roll = std::atan2(-r(2, 0) * r(0, 1), r(1, 1));
    return {roll * k, pitch * k, 0.0};
  }
  const double roll = std::atan2(r(2, 1), r(2, 2));
  const double yaw = std::atan2(r(1, 0), r(0, 0));
  return {roll * k, pitch * k, yaw * k};
}

Eigen::Matrix3d vehicle_from_ins_nominal() {
  Eigen::Matrix3d m;
  // Columns are the device axes in vehicle coordinates: X right = -y, Y forward = +x, Z up.
  m << 0, 1, 0,
      -1, 0, 0,
      0, 0, 1;
  return m;
}

}  // namespace pitseg::core
