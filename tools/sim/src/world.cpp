#include "pitseg/sim/world.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>

#include "pitseg/sim/random.hpp"
#include "pitseg/sim/terrain.hpp"

namespace pitseg::sim {

namespace {
// A terrain hit whose surface is steeper than this is no running surface (nz = cos(slope)).
const double kCosRoadMaxSlope = std::cos(kRoadMaxSlopeDeg * std::numbers::pi / 180.0);
const double kTanRoadMaxSlope = std::tan(kRoadMaxSlopeDeg * std::numbers::pi / 180.0);
}  // namespace

World::World(const Scenario& scenario, const Heightfield& terrain, const ObjectScene& objects,
             std::uint64_t seed)
    : terrain_(terrain), objects_(objects), seed_(hash_seed(seed, 0x3E71)) {
  double sum = 0.0;
  for (const auto& r : scenario.roads) sum += r.surface.reflectivity;
  if (!scenario.roads.empty()) road_refl_ = sum / static_cast<double>(scenario.roads.size());
}

float World::terrain_reflectivity(Semantic s, double x, double y) const noexcept {
  double base = 0.25;
  switch (s) {
    case Semantic::kRoad: base = road_refl_; break;
    case Semantic::kShoulder: base = 0.9 * road_refl_; break;
    case Semantic::kPuddle: return 0.0F;  // specular water: nothing comes back
    case Semantic::kBenchFloor: base = 0.26; break;
    case Semantic::kBerm: base = 0.24; break;
    case Semantic::kWall: base = 0.32; break;
    case Semantic::kPile: base = 0.28; break;
    default: break;
  }
  // Patchy material: +-25 % over a few metres.
  const double v = 1.0 + 0.25 * fbm(seed_, x, y, 4.0, 2);
  return static_cast<float>(base * v);
}

bool World::cast(const FrameObjects& frame, const double o[3], const double d[3], double tmin,
                 double tmax, double tf, WorldHit& hit) const noexcept {
  TerrainHit th;
  const bool terrain_hit = terrain_.cast(o, d, tmin, tmax, th);
  const double t_limit = terrain_hit ? th.t : tmax;
  ObjectHit oh;
  const Eigen::Vector3d ov(o[0], o[1], o[2]);
  const Eigen::Vector3d dv(d[0], d[1], d[2]);
  if (objects_.cast(frame, ov, dv, tmin, t_limit, tf, oh)) {
    hit.t = oh.t;
    hit.nx = oh.normal.x();
    hit.ny = oh.normal.y();
    hit.nz = oh.normal.z();
    hit.semantic = oh.semantic;
    hit.cls = 2;
    hit.reflectivity = oh.reflectivity;
    hit.retro = oh.retro;
    const double x = o[0] + oh.t * d[0];
    const double y = o[1] + oh.t * d[1];
    hit.drivable = terrain_.contains(x, y) && (terrain_.flags_at(x, y) & kFlagDrivable) != 0;
    return true;
  }
  if (!terrain_hit) return false;
  const std::uint8_t flags = terrain_.flags()[th.node];
  hit.t = th.t;
  hit.nx = th.nx;
  hit.ny = th.ny;
  hit.nz = th.nz;
  hit.semantic = static_cast<Semantic>(terrain_.semantics()[th.node]);
  hit.cls = flags & kFlagClassMask;
  hit.drivable = (flags & kFlagDrivable) != 0;
  // The nearest node names what was hit, but a cell can hold a cliff: a wall rising from the road
  // edge within one cell, a 9 m face on narrow_curves. Its points nearer the road node are not the
  // running surface: steeper than any road gets, they take the face's node, the neighbour that is
  // not road and differs most in height, by a cliff's rise over the node spacing at least (a wall,
  // a berm, a bench face): its semantic and drivable flag, non-ground (or ignore in a toe band).
  // A step between road nodes (where two roads' profiles blend) has no such node: it stays road.
  if (is_running_surface(hit.semantic) && th.nz < kCosRoadMaxSlope) {
    const auto& h = terrain_.heights();
    const std::size_t nx = terrain_.nodes_x(), ny = terrain_.nodes_y();
    const std::size_t ci = th.node % nx, cj = th.node / nx;
    std::size_t face = th.node;
    double worst = terrain_.cell() * kTanRoadMaxSlope;
    for (std::size_t j = cj == 0 ? 0 : cj - 1; j <= std::min(cj + 1, ny - 1); ++j) {
      for (std::size_t i = ci == 0 ? 0 : ci - 1; i <= std::min(ci + 1, nx - 1); ++i) {
        const std::size_t k = terrain_.index(i, j);
        if (is_running_surface(static_cast<Semantic>(terrain_.semantics()[k]))) continue;
        const double dz = std::abs(static_cast<double>(h[k]) - static_cast<double>(h[th.node]));
        if (dz > worst) {
          worst = dz;
          face = k;
        }
      }
    }
    if (face != th.node) {
      const std::uint8_t ff = terrain_.flags()[face];
      hit.semantic = static_cast<Semantic>(terrain_.semantics()[face]);
      hit.cls = (ff & kFlagClassMask) == 3 ? 3 : 2;
      hit.drivable = (ff & kFlagDrivable) != 0;
    }
  }
  hit.reflectivity = terrain_reflectivity(hit.semantic, o[0] + th.t * d[0], o[1] + th.t * d[1]);
  hit.retro = false;
  return true;
}

}  // namespace pitseg::sim
