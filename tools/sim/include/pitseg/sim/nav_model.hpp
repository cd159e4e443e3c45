#pragma once
/// @file
/// The CGI-610 as the simulator sees it: true vehicle poses in, INS epochs out (20 Hz by
/// default, on whole GPS-time multiples of the period) with realistic noise (RTK fixed about
/// 1-2 cm, attitude 0.02-0.05°), slowly wandering errors, and the scenario's injected errors
/// (biases, drifts, RTK float / single-point windows, dropouts).

#include <Eigen/Geometry>
#include <cstdint>
#include <vector>

#include "pitseg/core/rig.hpp"
#include "pitseg/drivers/cgi610/nav_sample.hpp"
#include "pitseg/sim/scenario.hpp"
#include "pitseg/sim/vehicle_motion.hpp"

namespace pitseg::sim {

/// One output epoch with the error that was applied (for truth/nav_errors.csv).
struct NavEpoch {
  drivers::cgi610::NavSample sample;
  double t = 0.0;                        ///< seconds since the run start
  Eigen::Vector3d pos_error = Eigen::Vector3d::Zero();  ///< ENU metres applied to the position
  Eigen::Vector3d att_error = Eigen::Vector3d::Zero();  ///< roll, pitch, heading degrees applied
};

/// GPS week / time of week for a UTC time (µs) with leap seconds.
void utc_to_gps(std::int64_t utc_us, int leap_seconds, std::uint16_t& week, double& tow_s);

/// Generates the epochs of a drive from start_utc_us over duration_s (dropouts left out).
/// Deterministic for a seed.
[[nodiscard]] std::vector<NavEpoch> simulate_nav(const NavSpec& spec, const core::Rig& rig,
                                                 const PoseTable& truth, std::int64_t start_utc_us,
                                                 double duration_s, std::uint64_t seed);

/// Heading (clockwise from north), pitch (nose up +), roll (right down +) in degrees of a
/// device attitude R_ENU<-RFU (spec §3.3 / §8: R = Rz(-heading) Rx(pitch) Ry(roll)).
[[nodiscard]] Eigen::Vector3d device_euler_deg(const Eigen::Matrix3d& enu_from_device);
/// The inverse of device_euler_deg.
[[nodiscard]] Eigen::Matrix3d device_rotation(double heading_deg, double pitch_deg, double roll_deg);

}  // namespace pitseg::sim
