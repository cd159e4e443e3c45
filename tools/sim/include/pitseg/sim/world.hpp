#pragma once
/// @file
/// The simulated world a ray sees: terrain plus objects, with materials (905 nm reflectivity)
/// and ground-truth classes. Immutable; cast() is thread-safe given a per-thread FrameObjects.

#include <cstdint>

#include "pitseg/sim/heightfield.hpp"
#include "pitseg/sim/object_scene.hpp"
#include "pitseg/sim/scenario.hpp"
#include "pitseg/sim/semantics.hpp"

namespace pitseg::sim {

struct WorldHit {
  double t = 0.0;                        ///< distance along the unit ray, m
  double nx = 0.0, ny = 0.0, nz = 1.0;   ///< surface normal (map frame)
  Semantic semantic = Semantic::kNone;
  std::uint8_t cls = 0;                  ///< 1 ground, 2 non-ground, 3 ignore
  bool drivable = false;                 ///< the point lies inside the true drivable road
  float reflectivity = 0.0F;
  bool retro = false;
};

class World {
 public:
  World(const Scenario& scenario, const Heightfield& terrain, const ObjectScene& objects,
        std::uint64_t seed);
  /// First surface along o + t d (d unit, map frame) for t in [tmin, tmax] at firing time tf
  /// (seconds since the run start). Allocates: no.
  bool cast(const FrameObjects& frame, const double o[3], const double d[3], double tmin,
            double tmax, double tf, WorldHit& hit) const noexcept;
  [[nodiscard]] const Heightfield& terrain() const noexcept { return terrain_; }
  [[nodiscard]] const ObjectScene& objects() const noexcept { return objects_; }
  /// Reflectivity of terrain of a semantic at (x, y).
  [[nodiscard]] float terrain_reflectivity(Semantic s, double x, double y) const noexcept;

 private:
  const Heightfield& terrain_;
  const ObjectScene& objects_;
  std::uint64_t seed_;
  double road_refl_ = 0.22;
};

}  // namespace pitseg::sim
