#include "pitseg/sim/models.hpp"

#include <Eigen/Geometry>
#include <cmath>
#include <numbers>

namespace pitseg::sim {

namespace {
using V = Eigen::Vector3d;
constexpr double kDeg = std::numbers::pi / 180.0;
constexpr float kPaint = 0.55F;   // yellow machine paint
constexpr float kTyre = 0.04F;
constexpr float kSteel = 0.25F;

Eigen::Matrix3d rot_x(double a) { return Eigen::AngleAxisd(a, V::UnitX()).toRotationMatrix(); }
Eigen::Matrix3d rot_y(double a) { return Eigen::AngleAxisd(a, V::UnitY()).toRotationMatrix(); }
Eigen::Matrix3d rot_z(double a) { return Eigen::AngleAxisd(a, V::UnitZ()).toRotationMatrix(); }

// A wheel: cylinder with its axis along y.
Shape wheel(double x, double y, double radius, double width) {
  return make_cylinder(V(x, y, radius), rot_x(std::numbers::pi / 2.0), radius, width / 2.0, kTyre);
}
}  // namespace

Model make_haul_truck(double length_m) {
  const double f = length_m / 13.0;
  Model m;
  m.semantic = Semantic::kHaulTruck;
  auto box = [&](const V& lo, const V& hi, float refl) { m.add(make_box(lo * f, hi * f, refl)); };
  const double r = 1.85 * f;
  const double w = 1.3 * f;
  // Tyres: single fronts, dual rears.
  m.add(wheel(3.4 * f, 2.75 * f, r, w));
  m.add(wheel(3.4 * f, -2.75 * f, r, w));
  for (const double y : {1.95, 3.1, -1.95, -3.1}) m.add(wheel(-2.5 * f, y * f, r, w));
  box(V(-4.5, -1.1, 1.2), V(5.0, 1.1, 2.4), kSteel);   // frame rails
  box(V(-0.5, 1.1, 1.3), V(1.8, 2.0, 2.6), kSteel);    // fuel tank
  box(V(-0.5, -2.0, 1.3), V(1.8, -1.1, 2.6), kSteel);  // hydraulic tank
  // Dump body: V-bottom prism from the tail to the front wall.
  Shape body = make_prism_x({{0.0 * f, 2.45 * f},
                             {3.75 * f, 3.3 * f},
                             {3.75 * f, 5.6 * f},
                             {-3.75 * f, 5.6 * f},
                             {-3.75 * f, 3.3 * f}},
                            -6.5 * f, 2.6 * f, kPaint);
  m.add(body);
  box(V(2.6, -3.75, 5.6), V(6.3, 3.75, 6.05), kPaint);  // canopy over the cab
  box(V(3.8, -3.75, 3.9), V(6.5, 3.75, 4.1), kSteel);   // upper deck
  box(V(4.0, 1.2, 4.1), V(6.0, 3.5, 5.5), 0.35F);       // cab
  box(V(4.0, -1.6, 1.4), V(6.4, 1.6, 3.9), kPaint);     // engine module / radiator
  box(V(6.0, -2.0, 1.0), V(6.6, 2.0, 1.8), kSteel);     // bumper
  box(V(5.6, 3.0, 1.2), V(6.4, 3.7, 3.9), kSteel);      // access ladder
  m.wheelbase = 5.9 * f;
  m.track = 5.5 * f;
  return m;
}

Model make_shovel(double swing_deg) {
  Model m;
  m.semantic = Semantic::kShovel;
  const float track = 0.12F;
  m.add(make_box(V(-4.5, 2.2, 0.0), V(4.5, 3.9, 2.2), track));
  m.add(make_box(V(-4.5, -3.9, 0.0), V(4.5, -2.2, 2.2), track));
  m.add(make_box(V(-2.5, -2.2, 0.8), V(2.5, 2.2, 2.0), kSteel));
  m.add(make_cylinder(V(0.0, 0.0, 2.5), Eigen::Matrix3d::Identity(), 2.6, 0.3, kSteel));
  const Eigen::Matrix3d sw = rot_z(swing_deg * kDeg);
  auto house_box = [&](const V& lo, const V& hi, float refl) {
    m.add(make_oriented_box(sw * (0.5 * (lo + hi)), sw, 0.5 * (hi - lo), refl));
  };
  house_box(V(-5.5, -3.6, 2.8), V(2.5, 3.6, 7.0), kPaint);   // house
  house_box(V(-6.6, -3.4, 3.0), V(-5.5, 3.4, 5.6), kSteel);  // counterweight
  house_box(V(1.0, 1.6, 7.0), V(2.9, 3.6, 9.2), 0.35F);      // cab
  // Boom up and out, stick down, bucket near the ground.
  const V boom_foot(2.5, 0.0, 5.0);
  const double boom_len = 8.5;
  const double boom_ang = 48.0 * kDeg;
  const V boom_dir(std::cos(boom_ang), 0.0, std::sin(boom_ang));
  m.add(make_oriented_box(sw * (boom_foot + 0.5 * boom_len * boom_dir), sw * rot_y(-boom_ang),
                          V(boom_len / 2.0, 0.9, 0.7), kPaint));
  const V tip = boom_foot + boom_len * boom_dir;
  const double stick_ang = -70.0 * kDeg;
  const V stick_dir(std::cos(stick_ang), 0.0, std::sin(stick_ang));
  const double stick_len = 6.5;
  m.add(make_oriented_box(sw * (tip + 0.5 * stick_len * stick_dir), sw * rot_y(-stick_ang),
                          V(stick_len / 2.0, 0.7, 0.55), kPaint));
  const V bucket = tip + stick_len * stick_dir + V(0.6, 0.0, -0.6);
  m.add(make_oriented_box(sw * bucket, sw, V(1.6, 2.0, 1.4), kSteel));
  return m;
}

Model make_pickup() {
  Model m;
  m.semantic = Semantic::kLightVehicle;
  const float paint = 0.7F;  // white
  for (const double x : {1.6, -1.6}) {
    for (const double y : {0.8, -0.8}) m.add(wheel(x, y, 0.4, 0.28));
  }
  m.add(make_box(V(-2.65, -0.95, 0.5), V(2.65, 0.95, 1.05), paint));   // lower body
  m.add(make_box(V(-0.6, -0.88, 1.05), V(1.1, 0.88, 1.85), 0.3F));    // cab (glass)
  m.add(make_box(V(1.1, -0.9, 1.05), V(2.6, 0.9, 1.12), paint));       // bonnet
  m.add(make_box(V(-2.65, -0.95, 1.05), V(-0.65, -0.85, 1.35), paint));  // tray sides
  m.add(make_box(V(-2.65, 0.85, 1.05), V(-0.65, 0.95, 1.35), paint));
  m.add(make_box(V(-0.3, -0.8, 1.85), V(0.2, 0.8, 1.95), 0.5F));      // light bar
  m.add(make_cylinder(V(-2.5, 0.85, 2.9), Eigen::Matrix3d::Identity(), 0.015, 1.6, 0.8F));  // whip
  m.wheelbase = 3.2;
  m.track = 1.6;
  return m;
}

Model make_cone_model() {
  Model m;
  m.semantic = Semantic::kCone;
  m.add(make_box(V(-0.19, -0.19, 0.0), V(0.19, 0.19, 0.03), 0.5F));
  m.add(make_cone(V(0.0, 0.0, 0.03), 0.16, 0.025, 0.67, 0.9F, true));
  return m;
}

Model make_barrier() {
  Model m;
  m.semantic = Semantic::kBarrier;
  // The profile is concave at the slope break (55 deg below, 84 deg above): two convex prisms.
  m.add(make_prism_x({{-0.305, 0.0}, {0.305, 0.0}, {0.305, 0.075}, {0.2, 0.33}, {-0.2, 0.33}, {-0.305, 0.075}},
                     -1.5, 1.5, 0.45F));
  m.add(make_prism_x({{-0.2, 0.33}, {0.2, 0.33}, {0.075, 0.81}, {-0.075, 0.81}}, -1.5, 1.5, 0.45F));
  return m;
}

Model make_rock(double size_m, Rng& rng) {
  Model m;
  m.semantic = Semantic::kRock;
  const double a = size_m / 2.0;
  const double b = a * rng.uniform(0.6, 0.9);
  const double c = a * rng.uniform(0.45, 0.75);
  const auto refl = static_cast<float>(rng.uniform(0.22, 0.35));
  const Eigen::Matrix3d r0 = rot_z(rng.uniform(0.0, 6.283)) * rot_y(rng.uniform(-0.3, 0.3)) *
                             rot_x(rng.uniform(-0.3, 0.3));
  const double bury = 0.3 * c;  // a third of the rock below ground
  m.add(make_ellipsoid(V(0.0, 0.0, c - bury), r0, V(a, b, c), refl));
  const auto lobes = rng.below(3);
  for (std::uint64_t k = 0; k < lobes; ++k) {
    const double s = rng.uniform(0.45, 0.7);
    const V off(rng.uniform(-0.5, 0.5) * a, rng.uniform(-0.5, 0.5) * b, 0.0);
    const Eigen::Matrix3d r = rot_z(rng.uniform(0.0, 6.283)) * rot_x(rng.uniform(-0.4, 0.4));
    m.add(make_ellipsoid(V(off.x(), off.y(), s * c - bury * s), r, V(a * s, b * s, c * s), refl));
  }
  return m;
}

Model make_person() {
  Model m;
  m.semantic = Semantic::kPerson;
  const float cloth = 0.35F;
  for (const double y : {0.1, -0.1}) {
    m.add(make_cylinder(V(0.0, y, 0.43), Eigen::Matrix3d::Identity(), 0.075, 0.43, cloth));
  }
  Shape vest = make_box(V(-0.12, -0.22, 0.86), V(0.12, 0.22, 1.45), 0.8F, true);
  m.add(vest);
  for (const double y : {0.29, -0.29}) {
    m.add(make_cylinder(V(0.0, y, 1.15), Eigen::Matrix3d::Identity(), 0.05, 0.3, cloth));
  }
  m.add(make_ellipsoid(V(0.0, 0.0, 1.62), Eigen::Matrix3d::Identity(), V(0.1, 0.09, 0.12), 0.4F));
  return m;
}

Model make_model(ObjectType type, double size_m, Rng& rng) {
  switch (type) {
    case ObjectType::kHaulTruckLarge: return make_haul_truck(13.0);
    case ObjectType::kHaulTruckSmall: return make_haul_truck(7.0);
    case ObjectType::kShovel: return make_shovel(rng.uniform(-40.0, 40.0));
    case ObjectType::kPickup: return make_pickup();
    case ObjectType::kCone: return make_cone_model();
    case ObjectType::kBarrier: return make_barrier();
    case ObjectType::kRock: return make_rock(size_m, rng);
    case ObjectType::kPerson: return make_person();
  }
  return make_rock(size_m, rng);
}

}  // namespace pitseg::sim
