#include "map/map_score.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <limits>
#include <map>
#include <numbers>
#include <sstream>
#include <stdexcept>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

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

// Median and p95 of v (sorted here); left as they are when v is empty.
void median_p95(std::vector<double>& v, double& median, double& p95) {
  if (v.empty()) return;
  std::sort(v.begin(), v.end());
  median = v[v.size() / 2];
  p95 = v[std::min(v.size() - 1, v.size() * 95 / 100)];
}

}  // namespace

MapScore score_map(const std::string& folder, const config::MapFolderInfo& info, const std::string& truth_dir,
                   double near, const std::string& png, const std::string& csv) {
  struct Mark {
    double x, y;
    int kind;  // 0 right ground, 1 right non-ground, 2 ground as non-ground, 3 non-ground as ground
  };
  std::vector<Mark> marks;
  std::ofstream rows;
  if (!csv.empty()) {
    rows.open(csv);
    if (!rows) throw std::runtime_error(csv + ": cannot create");
    rows << "x,y,kind,truth_class,truth_semantic,truth_z,truth_slope_deg,edge_dist,map_class,map_flags,count,"
            "ground_count,ground_z,z_min,z_max\n";
  }
  static constexpr const char* kKinds[4] = {"ground", "nonground", "ground_as_nonground", "nonground_as_ground"};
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
        if (cls == core::CellClass::kUnknown && t.count[i] == 0) continue;  // never seen
        const double x = (static_cast<double>(k.tx) * t.cells + cx + 0.5) * cell;
        const double y = (static_cast<double>(k.ty) * t.cells + cy + 0.5) * cell;
        const std::uint8_t tl = truth.label_at(x, y) & 0x03;
        if (tl != 1 && tl != 2) {
          ++s.cells_ignored;
          continue;
        }
        if (cls == core::CellClass::kUnknown) {  // seen, undecided
          ++(tl == 1 ? s.undecided_ground : s.undecided_nonground);
          continue;
        }
        const bool map_ground = cls == core::CellClass::kGround;
        ++s.cells_scored;
        int kind = 0;
        if (map_ground == (tl == 1)) {
          ++s.cells_right;
          kind = map_ground ? 0 : 1;
        } else if (tl == 1) {
          ++s.ground_as_nonground;
          kind = 2;
        } else {
          ++s.nonground_as_ground;
          kind = 3;
        }
        if (!png.empty()) marks.push_back({x, y, kind});
        if (rows.is_open()) {
          const std::uint8_t tl_full = truth.label_at(x, y);
          std::size_t ti = 0, tj = 0;
          double tz = std::numeric_limits<double>::quiet_NaN(), slope = tz;
          unsigned sem = 0;
          if (truth.cell_of(x, y, ti, tj)) {
            tz = truth.z(ti, tj);
            sem = truth.semantic(ti, tj);
            // Central differences of the truth heights (one cell either side where there is one).
            auto zat = [&](std::size_t ci, std::size_t cj) {
              return ci < truth.width() && cj < truth.height() ? double{truth.z(ci, cj)}
                                                            : std::numeric_limits<double>::quiet_NaN();
            };
            const double gx = (zat(ti + 1, tj) - zat(ti - 1, tj)) / (2.0 * truth.cell());
            const double gy = (zat(ti, tj + 1) - zat(ti, tj - 1)) / (2.0 * truth.cell());
            slope = std::atan(std::hypot(gx, gy)) * 180.0 / std::numbers::pi;
          }
          char line[512];
          std::snprintf(line, sizeof line, "%.2f,%.2f,%s,%u,%u,%.3f,%.1f,%.2f,%u,%u,%u,%u,%.3f,%.3f,%.3f\n", x, y,
                        kKinds[kind], unsigned{tl_full}, sem, tz, slope, distance_to(edges, x, y),
                        unsigned{t.cell_class[i]}, unsigned{t.flags[i]}, unsigned{t.count[i]},
                        unsigned{t.ground_count[i]}, double{t.ground_z[i]}, double{t.z_min[i]}, double{t.z_max[i]});
          rows << line;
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
  median_p95(errors, s.boundary_median, s.boundary_p95);
  // Coverage of the true edges the survey saw: of the true samples with a map boundary point
  // within 6 m (a sample farther from every one counts as unseen, a gap longer than about 12 m
  // too), those with one within 1 m; and each seen sample's distance to the nearest.
  std::size_t seen = 0, covered = 0;
  std::vector<double> to_map;  // per seen sample: the nearest map boundary point
  for (const Polyline& p : edges) {
    for (const auto& [x, y] : p.pts) {
      double nearest = std::numeric_limits<double>::infinity();
      for (const auto& b : boundary) nearest = std::min(nearest, std::hypot(b.first - x, b.second - y));
      if (!(nearest < 6.0)) continue;
      ++seen;
      covered += nearest < 1.0 ? 1 : 0;
      to_map.push_back(nearest);
    }
  }
  s.edge_covered = seen == 0 ? 0.0 : static_cast<double>(covered) / static_cast<double>(seen);
  median_p95(to_map, s.edge_median, s.edge_p95);
  if (rows.is_open() && !rows.flush()) throw std::runtime_error(csv + ": write failed");
  if (!png.empty() && !marks.empty()) {
    double x0 = marks[0].x, x1 = x0, y0 = marks[0].y, y1 = y0;
    for (const Mark& m : marks) {
      x0 = std::min(x0, m.x);
      x1 = std::max(x1, m.x);
      y0 = std::min(y0, m.y);
      y1 = std::max(y1, m.y);
    }
    constexpr int kPx = 2;
    const int w = static_cast<int>((x1 - x0) / cell) + 1, h = static_cast<int>((y1 - y0) / cell) + 1;
    cv::Mat img(h * kPx, w * kPx, CV_8UC3, cv::Scalar(30, 30, 30));
    const cv::Scalar colours[4] = {{60, 140, 60}, {50, 50, 140}, {0, 165, 255}, {255, 0, 255}};
    for (const Mark& m : marks) {
      const int px = static_cast<int>((m.x - x0) / cell) * kPx;
      const int py = (h - 1 - static_cast<int>((m.y - y0) / cell)) * kPx;
      cv::rectangle(img, cv::Rect(px, py, kPx, kPx), colours[m.kind], cv::FILLED);
    }
    const char* names[4] = {"ground ok", "non-ground ok", "truth ground, map non-ground", "truth non-ground, map ground"};
    for (int i = 0; i < 4; ++i) {
      cv::rectangle(img, cv::Point(8, 8 + 16 * i), cv::Point(20, 20 + 16 * i), colours[i], cv::FILLED);
      cv::putText(img, names[i], cv::Point(26, 19 + 16 * i), cv::FONT_HERSHEY_SIMPLEX, 0.4, cv::Scalar(255, 255, 255), 1);
    }
    if (!cv::imwrite(png, img)) throw std::runtime_error(png + ": cannot write PNG");
  }
  return s;
}

}  // namespace pitseg::tools::map
