// pitseg run: replay a recording through the segmentation core as fast as possible and write
// a label folder (the same core the daemon runs).
#include <CLI/CLI.hpp>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <map>
#include <memory>
#include <stdexcept>

#include "common/label_io.hpp"
#include "common/lidar_replay.hpp"
#include "common/nav_loader.hpp"
#include "common/progress.hpp"
#include "common/recording.hpp"
#include "pitseg/commands.hpp"
#include "pitseg/config/daemon_config.hpp"
#include "pitseg/config/map_files.hpp"
#include "pitseg/config/rig_yaml.hpp"
#include "pitseg/core/segmenter.hpp"

namespace pitseg::tools {
namespace {

struct RunOptions {
  std::string recording;
  std::string map;
  std::string out;
  std::string rig;
  std::string poses;
  std::string config;  // pitsegd YAML: its core.segmenter settings
  std::string report_csv;  // one row per frame of the core's report
  bool k_given = false;
  bool no_roi = false, no_registration = false, no_stage2 = false, no_warm_start = false, no_deskew = false;
  bool no_fallback = false, frozen = false, fallback_only = false;
  float k = core::SegmenterConfig{}.background.k;
  bool quiet = false;
};

std::int64_t steady_ns() noexcept {
  return std::chrono::duration_cast<std::chrono::nanoseconds>(
             std::chrono::steady_clock::now().time_since_epoch())
      .count();
}

double percentile(std::vector<double> v, double p) {
  if (v.empty()) return 0.0;
  std::sort(v.begin(), v.end());
  const auto k = static_cast<std::size_t>(p * static_cast<double>(v.size() - 1) + 0.5);
  return v[std::min(k, v.size() - 1)];
}

int run(const RunOptions& o) {
  const Recording rec = open_recording(o.recording);
  const std::string rig_path = !o.rig.empty() ? o.rig : rec.rig;
  if (rig_path.empty()) throw std::runtime_error("no rig: pass --rig or put rig.yaml in the recording");
  const core::Rig rig = config::load_rig(rig_path);

  std::vector<core::PoseSample> samples;
  if (!o.poses.empty()) {
    samples = load_pose_csv(o.poses);
  } else {
    const std::string nav = !rec.nav_serial.empty() ? rec.nav_serial : rec.nav_can;
    if (nav.empty()) throw std::runtime_error(rec.dir + ": no nav.gpchc / nav.candump.log and no --poses");
    samples = load_nav_poses(nav, rig).poses;
  }
  const core::PoseBuffer poses = make_pose_buffer(samples);

  std::unique_ptr<config::FileTileLoader> loader;
  std::unique_ptr<core::PriorMap> map;
  if (!o.map.empty() && !o.fallback_only) {
    const config::MapFolderInfo info = config::load_map_info(o.map);
    const double d = std::hypot(info.meta.origin.latitude_deg - rig.origin.latitude_deg,
                                info.meta.origin.longitude_deg - rig.origin.longitude_deg);
    if (d > 1e-7) {
      throw std::runtime_error("the map's origin (" + o.map + "/map.yaml) differs from the rig's (" +
                               rig_path + "): they must describe the same site frame");
    }
    loader = std::make_unique<config::FileTileLoader>(o.map);
    map = std::make_unique<core::PriorMap>(info.meta, *loader);
  }

  // The core's defaults, or pitsegd's settings from its YAML (so a recording labels as the daemon
  // with that file labels it live); the ablation flags then switch stages off.
  core::SegmenterConfig sc;
  if (!o.config.empty()) sc = config::to_segmenter_config(config::load_daemon_config(o.config).config.core.segmenter);
  if (o.no_roi) sc.use_roi = false;
  if (o.no_registration) sc.use_registration = false;
  if (o.no_stage2) sc.registration.stage2 = false;
  if (o.no_warm_start) sc.warm_start = false;
  if (o.no_deskew) sc.deskew = false;
  if (o.no_fallback) sc.use_fallback = false;
  if (o.frozen) sc.background.frozen = true;
  if (o.k_given) sc.background.k = o.k;
  core::Segmenter seg(sc, rig, map.get(), &steady_ns);

  LabelFolderWriter writer(o.out);
  std::FILE* report = nullptr;
  if (!o.report_csv.empty()) {
    report = std::fopen(o.report_csv.c_str(), "w");
    if (report == nullptr) throw std::runtime_error(o.report_csv + ": cannot create");
    std::fputs("frame,stamp_utc_us,fallback,registration,reason,tz_m,roll_deg,pitch_deg,tx_m,ty_m,yaw_deg,"
               "samples,inliers,rms_m,scale_m,iterations1,iterations2,stage2_cells,cost_before,cost_after,"
               "roi_cells,roi_leaked,valid,ground,nonground,unclassified,in_roi,uncovered,fallback_points,"
               "extrapolated,cells_updated,completed,t_total_ms,t_deskew_ms,t_roi_ms,t_registration_ms,t_background_ms,"
               "t_fallback_ms,start,fit\n",
               report);
  }
  std::vector<std::uint8_t> labels(core::kMaxPointsPerFrame);
  std::vector<Vertex2> polygon;
  std::map<std::string, std::size_t> fallback_reasons, failure_notes, stage2_notes;
  std::vector<double> t_total, t_deskew, t_roi, t_reg, t_bg, t_fb;
  std::size_t frames = 0, registered = 0, stage2 = 0, warm = 0, refined = 0;
  const auto bytes = std::filesystem::file_size(rec.lidar);
  ProgressBar bar("run", bytes, !o.quiet);
  const auto t0 = std::chrono::steady_clock::now();
  // As pitsegd does: every tile near the first nav pose before the first frame, then a few after
  // each frame (core::Segmenter::prefetch_map), so both label a recording alike.
  if (!poses.empty()) (void)seg.prefetch_map_at(poses.oldest().position.x(), poses.oldest().position.y());
  const ReplaySummary sum = replay_lidar(rec.lidar, drivers::rsm1::ReceiverConfig{}, [&](const core::Frame& f) {
    const std::span<std::uint8_t> out(labels.data(), f.size());
    const core::FrameReport r = seg.segment(f.view(), poses, out);
    (void)seg.prefetch_map();
    FrameRecord row;
    row.frame = f.meta.sequence;
    row.stamp_utc_us = f.meta.stamp_utc_us;
    row.valid_points = f.meta.valid_points;
    row.fallback = r.fallback != core::FallbackReason::kNone;
    row.registration = row.fallback ? std::string(core::to_string(r.fallback))
                                    : std::string(core::to_string(r.registration.status));
    writer.write_frame(row, out);
    if (report != nullptr) {
      const core::RegistrationResult& g = r.registration;
      auto ms = [](std::int64_t ns) { return static_cast<double>(ns) * 1e-6; };
      std::fprintf(report,
                   "%llu,%lld,%s,%s,\"%s\",%.4f,%.4f,%.4f,%.4f,%.4f,%.4f,%u,%u,%.4f,%.4f,%d,%d,%u,%.5f,%.5f,"
                   "%u,%d,%u,%u,%u,%u,%u,%u,%u,%u,%u,%u,%.3f,%.3f,%.3f,%.3f,%.3f,%.3f,%s,%.5f\n",
                   static_cast<unsigned long long>(row.frame), static_cast<long long>(row.stamp_utc_us),
                   core::to_string(r.fallback), core::to_string(g.status), g.reason, double{g.tz},
                   double{g.roll_deg}, double{g.pitch_deg}, double{g.tx}, double{g.ty}, double{g.yaw_deg},
                   g.samples, g.inliers, double{g.rms}, double{g.scale}, g.iterations1, g.iterations2, g.cells,
                   double{g.cost_before}, double{g.cost_after}, r.roi.region_cells, r.roi.leaked ? 1 : 0, r.valid,
                   r.ground, r.nonground, r.unclassified, r.in_roi, r.uncovered, r.fallback_points,
                   r.extrapolated, r.cells_updated, r.completed, ms(r.times.total), ms(r.times.deskew), ms(r.times.roi),
                   ms(r.times.registration), ms(r.times.background), ms(r.times.fallback),
                   g.carried ? "carried" : g.warm ? "last" : g.refined ? "refined" : "nav", std::isfinite(g.fit) ? double{g.fit} : -1.0);
    }
    polygon.clear();
    for (const auto& v : seg.roi_polygon()) polygon.push_back({v.x(), v.y()});
    if (polygon.size() >= 3) writer.write_roi(row.frame, polygon);
    ++frames;
    if (row.fallback) ++fallback_reasons[core::to_string(r.fallback)];
    if (r.fallback == core::FallbackReason::kRegistrationFailed) ++failure_notes[r.registration.reason];
    if (r.registration.stage1_ok) ++registered;
    if (r.registration.warm) ++warm;
    if (!r.registration.warm && r.registration.refined) ++refined;
    if (r.registration.stage2_ok) {
      ++stage2;
    } else if (r.registration.stage1_ok) {
      ++stage2_notes[r.registration.reason];
    }
    t_total.push_back(static_cast<double>(r.times.total) * 1e-6);
    t_deskew.push_back(static_cast<double>(r.times.deskew) * 1e-6);
    t_roi.push_back(static_cast<double>(r.times.roi) * 1e-6);
    t_reg.push_back(static_cast<double>(r.times.registration) * 1e-6);
    t_bg.push_back(static_cast<double>(r.times.background) * 1e-6);
    t_fb.push_back(static_cast<double>(r.times.fallback) * 1e-6);
    bar.update(bytes * frames / std::max<std::size_t>(frames + 1, 1));
    return true;
  });
  bar.finish();
  writer.close();
  if (report != nullptr && std::fclose(report) != 0) throw std::runtime_error(o.report_csv + ": write failed");
  const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  std::printf("run %s -> %s\n", o.recording.c_str(), o.out.c_str());
  std::printf("  frames %zu (%.1f frames/s including decode and writing)%s\n", frames,
              static_cast<double>(frames) / std::max(wall, 1e-9), sum.note.empty() ? "" : "");
  if (!sum.note.empty()) std::printf("  note: %s\n", sum.note.c_str());
  std::printf("  map-labelled %zu, registration ok %zu, stage 2 applied %zu, won from the last correction %zu, "
              "by the run again from its own result %zu\n",
              frames - [&] { std::size_t n = 0; for (auto& [k, v] : fallback_reasons) n += v; return n; }(),
              registered, stage2, warm, refined);
  for (const auto& [k, v] : fallback_reasons) std::printf("  fallback: %-22s %zu frames\n", k.c_str(), v);
  for (const auto& [k, v] : failure_notes) std::printf("    registration failed, %s: %zu frames\n", k.c_str(), v);
  for (const auto& [k, v] : stage2_notes) std::printf("  %s: %zu frames\n", k.c_str(), v);
  std::printf("  core time per frame (ms)   median    p99    max\n");
  auto line = [](const char* name, const std::vector<double>& v) {
    std::printf("    %-22s %7.2f %7.2f %7.2f\n", name, percentile(v, 0.5), percentile(v, 0.99), percentile(v, 1.0));
  };
  line("total", t_total);
  line("deskew", t_deskew);
  line("roi", t_roi);
  line("registration", t_reg);
  line("background", t_bg);
  line("fallback", t_fb);
  if (map) {
    for (const auto& e : map->errors()) std::printf("  map error: %s\n", e.c_str());
  }
  return 0;
}

}  // namespace

void add_run_command(CLI::App& app) {
  auto o = std::make_shared<RunOptions>();
  CLI::App* cmd = app.add_subcommand(
      "run", "Replay a recording (lidar.pcap + nav) through the segmentation core; write labels");
  cmd->add_option("recording", o->recording, "recording folder (lidar.pcap, nav.gpchc or nav.candump.log, rig.yaml)")
      ->required()
      ->check(CLI::ExistingDirectory);
  cmd->add_option("--map", o->map, "prior map folder (pitseg map build); without it every frame falls back")
      ->check(CLI::ExistingDirectory);
  cmd->add_option("--out", o->out, "label folder to write (NNNNNN.label, frames.csv, NNNNNN.roi.csv)")->required();
  cmd->add_option("--rig", o->rig, "rig.yaml (default: the recording's)")->check(CLI::ExistingFile);
  cmd->add_option("--poses", o->poses, "pose CSV instead of the nav capture")->check(CLI::ExistingFile);
  cmd->add_option("--config", o->config,
                  "pitsegd YAML (config/pitsegd.yaml): label with its core.segmenter settings, as the daemon would")
      ->check(CLI::ExistingFile);
  CLI::Option* k_opt = cmd->add_option("--k", o->k, "background threshold in sigma (default: the core's, or --config's)")
                           ->capture_default_str();
  cmd->add_option("--report-csv", o->report_csv,
                  "write the core's report, a row per frame: fallback, registration (correction, fit), ROI, "
                  "label counts, stage times");
  cmd->add_flag("--no-roi", o->no_roi, "ablation: no ROI from map boundaries");
  cmd->add_flag("--no-registration", o->no_registration, "ablation: no registration");
  cmd->add_flag("--no-stage2", o->no_stage2, "registration stage 1 only");
  cmd->add_flag("--no-warm-start", o->no_warm_start,
                "registration from the nav only, once: never also from the last good correction or again from its result");
  cmd->add_flag("--no-deskew", o->no_deskew, "one pose per frame");
  cmd->add_flag("--no-fallback", o->no_fallback, "leave unmappable points unclassified (3)");
  cmd->add_flag("--frozen", o->frozen, "never update the map's Gaussians online");
  cmd->add_flag("--fallback-only", o->fallback_only, "ignore the map: the map-free segmenter alone");
  cmd->add_flag("--quiet", o->quiet, "no progress bar");
  cmd->callback([o, k_opt]() {
    o->k_given = k_opt->count() > 0;
    run(*o);
  });
}

}  // namespace pitseg::tools
