// The ego vehicle and the CGI-610 model: the truck follows its lane at its speed, slows in
// curves, shakes within the scenario's amplitudes and is jolted by a pothole; nav epochs sit on
// the GPS grid with RTK-level noise, and injected biases, drifts, float / single windows and
// dropouts show up exactly where the scenario puts them.
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "pitseg/core/rig.hpp"
#include "pitseg/sim/nav_model.hpp"
#include "pitseg/sim/path.hpp"
#include "pitseg/sim/road_network.hpp"
#include "pitseg/sim/vehicle_motion.hpp"
#include "support/sim_fixture.hpp"

namespace pitseg::sim {
namespace {

constexpr double kDeg = std::numbers::pi / 180.0;

Heightfield flat_ground(double pothole_x = 1e9) {
  Heightfield hf(-20.0, -20.0, 0.1, 3400, 400);
  for (std::size_t j = 0; j < hf.nodes_y(); ++j) {
    for (std::size_t i = 0; i < hf.nodes_x(); ++i) {
      const double x = hf.node_x(i);
      const double y = hf.node_y(j);
      // A 12 cm deep, 0.5 m pothole under the left wheels' track (y = +1.4).
      const double r = std::hypot(x - pothole_x, y - 1.4);
      hf.heights()[hf.index(i, j)] = r < 0.5 ? static_cast<float>(-0.12 * (1.0 - r * r / 0.25)) : 0.0F;
    }
  }
  hf.build_mips();
  return hf;
}

RoadSpec straight_road(double length, double radius = 0.0) {
  RoadSpec r;
  r.id = "r";
  r.width_m = 20.0;
  r.edge_wander_m = 0.0;
  r.segments = {{length, radius, 0.0}};
  return r;
}

// Roll (about x) and pitch (about y) of a pose relative to its yaw, degrees.
Eigen::Vector2d roll_pitch(const Eigen::Isometry3d& p) {
  const Eigen::Vector3d rpy = core::rpy_deg_from_rotation(p.linear());
  return {rpy.x(), rpy.y()};
}

TEST(SimMotion, FollowsTheLaneAtItsSpeedWithBoundedShake) {
  const RoadNetwork net({straight_road(400.0)}, 1);
  const Path path(net, {{"r", 0.0, -1.0}}, -5.0);
  DriveSpec d;
  d.speed_kmh = 36.0;
  d.shake.roll_deg = 0.8;
  d.shake.pitch_deg = 0.5;
  d.shake.bounce_m = 0.03;
  const Heightfield hf = flat_ground();
  const PoseTable poses = simulate_drive(d, path, hf, 20.0, 3);
  double max_roll = 0.0, max_pitch = 0.0, max_z = 0.0;
  for (double t = 2.0; t < 20.0; t += 0.01) {
    const Eigen::Isometry3d p = poses.at(t);
    EXPECT_NEAR(p.translation().y(), -5.0, 1e-6) << "right-hand lane";
    const Eigen::Vector2d rp = roll_pitch(p);
    max_roll = std::max(max_roll, std::abs(rp.x()));
    max_pitch = std::max(max_pitch, std::abs(rp.y()));
    max_z = std::max(max_z, std::abs(p.translation().z()));
    EXPECT_NEAR(poses.velocity(t).norm(), 10.0, 0.05);
  }
  // The shake reaches its amplitude but stays within about 1.5 times it.
  EXPECT_GT(max_roll, 0.6 * 0.8);
  EXPECT_LT(max_roll, 1.5 * 0.8 + 0.1);
  EXPECT_GT(max_pitch, 0.6 * 0.5);
  EXPECT_LT(max_pitch, 1.5 * 0.5 + 0.1);
  EXPECT_GT(max_z, 0.6 * 0.03);
  EXPECT_LT(max_z, 1.5 * 0.03 + 0.005);
  EXPECT_NEAR(poses.at(-1.0).translation().x(), 0.0, 1e-9) << "leaves the route start 1 s early";
  EXPECT_NEAR(poses.at(10.0).translation().x(), 110.0, 0.05);
  EXPECT_NEAR(poses.velocity(0.0).norm(), 10.0, 0.05) << "moving at the first frame";
}

TEST(SimMotion, SlowsInCurvesAndStopsAtTheEnd) {
  const RoadNetwork net({straight_road(200.0, 40.0)}, 1);  // a 40 m radius arc
  const Path path(net, {{"r", 0.0, -1.0}}, 0.0);
  EXPECT_NEAR(path.curvature(100.0), 1.0 / 40.0, 1e-3);
  const auto v = path.speed_profile(15.0, 15.0, 1.5, 0.6);
  EXPECT_NEAR(v[v.size() / 2], std::sqrt(1.5 * 40.0), 0.05) << "lateral acceleration limit";
  EXPECT_DOUBLE_EQ(v.back(), 0.0);
}

TEST(SimMotion, PotholeJoltsTheBody) {
  const RoadNetwork net({straight_road(400.0)}, 1);
  const Path path(net, {{"r", 0.0, -1.0}}, 0.0);
  DriveSpec d;
  d.speed_kmh = 30.0;
  d.shake.roll_deg = 0.0;
  d.shake.pitch_deg = 0.0;
  d.shake.bounce_m = 0.0;
  d.shake.jitter_deg = 0.0;
  const PoseTable smooth = simulate_drive(d, path, flat_ground(), 12.0, 1);
  const PoseTable jolted = simulate_drive(d, path, flat_ground(60.0), 12.0, 1);
  double base = 0.0, peak = 0.0;
  for (double t = 0.0; t < 12.0; t += 0.002) {
    base = std::max(base, std::abs(roll_pitch(smooth.at(t)).x()));
    peak = std::max(peak, std::abs(roll_pitch(jolted.at(t)).x()));
  }
  EXPECT_LT(base, 1e-6) << "flat ground, no shake: level";
  EXPECT_GT(peak, 0.3) << "a 12 cm pothole under the left wheels rolls the truck";
  EXPECT_LT(peak, 3.0);
}

TEST(SimNav, EulerConventionsRoundTrip) {
  for (const double h : {0.0, 45.0, 190.0, 359.0}) {
    const Eigen::Matrix3d r = device_rotation(h, 3.0, -2.0);
    const Eigen::Vector3d e = device_euler_deg(r);
    EXPECT_NEAR(e.x(), h, 1e-9);
    EXPECT_NEAR(e.y(), 3.0, 1e-9);
    EXPECT_NEAR(e.z(), -2.0, 1e-9);
  }
  // Heading 90 = the device's Y (forward) axis points east.
  const Eigen::Vector3d fwd = device_rotation(90.0, 0.0, 0.0) * Eigen::Vector3d::UnitY();
  EXPECT_NEAR(fwd.x(), 1.0, 1e-12);
  // Positive roll puts the right side (device X) down.
  EXPECT_LT((device_rotation(0.0, 0.0, 5.0) * Eigen::Vector3d::UnitX()).z(), 0.0);
  std::uint16_t week = 0;
  double tow = 0.0;
  utc_to_gps(1'715'652'000'000'000, 18, week, tow);
  EXPECT_EQ(week, 2314);
  EXPECT_NEAR(tow, 180018.0, 1e-9);
}

TEST(SimNav, NoiseAndInjectedErrors) {
  const RoadNetwork net({straight_road(600.0)}, 1);
  const Path path(net, {{"r", 0.0, -1.0}}, 0.0);
  DriveSpec d;
  d.speed_kmh = 30.0;
  const PoseTable truth = simulate_drive(d, path, flat_ground(), 40.0, 2);
  const core::Rig rig = test::shipped_rig();
  NavSpec clean;
  const std::int64_t t0 = 1'715'652'000'000'000;
  const auto eps = simulate_nav(clean, rig, truth, t0, 40.0, 4);
  ASSERT_EQ(eps.size(), 800U);
  double se = 0, su = 0, sr = 0, sh = 0;
  for (const auto& e : eps) {
    EXPECT_EQ(e.sample.quality.status, 0x42);
    EXPECT_EQ((e.sample.utc_us - t0) % 50'000, 0);
    se += e.pos_error.x() * e.pos_error.x();
    su += e.pos_error.z() * e.pos_error.z();
    sr += e.att_error.x() * e.att_error.x();
    sh += e.att_error.z() * e.att_error.z();
  }
  const double n = static_cast<double>(eps.size());
  EXPECT_GT(std::sqrt(se / n), 0.005);
  EXPECT_LT(std::sqrt(se / n), 0.025) << "RTK fixed: about 1-2 cm";
  EXPECT_LT(std::sqrt(su / n), 0.04);
  EXPECT_LT(std::sqrt(sr / n), 0.06) << "attitude 0.02-0.05 deg";
  EXPECT_LT(std::sqrt(sh / n), 0.09);

  NavSpec bad;
  bad.errors = {{NavErrorKind::kBias, NavAxis::kZ, 0.3, 5.0, 35.0, 1.0},
                {NavErrorKind::kDrift, NavAxis::kPitch, 0.02, 0.0, 40.0, 0.0},
                {NavErrorKind::kBias, NavAxis::kYaw, 0.8, 10.0, 30.0, 0.0},
                {NavErrorKind::kFloat, NavAxis::kNone, 0.0, 12.0, 18.0, 0.0},
                {NavErrorKind::kSingle, NavAxis::kNone, 0.0, 20.0, 23.0, 0.0},
                {NavErrorKind::kDropout, NavAxis::kNone, 0.0, 25.0, 26.0, 0.0}};
  const auto b = simulate_nav(bad, rig, truth, t0, 40.0, 4);
  EXPECT_EQ(b.size(), 800U - 21U) << "1 s dropout, both ends inclusive";
  std::size_t fl = 0, sp = 0;
  for (const auto& e : b) {
    const double t = e.t;
    if (e.sample.quality.status == 0x52) ++fl;
    if (e.sample.quality.status == 0x12) ++sp;
    EXPECT_FALSE(t > 25.0 && t < 26.0);
    const bool fixed = e.sample.quality.status == 0x42;
    if (fixed && t > 7.0 && t < 34.0) {
      EXPECT_NEAR(e.pos_error.z(), 0.3, 0.1) << t;
    }
    if (t > 35.5) {
      EXPECT_NEAR(e.pos_error.z(), 0.0, 0.08) << t;
    }
    if (fixed) {
      EXPECT_NEAR(e.att_error.y(), 0.02 * t, 0.15) << "pitch drift at " << t;
    }
    if (fixed && t > 10.5 && t < 29.5) {
      EXPECT_NEAR(e.att_error.z(), 0.8, 0.2) << t;
    }
    if (fixed && t < 9.5) {
      EXPECT_NEAR(e.att_error.z(), 0.0, 0.2) << t;
    }
    // The reported heading carries the error.
    const Eigen::Isometry3d wi = truth.at(t) * rig.vehicle_from_ins;
    const double true_heading = device_euler_deg(wi.linear()).x();
    EXPECT_NEAR(std::remainder(e.sample.heading_deg - true_heading - e.att_error.z(), 360.0), 0.0, 1e-9);
  }
  EXPECT_EQ(fl, 121U);
  EXPECT_EQ(sp, 61U);
}

}  // namespace
}  // namespace pitseg::sim
