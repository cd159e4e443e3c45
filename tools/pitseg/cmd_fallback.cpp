// pitseg fallback: the map-free segmenter on a KITTI-format scan (.bin, float32 x y z i), so it
// can be compared with published methods through `pitseg eval --kitti`.
#include <CLI/CLI.hpp>

#include <chrono>
#include <cstdio>
#include <filesystem>
#include <memory>

#include "common/kitti.hpp"
#include "common/label_io.hpp"
#include "pitseg/commands.hpp"
#include "pitseg/core/fallback.hpp"

namespace pitseg::tools {
namespace {

namespace fs = std::filesystem;

struct FallbackOptions {
  std::string input;
  std::string out;
  float sensor_height = 1.73F;
};

void segment_one(const fs::path& in, const fs::path& out, core::FallbackSegmenter& seg) {
  const KittiScan scan = read_kitti_scan(in);
  const std::size_t n = scan.x.size();
  std::vector<std::uint8_t> valid(n, 1), labels(n, 0);
  const auto t0 = std::chrono::steady_clock::now();
  const core::FallbackReport r = seg.segment(scan.x, scan.y, scan.z, valid, labels);
  const double ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
  if (!r.input_ok) throw std::runtime_error(in.string() + ": more points than the segmenter holds");
  write_labels(out, labels);
  std::printf("%s: %zu points, ground %u, non-ground %u, invalid %u, %.2f ms -> %s\n", in.string().c_str(), n,
              r.ground, r.nonground, r.invalid, ms, out.string().c_str());
}

}  // namespace

void add_fallback_command(CLI::App& app) {
  auto o = std::make_shared<FallbackOptions>();
  CLI::App* cmd = app.add_subcommand(
      "fallback", "Map-free ground segmentation of KITTI-format scans (.bin) into label files");
  cmd->add_option("input", o->input, "a .bin scan or a folder of them")->required()->check(CLI::ExistingPath);
  cmd->add_option("--out", o->out, "label file (for one scan) or folder (for a folder)")->required();
  cmd->add_option("--sensor-height", o->sensor_height, "sensor above the ground, m (KITTI 1.73, RELLIS ~1.3)")
      ->capture_default_str();
  cmd->callback([o]() {
    core::FallbackConfig c;
    c.sensor_height = o->sensor_height;
    core::FallbackSegmenter seg(c, 262'144);
    if (fs::is_directory(o->input)) {
      fs::create_directories(o->out);
      std::vector<fs::path> scans;
      for (const auto& e : fs::directory_iterator(o->input)) {
        if (e.path().extension() == ".bin") scans.push_back(e.path());
      }
      std::sort(scans.begin(), scans.end());
      for (const auto& p : scans) segment_one(p, fs::path(o->out) / (p.stem().string() + ".label"), seg);
    } else {
      segment_one(o->input, o->out, seg);
    }
  });
}

}  // namespace pitseg::tools
