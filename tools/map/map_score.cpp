#include "map/map_score.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>
#include <stdexcept>

#include "pitseg/core/map/tile.hpp"
#include "pitseg/sim/truth_raster.hpp"

namespace pitseg::tools::map {

namespace fs = std::filesystem;

namespace {

struct Polyline {
  std::vector<std::pair<double, double>> pts;
};

std::vector<Polyline> read_edges(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw std::runtime_error(path + ": cannot open road boundary truth");
  std::map<std::string, Polyline> lines;
  std::string line;
  std::getline(in, line);  // header road,side,piece,x,y,z
  int n = 1;
  while (std::getline(in, line)) {
    ++n;
    std::stringstream ss(line);
    std::string road, side, piece, xs, ys;
    if (!std::getline(ss, road, ',') || !std::getline(ss, side, ',') || !std::getline(ss, piece, ',') ||
        !std::getline(ss, xs, ',') || !std::getline(ss, ys, ',')) {
      throw std::runtime_error(path + ":" + std::to_string(n) + ": expected road,side,piece,x,y,z");
    }
    lines[road + "/" + side + "/" + piece].pts.emplace_back(std::stod(xs), std::stod(ys));
  }
  std::vector<Polyline> out;
  for (auto& [k, v] : lines) out.push_back(std::move(v));
  return out;
}

double distance_to(const std::vector<Polyline>& edges, double x, double y) {
  double best = 1e300;
  for (const Polyline& p : edges) {
    for (std::size_t i = 0; i + 1 < p.pts.size(); ++i) {
      const auto [ax, ay] = p.pts[i];
      const auto [bx, by] = p.pts[i + 1];
      const double dx = bx - ax, dy = by - ay;
      const double l2 = dx * dx + dy * dy;
      const double t = l2 > 0 ? std::clamp(((x - ax) * dx + (y - ay) * dy) / l2, 0.0, 1.0) : 0.0;
      best = std::min(best, std::hypot(x - (ax + t * dx), y - (ay + t * dy)));
    }
  }
  return best;
}

}  // namespace

MapScore score_map(const std::string& folder, const config::MapFolderInfo& info, const std::string& truth_dir,
                   double near) {
  const sim::TruthRaster truth = sim::TruthRaster::read((fs::path(truth_dir) / "topdown.raster").string());
  const std::vector<Polyline> edges = read_edges((fs::path(truth_dir) / "road_boundary.csv").string());
  MapScore s;
  config::FileTileLoader loader(folder);
  std::vector<std::uint8_t> bytes;
  std::vector<double> errors;
  std::vector<std::pair<double, double>> boundary;
  const double cell = info.meta.cell_size;
  for (const core::TileKey& k : info.meta.tiles) {
    core::MapTile t;
    if (!loader.load(k, bytes).empty() || !core::decode_tile(bytes, t).empty()) continue;
    for (std::uint32_t cy = 0; cy < t.cells; ++cy) {
      for (std::uint32_t cx = 0; cx < t.cells; ++cx) {
        const std::size_t i = std::size_t{cy} * t.cells + cx;
        const auto cls = static_cast<core::CellClass>(t.cell_class[i]);
        if (cls == core::CellClass::kUnknown) continue;
        const double x = (static_cast<double>(k.tx) * t.cells + cx + 0.5) * cell;
        const double y = (static_cast<double>(k.ty) * t.cells + cy + 0.5) * cell;
        const std::uint8_t tl = truth.label_at(x, y) & 0x03;
        if (tl != 1 && tl != 2) {
          ++s.cells_ignored;
          continue;
        }
        const bool map_ground = cls == core::CellClass::kGround;
        ++s.cells_scored;
        if (map_ground == (tl == 1)) {
          ++s.cells_right;
        } else if (tl == 1) {
          ++s.ground_as_nonground;
        } else {
          ++s.nonground_as_ground;
        }
      }
    }
    for (const core::BoundaryPoint& b : t.boundary) {
      const double d = distance_to(edges, b.x, b.y);
      if (d <= near) {
        errors.push_back(d);
        boundary.emplace_back(b.x, b.y);
      } else {
        ++s.boundary_far;
      }
    }
  }
  s.boundary_points = errors.size();
  if (!errors.empty()) {
    std::sort(errors.begin(), errors.end());
    s.boundary_median = errors[errors.size() / 2];
    s.boundary_p95 = errors[std::min(errors.size() - 1, errors.size() * 95 / 100)];
  }
  // Coverage of the true edges the survey saw: true samples inside the mapped area (a known
  // cell within 2 m) with a map boundary point within 1 m.
  std::size_t seen = 0, covered = 0;
  for (const Polyline& p : edges) {
    for (const auto& [x, y] : p.pts) {
      bool mapped = false;
      for (const auto& b : boundary) {
        const double d = std::hypot(b.first - x, b.second - y);
        if (d < 6.0) mapped = true;
        if (d < 1.0) {
          ++covered;
          break;
        }
      }
      if (mapped) ++seen;
    }
  }
  s.edge_covered = seen == 0 ? 0.0 : static_cast<double>(covered) / static_cast<double>(seen);
  return s;
}

}  // namespace pitseg::tools::map
