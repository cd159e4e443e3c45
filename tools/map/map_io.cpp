#include "map/map_io.hpp"

#include <pcl/io/pcd_io.h>
#include <pcl/point_types.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <limits>
#include <map>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <stdexcept>

namespace pitseg::tools::map {

namespace fs = std::filesystem;

void write_map(const std::string& folder, const MapBuilder& builder, config::MapFolderInfo info) {
  fs::create_directories(fs::path(folder) / "tiles");
  info.meta.tiles.clear();
  const double size = double{builder.config().cell} * builder.config().tile_cells;
  std::map<std::pair<int, int>, pcl::PointCloud<pcl::PointXYZL>> clouds;
  for (const core::MapTile& t : builder.tiles()) {
    config::write_tile(folder, t);
    info.meta.tiles.push_back(t.key);
    clouds[{t.key.tx, t.key.ty}];
  }
  for (const LabelledPoint& p : builder.points()) {
    const int tx = static_cast<int>(std::floor(p.x / size));
    const int ty = static_cast<int>(std::floor(p.y / size));
    auto it = clouds.find({tx, ty});
    if (it == clouds.end()) continue;
    pcl::PointXYZL q;
    q.x = p.x;
    q.y = p.y;
    q.z = p.z;
    q.label = static_cast<std::uint32_t>(p.ground) + (p.boundary != 0 ? 4U : 0U);
    it->second.push_back(q);
  }
  for (auto& [key, cloud] : clouds) {
    if (cloud.empty()) continue;
    const std::string path = (fs::path(folder) / "tiles" /
                              ("tile_" + std::to_string(key.first) + "_" + std::to_string(key.second) + ".pcd"))
                                 .string();
    if (pcl::io::savePCDFileBinary(path, cloud) != 0) throw std::runtime_error(path + ": cannot write PCD");
  }
  config::save_map_info(folder, info);
}

MapSummary summarise_map(const std::string& folder, const config::MapFolderInfo& info) {
  MapSummary s;
  config::FileTileLoader loader(folder);
  std::vector<std::uint8_t> bytes;
  bool first = true;
  s.min_z = std::numeric_limits<double>::max();
  s.max_z = -s.min_z;
  const double size = info.meta.tile_size();
  for (const core::TileKey& k : info.meta.tiles) {
    std::string err = loader.load(k, bytes);
    core::MapTile t;
    if (err.empty()) err = core::decode_tile(bytes, t);
    if (!err.empty()) {
      s.errors.push_back(loader.name(k) + ": " + err);
      continue;
    }
    ++s.tiles;
    const double x0 = k.tx * size, y0 = k.ty * size;
    if (first) {
      s.min_x = x0;
      s.min_y = y0;
      s.max_x = x0 + size;
      s.max_y = y0 + size;
      first = false;
    }
    s.min_x = std::min(s.min_x, x0);
    s.min_y = std::min(s.min_y, y0);
    s.max_x = std::max(s.max_x, x0 + size);
    s.max_y = std::max(s.max_y, y0 + size);
    for (std::size_t i = 0; i < t.size(); ++i) {
      const auto c = static_cast<core::CellClass>(t.cell_class[i]);
      if (!std::isnan(t.z_min[i])) s.min_z = std::min(s.min_z, double{t.z_min[i]});
      if (!std::isnan(t.z_max[i])) s.max_z = std::max(s.max_z, double{t.z_max[i]});
      if (c == core::CellClass::kUnknown) {
        if (t.count[i] > 0) ++s.cells_undecided;
        continue;
      }
      ++s.cells_known;
      if (c == core::CellClass::kGround) ++s.cells_ground;
      if (c == core::CellClass::kNonGround) ++s.cells_nonground;
      if (c == core::CellClass::kMixed) ++s.cells_mixed;
      if ((t.flags[i] & core::kCellBoundary) != 0) ++s.cells_boundary;
      if ((t.flags[i] & core::kCellInterpolated) != 0) ++s.cells_interpolated;
    }
    s.boundary_points += t.boundary.size();
  }
  if (s.min_z > s.max_z) s.min_z = s.max_z = 0;
  return s;
}

namespace {
constexpr std::uint8_t kUndecided = 255;  // the picture's class for a seen cell left unknown
}  // namespace

void render_map_png(const std::string& folder, const config::MapFolderInfo& info,
                    const std::string& png, int ppc) {
  const MapSummary sum = summarise_map(folder, info);
  if (sum.tiles == 0) throw std::runtime_error(folder + ": no tile could be read");
  const double cell = info.meta.cell_size;
  const int w = static_cast<int>(std::lround((sum.max_x - sum.min_x) / cell));
  const int h = static_cast<int>(std::lround((sum.max_y - sum.min_y) / cell));
  if (static_cast<long>(w) * h * ppc * ppc > 400'000'000L) {
    throw std::runtime_error("map too large to render at this resolution; lower --pixels-per-cell");
  }
  cv::Mat height(h, w, CV_32F, cv::Scalar(std::numeric_limits<float>::quiet_NaN()));
  cv::Mat cls(h, w, CV_8U, cv::Scalar(0));
  cv::Mat flags(h, w, CV_8U, cv::Scalar(0));
  config::FileTileLoader loader(folder);
  std::vector<std::uint8_t> bytes;
  for (const core::TileKey& k : info.meta.tiles) {
    core::MapTile t;
    if (!loader.load(k, bytes).empty() || !core::decode_tile(bytes, t).empty()) continue;
    const int ox = static_cast<int>(std::lround((k.tx * info.meta.tile_size() - sum.min_x) / cell));
    const int oy = static_cast<int>(std::lround((k.ty * info.meta.tile_size() - sum.min_y) / cell));
    for (std::uint32_t cy = 0; cy < t.cells; ++cy) {
      for (std::uint32_t cx = 0; cx < t.cells; ++cx) {
        const std::size_t i = std::size_t{cy} * t.cells + cx;
        if (t.cell_class[i] == 0 && t.count[i] == 0) continue;  // never seen
        const int px = ox + static_cast<int>(cx);
        const int py = h - 1 - (oy + static_cast<int>(cy));  // north up
        if (px < 0 || py < 0 || px >= w || py >= h) continue;
        height.at<float>(py, px) = std::isnan(t.ground_z[i]) ? t.z_max[i] : t.ground_z[i];
        cls.at<std::uint8_t>(py, px) = t.cell_class[i] == 0 ? kUndecided : t.cell_class[i];
        flags.at<std::uint8_t>(py, px) = t.flags[i];
      }
    }
  }
  const double zr = std::max(1e-3, sum.max_z - sum.min_z);
  cv::Mat img(h, w, CV_8UC3, cv::Scalar(40, 40, 40));
  for (int y = 0; y < h; ++y) {
    for (int x = 0; x < w; ++x) {
      const float z = height.at<float>(y, x);
      if (std::isnan(z)) continue;
      // Hill shading from the west neighbour plus a height ramp.
      const float zw = x > 0 && !std::isnan(height.at<float>(y, x - 1)) ? height.at<float>(y, x - 1) : z;
      const double shade = std::clamp(0.75 + 2.0 * (z - zw), 0.35, 1.0);
      const double v = std::clamp((z - sum.min_z) / zr, 0.0, 1.0);  // (a ground plane may lie below its points)
      const auto base = static_cast<int>(90 + 140 * v);
      cv::Vec3b col(static_cast<uchar>(base), static_cast<uchar>(base), static_cast<uchar>(base));
      const std::uint8_t c = cls.at<std::uint8_t>(y, x);
      if (c == 1) col = cv::Vec3b(static_cast<uchar>(base * 0.55), static_cast<uchar>(std::min(255, base + 20)), static_cast<uchar>(base * 0.55));
      if (c == 2) col = cv::Vec3b(static_cast<uchar>(base * 0.45), static_cast<uchar>(base * 0.45), static_cast<uchar>(std::min(255, base + 30)));
      if (c == 3) col = cv::Vec3b(static_cast<uchar>(base * 0.4), static_cast<uchar>(std::min(255, base + 10)), static_cast<uchar>(std::min(255, base + 10)));
      if (c == kUndecided) col = cv::Vec3b(static_cast<uchar>(std::min(255, base + 30)), static_cast<uchar>(base * 0.45), static_cast<uchar>(std::min(255, base + 30)));
      for (int k = 0; k < 3; ++k) col[k] = static_cast<uchar>(col[k] * shade);
      if ((flags.at<std::uint8_t>(y, x) & core::kCellInterpolated) != 0) col = cv::Vec3b(200, 120, 60);
      if ((flags.at<std::uint8_t>(y, x) & core::kCellBoundary) != 0) col = cv::Vec3b(0, 230, 255);
      img.at<cv::Vec3b>(y, x) = col;
    }
  }
  cv::Mat out;
  cv::resize(img, out, cv::Size(w * ppc, h * ppc), 0, 0, cv::INTER_NEAREST);
  // Legend and a 50 m scale bar.
  const int bar = static_cast<int>(50.0 / cell * ppc);
  cv::rectangle(out, cv::Point(10, out.rows - 40), cv::Point(10 + bar, out.rows - 34), cv::Scalar(255, 255, 255), cv::FILLED);
  cv::putText(out, "50 m", cv::Point(10, out.rows - 44), cv::FONT_HERSHEY_SIMPLEX, 0.5, cv::Scalar(255, 255, 255), 1);
  const char* names[] = {"ground", "non-ground", "mixed", "boundary", "interpolated", "undecided (seen, unknown)"};
  const cv::Scalar colours[] = {{60, 200, 60}, {60, 60, 220}, {60, 190, 190}, {0, 230, 255}, {200, 120, 60}, {220, 80, 220}};
  for (int i = 0; i < 6; ++i) {
    cv::rectangle(out, cv::Point(10, 10 + 18 * i), cv::Point(24, 24 + 18 * i), colours[i], cv::FILLED);
    cv::putText(out, names[i], cv::Point(30, 22 + 18 * i), cv::FONT_HERSHEY_SIMPLEX, 0.45, cv::Scalar(255, 255, 255), 1);
  }
  if (!cv::imwrite(png, out)) throw std::runtime_error(png + ": cannot write PNG");
}

}  // namespace pitseg::tools::map
