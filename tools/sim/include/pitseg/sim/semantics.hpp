#pragma once
/// @file
/// Semantic ids of the simulated mine (written as uint16 per point in truth/NNNNNN.sem and
/// listed in truth/semantics.csv) and which of them count as ground (docs/simulator.md).

#include <cstdint>
#include <string_view>

namespace pitseg::sim {

/// What a ray hit. The numeric values are part of the truth format: never renumber.
enum class Semantic : std::uint16_t {
  kNone = 0,           ///< nothing within range (sky, beyond the world)
  kRoad = 1,           ///< haul road running surface
  kShoulder = 2,       ///< flat strip between the road edge and the berm / wall toe
  kBenchFloor = 3,     ///< flat ground off the road: bench floors, setbacks, pit floor
  kPuddle = 4,         ///< standing water on the road: specular, returns nothing
  kBerm = 5,           ///< safety berm / windrow along a road edge
  kWall = 6,           ///< pit wall or bench face (up or down)
  kPile = 7,           ///< spoil / stock pile
  kHaulTruck = 8,      ///< mining haul truck (any size)
  kShovel = 9,         ///< power shovel / excavator
  kLightVehicle = 10,  ///< pickup / light vehicle
  kCone = 11,          ///< traffic cone
  kBarrier = 12,       ///< jersey barrier / road block
  kRock = 13,          ///< rock lying on the ground
  kPerson = 14,        ///< pedestrian
  kDust = 15,          ///< spurious return from airborne dust
};
inline constexpr std::uint16_t kSemanticCount = 16;

[[nodiscard]] std::string_view semantic_name(Semantic s) noexcept;

/// The road's running surface (puddles lie on it): ground up to kRoadMaxSlopeDeg (terrain.hpp).
[[nodiscard]] constexpr bool is_running_surface(Semantic s) noexcept {
  return s == Semantic::kRoad || s == Semantic::kPuddle;
}

/// Terrain semantics that are ground when their local slope is below the threshold
/// (road and puddle are ground up to kRoadMaxSlopeDeg, terrain.hpp; see docs/simulator.md).
[[nodiscard]] constexpr bool is_flat_terrain(Semantic s) noexcept {
  return s == Semantic::kRoad || s == Semantic::kShoulder || s == Semantic::kBenchFloor ||
         s == Semantic::kPuddle;
}

/// True for the analytic objects (never ground).
[[nodiscard]] constexpr bool is_object(Semantic s) noexcept {
  return static_cast<std::uint16_t>(s) >= static_cast<std::uint16_t>(Semantic::kHaulTruck);
}

}  // namespace pitseg::sim
