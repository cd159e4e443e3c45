#pragma once
/// @file
/// Motion compensation: every packet's points at the vehicle pose of that packet's time,
/// expressed in the map frame (DESIGN.md "Time": poses are interpolated at each firing's time).

#include <Eigen/Geometry>
#include <cstdint>
#include <span>

#include "pitseg/core/frame.hpp"
#include "pitseg/core/pose.hpp"

namespace pitseg::core {

/// Transforms the points listed in valid (ascending indices) into the map frame.
/// Points of one packet (125 in wire order) share one pose, interpolated at the packet's time;
/// with deskew == false (or no pose at that time) every point uses `reference` (map ← vehicle).
/// Writes mx/my/mz for every point of each packet that holds a valid point (the packet's
/// invalid points too: their values mean nothing). Returns the packets that had no pose of
/// their own.
/// Allocates: no.
std::uint32_t deskew_to_map(const FrameView& f, std::span<const std::uint32_t> valid,
                            const PoseBuffer& poses, const Eigen::Isometry3d& reference,
                            const Eigen::Isometry3d& vehicle_from_lidar, bool deskew,
                            std::span<float> mx, std::span<float> my, std::span<float> mz) noexcept;

/// Applies t to the first n points of (x, y, z) in place (the registration's correction: every
/// point, valid or not, in one vectorised pass). Allocates: no.
void transform_points(std::span<float> x, std::span<float> y, std::span<float> z, std::size_t n,
                      const Eigen::Isometry3d& t) noexcept;

}  // namespace pitseg::core
