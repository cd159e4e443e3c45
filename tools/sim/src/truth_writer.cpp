#include "pitseg/sim/truth_writer.hpp"

#include <cinttypes>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <stdexcept>

#include "pitseg/sim/semantics.hpp"

namespace pitseg::sim {

namespace {
std::ofstream open_out(const std::string& path) {
  std::ofstream f(path, std::ios::binary);
  if (!f) throw std::runtime_error(path + ": cannot create");
  return f;
}
}  // namespace

std::string frame_name(std::size_t frame) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%06zu", frame);
  return buf;
}

TruthWriter::TruthWriter(std::string dir) : dir_(std::move(dir)) {}

void TruthWriter::write_frame(const FrameData& f) {
  const std::string base = dir_ + "/" + frame_name(f.frame);
  {
    auto out = open_out(base + ".label");
    out.write(reinterpret_cast<const char*>(f.labels.data()),
              static_cast<std::streamsize>(f.labels.size()));
    if (!out) throw std::runtime_error(base + ".label: write failed");
  }
  {
    // uint16 little-endian, whatever the host.
    std::vector<std::uint8_t> le(f.semantics.size() * 2);
    for (std::size_t i = 0; i < f.semantics.size(); ++i) {
      le[2 * i] = static_cast<std::uint8_t>(f.semantics[i] & 0xFF);
      le[2 * i + 1] = static_cast<std::uint8_t>(f.semantics[i] >> 8);
    }
    auto out = open_out(base + ".sem");
    out.write(reinterpret_cast<const char*>(le.data()), static_cast<std::streamsize>(le.size()));
    if (!out) throw std::runtime_error(base + ".sem: write failed");
  }
  rows_.push_back({f.frame, f.stamp_utc_us, f.labels.size(), f.valid});
}

void TruthWriter::write_frames_csv() const {
  auto out = open_out(dir_ + "/frames.csv");
  out << "frame,stamp_utc_us,points,valid_points,fallback,registration\n";
  for (const Row& r : rows_) {
    out << r.frame << ',' << r.stamp << ',' << r.points << ',' << r.valid << ",0,truth\n";
  }
}

void TruthWriter::write_semantics_csv() const {
  auto out = open_out(dir_ + "/semantics.csv");
  out << "id,name\n";
  for (std::uint16_t i = 0; i < kSemanticCount; ++i) {
    out << i << ',' << semantic_name(static_cast<Semantic>(i)) << '\n';
  }
}

void TruthWriter::write_poses(const PoseTable& poses, std::int64_t start_utc_us,
                              double duration_s) const {
  auto out = open_out(dir_ + "/poses.csv");
  out << "utc_us,x,y,z,qw,qx,qy,qz\n";
  const auto n = static_cast<std::size_t>(std::floor(duration_s * 200.0 + 1e-9));
  char buf[256];
  for (std::size_t i = 0; i <= n; ++i) {
    const std::int64_t us = static_cast<std::int64_t>(i) * 5000;
    const Eigen::Isometry3d p = poses.at(static_cast<double>(us) * 1e-6);
    const Eigen::Quaterniond q(p.linear());
    std::snprintf(buf, sizeof buf, "%" PRId64 ",%.4f,%.4f,%.4f,%.9f,%.9f,%.9f,%.9f\n",
                  start_utc_us + us, p.translation().x(),
                  p.translation().y(), p.translation().z(), q.w(), q.x(), q.y(), q.z());
    out << buf;
  }
}

void TruthWriter::write_nav_errors(const std::vector<NavEpoch>& epochs) const {
  auto out = open_out(dir_ + "/nav_errors.csv");
  out << "utc_us,status,de_m,dn_m,du_m,droll_deg,dpitch_deg,dheading_deg\n";
  char buf[256];
  for (const NavEpoch& e : epochs) {
    std::snprintf(buf, sizeof buf, "%lld,%02X,%.4f,%.4f,%.4f,%.4f,%.4f,%.4f\n",
                  static_cast<long long>(e.sample.utc_us), unsigned{e.sample.quality.status},
                  e.pos_error.x(), e.pos_error.y(), e.pos_error.z(), e.att_error.x(),
                  e.att_error.y(), e.att_error.z());
    out << buf;
  }
}

void write_road_boundaries(const RoadNetwork& roads, const Heightfield& terrain,
                           const std::string& path) {
  auto out = open_out(path);
  out << "road,side,piece,x,y,z\n";
  char buf[256];
  for (const Road& road : roads.roads()) {
    for (const int side : {1, -1}) {
      int piece = 0;
      bool open = false;
      for (double s = 0.0; s <= road.length(); s += 1.0) {
        const double e = road.half_width(s, side) + road.side(side).shoulder_m;
        double x = 0.0;
        double y = 0.0;
        road.to_world(s, side * e, x, y);
        // A toe only exists where the ground just outside is not another road (berm gaps).
        double xo = 0.0;
        double yo = 0.0;
        road.to_world(s, side * (e + 0.6), xo, yo);
        const bool inside = terrain.contains(x, y) && terrain.contains(xo, yo);
        const auto sem = inside ? terrain.semantic_at(xo, yo) : Semantic::kNone;
        const bool gap = sem == Semantic::kRoad || sem == Semantic::kPuddle || sem == Semantic::kShoulder;
        if (!inside || gap) {
          if (open) ++piece;
          open = false;
          continue;
        }
        open = true;
        std::snprintf(buf, sizeof buf, "%s,%s,%d,%.3f,%.3f,%.3f\n", road.spec().id.c_str(),
                      side > 0 ? "left" : "right", piece, x, y, terrain.height(x, y));
        out << buf;
      }
    }
  }
}

}  // namespace pitseg::sim
