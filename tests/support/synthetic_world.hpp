#pragma once
// A small analytic haul road for core tests: a graded road with crossfall between two berms,
// its prior map (built by sampling the surface, as a survey would see it) and live frames.

#include <cmath>
#include <functional>
#include <limits>
#include <map>
#include <random>
#include <string>
#include <vector>

#include "pitseg/core/frame.hpp"
#include "pitseg/core/map/prior_map.hpp"
#include "pitseg/core/map/tile.hpp"
#include "pitseg/core/pose.hpp"
#include "pitseg/core/rig.hpp"

namespace pitseg::test {

struct Road {
  double half_width = 8.0;   // road edge (berm toe) at |y| = half_width
  double grade = 0.03;       // dz/dx
  double crossfall = 0.02;   // dz/dy
  double berm_height = 1.5;
  double berm_slope_deg = 35.0;
  double berm_top = 1.0;     // flat top width

  double road_z(double x, double y) const { return grade * x + crossfall * y; }
  double run() const { return berm_height / std::tan(berm_slope_deg * M_PI / 180.0); }
  /// Height of the terrain; berm on both sides, flat bench beyond.
  double z(double x, double y) const {
    const double a = std::abs(y) - half_width;
    const double base = road_z(x, y);
    if (a <= 0) return base;
    const double r = run();
    if (a < r) return base + berm_height * a / r;
    if (a < r + berm_top) return base + berm_height;
    if (a < 2 * r + berm_top) return base + berm_height * (2 * r + berm_top - a) / r;
    return base;
  }
  bool is_road(double /*x*/, double y) const { return std::abs(y) < half_width; }
  bool is_ground(double /*x*/, double y) const {
    const double a = std::abs(y) - half_width;
    return a <= 0 || a >= 2 * run() + berm_top;
  }
};

/// Builds map tiles from the analytic surface: 4x4 survey samples per cell.
class MemoryTiles : public core::TileLoader {
 public:
  std::map<std::pair<int, int>, std::vector<std::uint8_t>> bytes;
  std::string load(core::TileKey k, std::vector<std::uint8_t>& out) override {
    auto it = bytes.find({k.tx, k.ty});
    if (it == bytes.end()) return "missing tile";
    out = it->second;
    return "";
  }
  std::string name(core::TileKey k) const override {
    return "mem:" + std::to_string(k.tx) + "," + std::to_string(k.ty);
  }
};

inline core::MapMetadata build_map(const Road& road, MemoryTiles& store, double x0, double x1,
                                   double y0, double y1, float cell = 0.5F, std::uint32_t tile_cells = 64) {
  core::MapMetadata meta;
  meta.cell_size = cell;
  meta.tile_cells = tile_cells;
  const core::TileKey a = meta.tile_of(x0, y0), b = meta.tile_of(x1, y1);
  for (int tx = a.tx; tx <= b.tx; ++tx) {
    for (int ty = a.ty; ty <= b.ty; ++ty) {
      core::MapTile t;
      t.reset({tx, ty}, tile_cells, cell);
      for (std::uint32_t cy = 0; cy < tile_cells; ++cy) {
        for (std::uint32_t cx = 0; cx < tile_cells; ++cx) {
          const std::size_t i = cy * tile_cells + cx;
          const double ox = (tx * double(tile_cells) + cx) * cell;
          const double oy = (ty * double(tile_cells) + cy) * cell;
          if (ox + cell < x0 || ox > x1 || oy + cell < y0 || oy > y1) continue;
          std::vector<Eigen::Vector3d> pts;
          std::vector<Eigen::Vector3d> ground;
          for (int sy = 0; sy < 4; ++sy) {
            for (int sx = 0; sx < 4; ++sx) {
              const double x = ox + (sx + 0.5) * cell / 4, y = oy + (sy + 0.5) * cell / 4;
              pts.emplace_back(x, y, road.z(x, y));
              if (road.is_ground(x, y)) ground.emplace_back(x, y, road.z(x, y));
            }
          }
          const double ccx = ox + cell / 2.0, ccy = oy + cell / 2.0;
          t.count[i] = static_cast<std::uint16_t>(pts.size());
          Eigen::Vector3d mu = Eigen::Vector3d::Zero();
          for (const auto& p : pts) mu += p;
          mu /= double(pts.size());
          Eigen::Matrix3d cov = Eigen::Matrix3d::Zero();
          for (const auto& p : pts) cov += (p - mu) * (p - mu).transpose();
          cov /= double(pts.size());
          const float m3[3] = {float(mu.x()), float(mu.y()), float(mu.z())};
          const float c6[6] = {float(cov(0, 0)), float(cov(0, 1)), float(cov(0, 2)),
                               float(cov(1, 1)), float(cov(1, 2)), float(cov(2, 2))};
          std::copy(m3, m3 + 3, t.mean.begin() + long(3 * i));
          std::copy(c6, c6 + 6, t.cov.begin() + long(6 * i));
          float zmin = 1e9F, zmax = -1e9F;
          for (const auto& p : pts) {
            zmin = std::min(zmin, float(p.z()));
            zmax = std::max(zmax, float(p.z()));
          }
          t.z_min[i] = zmin;
          t.z_max[i] = zmax;
          if (!ground.empty()) {
            t.ground_count[i] = static_cast<std::uint16_t>(ground.size());
            t.ground_z[i] = float(road.road_z(ccx, ccy));
            t.ground_gx[i] = float(road.grade);
            t.ground_gy[i] = float(road.crossfall);
            t.ground_var[i] = 0.0001F;
            t.cell_class[i] = std::uint8_t(ground.size() == pts.size() ? core::CellClass::kGround
                                                                      : core::CellClass::kMixed);
          } else {
            t.cell_class[i] = std::uint8_t(core::CellClass::kNonGround);
          }
          // Boundary: road cells whose outer neighbour climbs the berm.
          const double edge = std::abs(ccy) - road.half_width;
          if (edge < 0 && edge > -cell) {
            t.flags[i] |= core::kCellBoundary;
            t.boundary.push_back({float(ccx), float(ccy), float(road.z(ccx, ccy))});
          }
        }
      }
      store.bytes[{tx, ty}] = core::encode_tile(t);
      meta.tiles.push_back({tx, ty});
    }
  }
  return meta;
}

/// A vehicle pose on the road at (x, y) heading +x, following grade and crossfall.
inline Eigen::Isometry3d road_pose(const Road& road, double x, double y) {
  Eigen::Isometry3d t = Eigen::Isometry3d::Identity();
  const double pitch = -std::atan(road.grade);  // nose up on an uphill grade: negative about +y
  const double roll = std::atan(road.crossfall);
  t.linear() = core::rotation_from_rpy_deg(roll * 180 / M_PI, pitch * 180 / M_PI, 0.0);
  t.translation() = Eigen::Vector3d(x, y, road.road_z(x, y));
  return t;
}

/// Ray parameter of a ray's first hit on extra (non-ground) objects, infinity for none.
using RayHit = std::function<double(const Eigen::Vector3d& origin, const Eigen::Vector3d& dir)>;

/// A live frame of points in the lidar frame, seen from the TRUE lidar pose: the road, the
/// berms, a 2 m x 2 m x 1.5 m box ahead and any extra objects (non-ground). truth gets
/// 1 ground / 2 non-ground per point.
inline void make_frame(const Road& road, const Eigen::Isometry3d& map_from_lidar, core::Frame& f,
                       std::vector<std::uint8_t>& truth, std::vector<std::uint8_t>& in_road,
                       double box_x, double noise = 0.01, unsigned seed = 1, const RayHit& extra = {}) {
  std::mt19937 rng(seed);
  std::normal_distribution<double> nz(0.0, noise);
  f.resize(core::kPointsPerFrameSingle);
  truth.assign(f.size(), 0);
  in_road.assign(f.size(), 0);
  const Eigen::Isometry3d lidar_from_map = map_from_lidar.inverse();
  const Eigen::Vector3d o = map_from_lidar.translation();
  std::size_t i = 0;
  for (int row = 0; row < 126 && i < f.size(); ++row) {
    for (int col = 0; col < 625 && i < f.size(); ++col, ++i) {
      // A fan of rays, marched to the surface (or the box).
      const double az = (-60.0 + 120.0 * col / 624.0) * M_PI / 180.0;
      const double el = (-2.0 - 23.0 * row / 125.0) * M_PI / 180.0;
      const Eigen::Vector3d dir_l(std::cos(el) * std::cos(az), std::cos(el) * std::sin(az), std::sin(el));
      const Eigen::Vector3d dir = map_from_lidar.linear() * dir_l;
      auto inside = [&](double tt, std::uint8_t& c) {
        const Eigen::Vector3d q = o + tt * dir;
        if (std::abs(q.x() - box_x) < 1.0 && std::abs(q.y()) < 1.0 &&
            q.z() < road.road_z(q.x(), q.y()) + 1.5) {
          c = 2;
          return true;
        }
        if (q.z() <= road.z(q.x(), q.y())) {
          c = road.is_ground(q.x(), q.y()) ? 1 : 2;
          return true;
        }
        return false;
      };
      bool hit = false;
      std::uint8_t cls = 0;
      Eigen::Vector3d p;
      for (double t = 0.5; t < 120.0; t += 0.25) {
        if (!inside(t, cls)) continue;
        double lo = t - 0.25, hi = t;  // bisection to the surface
        for (int k = 0; k < 10; ++k) {
          const double mid = 0.5 * (lo + hi);
          std::uint8_t c2 = 0;
          if (inside(mid, c2)) {
            hi = mid;
            cls = c2;
          } else {
            lo = mid;
          }
        }
        p = o + hi * dir;
        hit = true;
        break;
      }
      if (extra) {
        const double te = extra(o, dir);
        if (te < (hit ? (p - o).norm() : std::numeric_limits<double>::infinity())) {
          p = o + te * dir;
          cls = 2;
          hit = true;
        }
      }
      if (!hit) {
        f.valid()[i] = 0;
        f.x()[i] = f.y()[i] = f.z()[i] = 0;
        continue;
      }
      p.z() += nz(rng);
      const Eigen::Vector3d l = lidar_from_map * p;
      f.x()[i] = float(l.x());
      f.y()[i] = float(l.y());
      f.z()[i] = float(l.z());
      f.valid()[i] = 1;
      f.time_us()[i] = 0;
      f.intensity()[i] = 50;
      f.return_num()[i] = 0;
      truth[i] = cls;
      in_road[i] = road.is_road(p.x(), p.y()) ? 1 : 0;
    }
  }
  for (; i < f.size(); ++i) f.valid()[i] = 0;
}

inline core::PoseSample sample_at(const Eigen::Isometry3d& t, std::int64_t utc_us) {
  core::PoseSample s;
  s.utc_us = utc_us;
  s.position = t.translation();
  s.rotation = Eigen::Quaterniond(t.linear());
  s.fix = core::NavFix::kRtkFixed;
  s.usable = true;
  s.sigma_xy = 0.02F;
  s.sigma_z = 0.03F;
  s.sigma_att_deg = 0.05F;
  s.sigma_yaw_deg = 0.1F;
  return s;
}

}  // namespace pitseg::test
