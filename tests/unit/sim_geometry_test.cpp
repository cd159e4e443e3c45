// The simulator's geometry kernels against references: height-field ray casting against dense
// ray marching, analytic shapes against closed forms, the M1 scan pattern and timing against
// the spec, and the sensor model's noise, quantisation, range window and dropout.
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "pitseg/drivers/rsm1/wire.hpp"
#include "pitseg/sim/heightfield.hpp"
#include "pitseg/sim/lidar_model.hpp"
#include "pitseg/sim/models.hpp"
#include "pitseg/sim/primitives.hpp"
#include "pitseg/sim/random.hpp"
#include "pitseg/sim/scan_pattern.hpp"

namespace pitseg::sim {
namespace {

constexpr double kDeg = std::numbers::pi / 180.0;

// A rough random terrain: hills, a cliff, noise.
Heightfield make_terrain() {
  Heightfield hf(-20.0, -10.0, 0.1, 400, 300);
  for (std::size_t j = 0; j < hf.nodes_y(); ++j) {
    for (std::size_t i = 0; i < hf.nodes_x(); ++i) {
      const double x = hf.node_x(i);
      const double y = hf.node_y(j);
      double z = 0.8 * std::sin(0.3 * x) * std::cos(0.2 * y) + 0.05 * lattice(7, static_cast<std::int64_t>(i), static_cast<std::int64_t>(j));
      if (x > 12.0) z += 6.0;  // a vertical step
      hf.heights()[hf.index(i, j)] = static_cast<float>(z);
    }
  }
  hf.build_mips();
  return hf;
}

// First t where the ray goes below the bilinear surface, by marching in 2 mm steps.
double march(const Heightfield& hf, const double o[3], const double d[3], double tmax) {
  for (double t = 0.0; t < tmax; t += 0.002) {
    const double x = o[0] + t * d[0];
    const double y = o[1] + t * d[1];
    if (!hf.contains(x, y)) continue;
    if (o[2] + t * d[2] <= hf.height(x, y)) return t;
  }
  return -1.0;
}

TEST(SimHeightfield, CastAgreesWithDenseMarching) {
  const Heightfield hf = make_terrain();
  Rng rng(42);
  int hits = 0;
  for (int k = 0; k < 300; ++k) {
    const double ox = rng.uniform(-15.0, 15.0);
    const double oy = rng.uniform(-5.0, 15.0);
    const double o[3] = {ox, oy, hf.height(ox, oy) + rng.uniform(1.5, 4.0)};
    const double az = rng.uniform(0.0, 2.0 * std::numbers::pi);
    const double el = rng.uniform(-40.0, 5.0) * kDeg;
    const double d[3] = {std::cos(el) * std::cos(az), std::cos(el) * std::sin(az), std::sin(el)};
    TerrainHit h;
    const bool hit = hf.cast(o, d, 0.0, 60.0, h);
    const double ref = march(hf, o, d, 60.0);
    ASSERT_EQ(hit, ref >= 0.0) << "ray " << k << " ref " << ref;
    if (!hit) continue;
    ++hits;
    EXPECT_NEAR(h.t, ref, 0.004) << "ray " << k;
    EXPECT_NEAR(std::hypot(h.nx, h.ny, h.nz), 1.0, 1e-9);
    EXPECT_GT(h.nz, 0.0);
    // The hit lies on the surface.
    EXPECT_NEAR(o[2] + h.t * d[2], hf.height(o[0] + h.t * d[0], o[1] + h.t * d[1]), 1e-6);
  }
  EXPECT_GT(hits, 150);
}

TEST(SimHeightfield, MissesAboveAndOutside) {
  const Heightfield hf = make_terrain();
  TerrainHit h;
  const double up[3] = {0.0, 0.6, 0.8};
  const double o[3] = {0.0, 0.0, 2.0};
  EXPECT_FALSE(hf.cast(o, up, 0.0, 100.0, h));
  const double out[3] = {-100.0, 0.0, 1.0};
  const double away[3] = {-1.0, 0.0, 0.0};
  EXPECT_FALSE(hf.cast(out, away, 0.0, 100.0, h));
  // Straight down hits exactly the bilinear height.
  const double down[3] = {0.0, 0.0, -1.0};
  const double p[3] = {3.33, 4.44, 20.0};
  ASSERT_TRUE(hf.cast(p, down, 0.0, 100.0, h));
  EXPECT_NEAR(20.0 - h.t, hf.height(3.33, 4.44), 1e-9);
  // A ray towards the step face hits it near x = 12.
  const double q[3] = {8.0, 2.0, 3.0};
  const double east[3] = {1.0, 0.0, 0.0};
  ASSERT_TRUE(hf.cast(q, east, 0.0, 30.0, h));
  EXPECT_NEAR(q[0] + h.t, 12.0, 0.11);
}

TEST(SimShapes, AnalyticIntersections) {
  const Eigen::Vector3d o(-10.0, 0.0, 0.5);
  const Eigen::Vector3d x = Eigen::Vector3d::UnitX();
  ShapeHit h;
  // Box [-1, 1]^3 about (0, 0, 0.5).
  const Shape box = make_box(Eigen::Vector3d(-1, -1, -0.5), Eigen::Vector3d(1, 1, 1.5), 0.5F);
  ASSERT_TRUE(intersect_shape(box, o, x, 0.0, 100.0, h));
  EXPECT_NEAR(h.t, 9.0, 1e-12);
  EXPECT_NEAR(h.normal.x(), -1.0, 1e-12);
  // Vertical cylinder r = 0.5 at the origin.
  const Shape cyl = make_cylinder(Eigen::Vector3d(0, 0, 0.5), Eigen::Matrix3d::Identity(), 0.5, 1.0, 0.3F);
  ASSERT_TRUE(intersect_shape(cyl, o, x, 0.0, 100.0, h));
  EXPECT_NEAR(h.t, 9.5, 1e-12);
  ASSERT_TRUE(intersect_shape(cyl, Eigen::Vector3d(0.2, 0.1, 5.0), -Eigen::Vector3d::UnitZ(), 0.0, 100.0, h));
  EXPECT_NEAR(h.t, 3.5, 1e-12) << "top cap";
  // Sphere r = 2 at (0, 0, 0.5), grazing offset y = 1.
  const Shape sph = make_ellipsoid(Eigen::Vector3d(0, 0, 0.5), Eigen::Matrix3d::Identity(), Eigen::Vector3d(2, 2, 2), 0.3F);
  ASSERT_TRUE(intersect_shape(sph, Eigen::Vector3d(-10, 1, 0.5), x, 0.0, 100.0, h));
  EXPECT_NEAR(h.t, 10.0 - std::sqrt(3.0), 1e-12);
  // Cone r0 = 0.16 at z = 0, r1 = 0.025 at z = 0.67: at z = 0.335 the radius is 0.0925.
  const Shape cone = make_cone(Eigen::Vector3d::Zero(), 0.16, 0.025, 0.67, 0.9F, true);
  ASSERT_TRUE(intersect_shape(cone, Eigen::Vector3d(-5, 0, 0.335), x, 0.0, 100.0, h));
  EXPECT_NEAR(h.t, 5.0 - 0.0925, 1e-9);
  EXPECT_FALSE(intersect_shape(cone, Eigen::Vector3d(-5, 0, 0.8), x, 0.0, 100.0, h)) << "above the tip";
  // Jersey barrier: 0.81 m high, 0.61 m wide at the base, 0.15 m at the top.
  const Model bar = make_barrier();
  ASSERT_TRUE(bar.intersect(Eigen::Vector3d(0, -5, 0.02), Eigen::Vector3d::UnitY(), 0.0, 100.0, h));
  EXPECT_NEAR(h.t, 5.0 - 0.305, 1e-9);
  ASSERT_TRUE(bar.intersect(Eigen::Vector3d(0, -5, 0.8), Eigen::Vector3d::UnitY(), 0.0, 100.0, h));
  EXPECT_NEAR(h.t, 5.0 - (0.2 - 0.47 / 0.48 * 0.125), 1e-9);
  EXPECT_NEAR(bar.hi.z(), 0.81, 1e-9);
  // A ray from inside a closed shape does not report its own surface.
  EXPECT_FALSE(intersect_shape(sph, Eigen::Vector3d(0, 0, 0.5), x, 0.0, 100.0, h));
}

TEST(SimShapes, ModelsHaveRealisticSizes) {
  const Model big = make_haul_truck(13.0);
  EXPECT_NEAR(big.hi.x() - big.lo.x(), 13.1, 0.3);
  EXPECT_NEAR(big.hi.y() - big.lo.y(), 7.5, 0.3);
  EXPECT_NEAR(big.hi.z(), 6.05, 0.1);
  EXPECT_NEAR(big.lo.z(), 0.0, 1e-9) << "tyres stand on the ground";
  const Model small = make_haul_truck(7.0);
  EXPECT_NEAR(small.hi.x() - small.lo.x(), 7.05, 0.2);
  const Model pickup = make_pickup();
  EXPECT_NEAR(pickup.hi.x() - pickup.lo.x(), 5.3, 0.1);
  EXPECT_GT(pickup.hi.z(), 4.0) << "buggy whip";
  const Model person = make_person();
  EXPECT_NEAR(person.hi.z(), 1.74, 0.05);
  Rng rng(3);
  for (int k = 0; k < 20; ++k) {
    const double size = rng.uniform(0.2, 1.5);
    const Model rock = make_rock(size, rng);
    EXPECT_LE(rock.hi.x() - rock.lo.x(), size * 1.8);
    EXPECT_GT(rock.hi.z(), 0.1 * size);
    EXPECT_LT(rock.lo.z(), 0.0) << "partly buried";
  }
  const Model shovel = make_shovel(0.0);
  EXPECT_GT(shovel.hi.z(), 9.0);
  EXPECT_EQ(shovel.semantic, Semantic::kShovel);
}

TEST(SimScanPattern, ZonesRowsColumnsAndTiming) {
  const LidarSpec spec;
  const ScanPattern p(spec);
  std::size_t row = 0, col = 0;
  ScanPattern::grid_position(0, row, col);
  EXPECT_EQ(row, 0U);
  EXPECT_EQ(col, 0U);
  ScanPattern::grid_position(124, row, col);
  EXPECT_EQ(col, 124U);
  ScanPattern::grid_position(125, row, col);  // second row runs back: zigzag
  EXPECT_EQ(row, 1U);
  EXPECT_EQ(col, 124U);
  ScanPattern::grid_position(ScanPattern::kFirings - 1, row, col);
  EXPECT_EQ(row, 125U);
  double az_min = 1e9, az_max = -1e9, el_min = 1e9, el_max = -1e9;
  for (std::size_t k = 0; k < ScanPattern::kFirings; ++k) {
    for (std::size_t c = 0; c < ScanPattern::kChannels; ++c) {
      const double az = (p.azimuth_raw(k, c) - 32768) * 0.01;
      const double el = (p.elevation_raw(k, c) - 32768) * 0.01;
      az_min = std::min(az_min, az);
      az_max = std::max(az_max, az);
      el_min = std::min(el_min, el);
      el_max = std::max(el_max, el);
      // The direction is the decoder's formula of the quantised angles.
      const auto& d = p.direction(k, c);
      EXPECT_NEAR(d[0], std::cos(el * kDeg) * std::cos(az * kDeg), 1e-12);
      EXPECT_NEAR(d[2], std::sin(el * kDeg), 1e-12);
    }
    // Channel = zone: zone 0 on the right (negative azimuth) ... zone 4 on the left.
    EXPECT_LT(p.azimuth_raw(k, 0), p.azimuth_raw(k, 4));
  }
  EXPECT_NEAR(az_min, -60.0, 0.05);
  EXPECT_NEAR(az_max, 60.0, 0.05);
  EXPECT_NEAR(el_max - el_min, 25.0 + 10.8 + spec.scan_curvature_deg, 0.05) << "combined envelope";
  // Rows are scanned top to bottom.
  EXPECT_GT(p.elevation_raw(0, 2), p.elevation_raw(ScanPattern::kFirings - 1, 2));
  EXPECT_EQ(ScanPattern::packet_offset_us(1), 0);
  EXPECT_EQ(ScanPattern::packet_offset_us(631), 100'000);
  EXPECT_EQ(ScanPattern::packet_offset_us(2), 159);
  EXPECT_EQ(ScanPattern::block_offset_us(0), 0);
  EXPECT_EQ(ScanPattern::block_offset_us(24), 152);
}

TEST(SimLidarModel, NoiseQuantisationWindowAndDropout) {
  LidarSpec spec;
  spec.dropout = 0.0;
  const LidarModel lidar(spec);
  const double dir[3] = {1.0, 0.0, 0.0};
  auto hit_at = [](double t, double refl, double cos_inc) {
    WorldHit h;
    h.t = t;
    h.nx = -cos_inc;
    h.nz = std::sqrt(1.0 - cos_inc * cos_inc);
    h.reflectivity = static_cast<float>(refl);
    h.cls = 1;
    h.drivable = true;
    h.semantic = Semantic::kRoad;
    return h;
  };
  for (const double t : {10.0, 100.0}) {
    const WorldHit h = hit_at(t, 0.5, 1.0);
    double sum = 0.0, sum2 = 0.0;
    int n = 0;
    for (int k = 0; k < 20000; ++k) {
      Rng rng(hash_seed(5, static_cast<std::uint64_t>(k)));
      const Measurement m = lidar.measure(&h, dir, rng);
      ASSERT_NE(m.range_raw, 0);
      EXPECT_EQ(m.label, 0x81);
      const double r = m.range_raw * 0.005;
      sum += r - t;
      sum2 += (r - t) * (r - t);
      ++n;
    }
    const double mean = sum / n;
    const double sd = std::sqrt(sum2 / n - mean * mean);
    const double expect = spec.range_sigma_m + spec.range_sigma_per_100m * t / 100.0;
    EXPECT_NEAR(mean, 0.0, 0.002);
    EXPECT_NEAR(sd, expect, 0.1 * expect) << "at " << t << " m";
  }
  Rng rng(1);
  // Range window and "no surface".
  WorldHit near = hit_at(0.1, 0.5, 1.0);
  EXPECT_EQ(lidar.measure(&near, dir, rng).range_raw, 0);
  EXPECT_EQ(lidar.measure(nullptr, dir, rng).range_raw, 0);
  // Water returns nothing.
  WorldHit water = hit_at(20.0, 0.0, 0.3);
  water.semantic = Semantic::kPuddle;
  const Measurement mw = lidar.measure(&water, dir, rng);
  EXPECT_EQ(mw.range_raw, 0);
  EXPECT_EQ(mw.label, 0);
  EXPECT_EQ(mw.semantic, Semantic::kPuddle);
  // Grazing dark ground fades with range; a bright target at normal incidence does not.
  auto return_rate = [&](double t, double refl, double cos_inc) {
    const WorldHit h = hit_at(t, refl, cos_inc);
    int got = 0;
    for (int k = 0; k < 2000; ++k) {
      Rng r(hash_seed(9, static_cast<std::uint64_t>(k)));
      got += lidar.measure(&h, dir, r).range_raw != 0 ? 1 : 0;
    }
    return got / 2000.0;
  };
  EXPECT_GT(return_rate(20.0, 0.22, 0.1), 0.99);
  EXPECT_LT(return_rate(80.0, 0.22, 0.05), 0.05);
  EXPECT_GT(return_rate(150.0, 0.5, 1.0), 0.98);
  EXPECT_LT(return_rate(150.0, 0.05, 1.0), 0.2) << "10 % target range is 180 m; 5 % reaches ~127 m";
  // Retro-reflectors are bright.
  WorldHit cone = hit_at(30.0, 0.9, 0.9);
  cone.retro = true;
  EXPECT_GT(lidar.measure(&cone, dir, rng).intensity, 100);
  // 5 mm quantisation.
  WorldHit h = hit_at(12.3456, 0.5, 1.0);
  LidarSpec quiet = spec;
  quiet.range_sigma_m = 0.0;
  quiet.range_sigma_per_100m = 0.0;
  const LidarModel exact(quiet);
  EXPECT_EQ(exact.measure(&h, dir, rng).range_raw, 2469);
}

TEST(SimRandom, DeterministicAndUniform) {
  Rng a(17), b(17), c(18);
  for (int k = 0; k < 10; ++k) {
    const auto va = a.next();
    EXPECT_EQ(va, b.next());
    EXPECT_NE(va, c.next());
  }
  double sum = 0.0, sum2 = 0.0;
  Rng r(1);
  for (int k = 0; k < 100000; ++k) {
    const double v = r.normal();
    sum += v;
    sum2 += v * v;
  }
  EXPECT_NEAR(sum / 1e5, 0.0, 0.02);
  EXPECT_NEAR(sum2 / 1e5, 1.0, 0.02);
  for (double x = -3.0; x < 3.0; x += 0.37) {
    EXPECT_LE(std::abs(value_noise(5, x, 2.0 * x)), 1.0);
    EXPECT_NEAR(value_noise(5, x), value_noise(5, x + 1e-6), 1e-4) << "continuous";
  }
}

}  // namespace
}  // namespace pitseg::sim
