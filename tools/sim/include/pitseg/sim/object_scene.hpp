#pragma once
/// @file
/// The scenario's objects placed in the world: static ones rest on the terrain, moving ones
/// drive along a road lane or walk a straight line. Per frame, prepare() snapshots the poses at
/// the frame's start and end into a 2-D grid; cast() tests a ray at its firing time (objects
/// move within a frame too). The scene is immutable; a FrameObjects is per thread.

#include <Eigen/Geometry>
#include <cstdint>
#include <vector>

#include "pitseg/sim/heightfield.hpp"
#include "pitseg/sim/path.hpp"
#include "pitseg/sim/primitives.hpp"
#include "pitseg/sim/road_network.hpp"
#include "pitseg/sim/scenario.hpp"

namespace pitseg::sim {

struct ObjectInstance {
  enum class Motion : std::uint8_t { kStatic, kRoad, kLine };
  std::size_t model = 0;
  ObjectType type = ObjectType::kRock;
  Motion motion = Motion::kStatic;
  bool in_survey = false;
  Eigen::Matrix3d rot = Eigen::Matrix3d::Identity();  ///< static pose (map <- object)
  Eigen::Vector3d pos = Eigen::Vector3d::Zero();
  std::size_t road = 0;  ///< kRoad
  double s0 = 0.0, dir = 1.0, offset = 0.0, yaw_offset = 0.0;
  double x0 = 0.0, y0 = 0.0, heading = 0.0;  ///< kLine
  double speed = 0.0;
};

struct ObjectHit {
  double t = 0.0;
  Eigen::Vector3d normal = Eigen::Vector3d::UnitZ();  ///< map frame
  float reflectivity = 0.0F;
  bool retro = false;
  Semantic semantic = Semantic::kNone;
  std::uint32_t instance = 0;
};

/// Per-frame object state (one per worker thread).
struct FrameObjects {
  struct Active {
    std::uint32_t instance = 0;
    Eigen::Matrix3d r0, r1;
    Eigen::Vector3d p0, p1;
    Eigen::Vector3d lo, hi;  ///< world box over the frame
  };
  double t0 = 0.0, t1 = 0.1;
  std::vector<Active> active;
  double gx0 = 0.0, gy0 = 0.0;
  std::size_t gw = 0, gh = 0;
  std::vector<std::uint32_t> offsets;  ///< CSR: cell -> items
  std::vector<std::uint32_t> items;    ///< indices into active
  mutable std::vector<std::uint32_t> stamp;
  mutable std::uint32_t ray = 0;
};

class ObjectScene {
 public:
  static constexpr double kGridCell = 4.0;

  /// keep_out: paths (the drives) that scattered objects keep clear of by clearance metres.
  ObjectScene(const Scenario& scenario, const RoadNetwork& roads, const Heightfield& terrain,
              std::uint64_t seed, const std::vector<const Path*>& keep_out, double clearance);

  /// Pose of instance i at time t (seconds since the run start).
  void pose(const ObjectInstance& inst, double t, Eigen::Matrix3d& rot, Eigen::Vector3d& pos) const;
  /// Snapshot for the frame [t0, t1]; survey drives see only in_survey objects.
  void prepare(double t0, double t1, bool survey, FrameObjects& out) const;
  /// Nearest object hit of o + t d with t in (tmin, tmax) at firing time tf. Allocates: no.
  bool cast(const FrameObjects& f, const Eigen::Vector3d& o, const Eigen::Vector3d& d,
            double tmin, double tmax, double tf, ObjectHit& hit) const noexcept;

  [[nodiscard]] const std::vector<ObjectInstance>& instances() const noexcept { return instances_; }
  [[nodiscard]] const Model& model(std::size_t i) const noexcept { return models_[i]; }

 private:
  const RoadNetwork& roads_;
  const Heightfield& terrain_;
  std::vector<Model> models_;
  std::vector<ObjectInstance> instances_;
};

}  // namespace pitseg::sim
