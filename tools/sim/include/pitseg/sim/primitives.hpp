#pragma once
/// @file
/// Analytic shapes for objects (boxes, convex polytopes, cylinders, ellipsoids, cone frustums)
/// and composite models made of them, with exact ray tests. Models are immutable; ray tests
/// are thread-safe and allocate nothing.

#include <Eigen/Core>
#include <array>
#include <cstdint>
#include <vector>

#include "pitseg/sim/semantics.hpp"

namespace pitseg::sim {

enum class ShapeKind : std::uint8_t {
  kBox,        ///< half extents (x, y, z) about the shape origin
  kPolytope,   ///< intersection of half-spaces n.x <= c (shape frame)
  kCylinder,   ///< axis z, radius = size.x, z in [-size.z, size.z]
  kEllipsoid,  ///< radii size
  kCone,       ///< frustum along z: radius size.x at z = 0, size.y at z = size.z
};

struct Plane {
  Eigen::Vector3d n = Eigen::Vector3d::UnitZ();  ///< outward unit normal
  double c = 0.0;                                 ///< n.x <= c inside
};

/// One shape placed in its model's frame.
struct Shape {
  ShapeKind kind = ShapeKind::kBox;
  Eigen::Matrix3d rot = Eigen::Matrix3d::Identity();  ///< model <- shape
  Eigen::Vector3d pos = Eigen::Vector3d::Zero();      ///< shape origin in the model frame
  Eigen::Vector3d size = Eigen::Vector3d::Ones();
  std::vector<Plane> planes;                          ///< kPolytope only
  float reflectivity = 0.3F;                          ///< Lambertian 905 nm reflectivity
  bool retro = false;                                 ///< retro-reflective (cones, vests)
  Eigen::Vector3d lo = Eigen::Vector3d::Zero();       ///< model-frame bounding box
  Eigen::Vector3d hi = Eigen::Vector3d::Zero();
};

/// Result of a ray test in the model frame.
struct ShapeHit {
  double t = 0.0;
  Eigen::Vector3d normal = Eigen::Vector3d::UnitZ();  ///< model frame, unit
  float reflectivity = 0.0F;
  bool retro = false;
};

/// A composite object: its shapes, bounding box and semantic id.
struct Model {
  Semantic semantic = Semantic::kRock;
  std::vector<Shape> shapes;
  Eigen::Vector3d lo = Eigen::Vector3d::Zero();  ///< model-frame bounding box
  Eigen::Vector3d hi = Eigen::Vector3d::Zero();
  double wheelbase = 0.0;  ///< > 0: vehicles sit on four contact points
  double track = 0.0;

  void add(Shape s);  ///< computes the shape's bounding box and grows the model's
  /// Nearest hit of o + t d (model frame) with t in (tmin, tmax). Allocates: no.
  bool intersect(const Eigen::Vector3d& o, const Eigen::Vector3d& d, double tmin, double tmax,
                 ShapeHit& hit) const noexcept;
};

/// Ray vs one shape in the model frame.
bool intersect_shape(const Shape& s, const Eigen::Vector3d& o, const Eigen::Vector3d& d,
                     double tmin, double tmax, ShapeHit& hit) noexcept;
/// Ray vs an axis-aligned box; returns the entry parameter range.
bool ray_box(const Eigen::Vector3d& o, const Eigen::Vector3d& inv_d, const Eigen::Vector3d& lo,
             const Eigen::Vector3d& hi, double tmin, double tmax, double& t_enter) noexcept;

// Shape helpers (model frame).
[[nodiscard]] Shape make_box(const Eigen::Vector3d& lo, const Eigen::Vector3d& hi, float refl,
                             bool retro = false);
[[nodiscard]] Shape make_cylinder(const Eigen::Vector3d& centre, const Eigen::Matrix3d& rot,
                                  double radius, double half_len, float refl);
[[nodiscard]] Shape make_ellipsoid(const Eigen::Vector3d& centre, const Eigen::Matrix3d& rot,
                                   const Eigen::Vector3d& radii, float refl);
[[nodiscard]] Shape make_cone(const Eigen::Vector3d& base, double r0, double r1, double height,
                              float refl, bool retro);
/// A convex prism: polygon (y, z) vertices counter-clockwise, extruded over x in [x0, x1].
/// The polygon must be convex (split concave profiles into several prisms).
[[nodiscard]] Shape make_prism_x(const std::vector<std::array<double, 2>>& yz, double x0,
                                 double x1, float refl);
/// A box rotated by rot about its centre.
[[nodiscard]] Shape make_oriented_box(const Eigen::Vector3d& centre, const Eigen::Matrix3d& rot,
                                      const Eigen::Vector3d& half, float refl);

}  // namespace pitseg::sim
