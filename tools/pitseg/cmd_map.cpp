// pitseg map build | info | view: the prior map from survey drives.
#include <CLI/CLI.hpp>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <ctime>
#include <filesystem>
#include <memory>
#include <stdexcept>

#include "common/label_io.hpp"
#include "common/nav_loader.hpp"
#include "common/progress.hpp"
#include "common/recording.hpp"
#include "map/map_builder.hpp"
#include "map/map_io.hpp"
#include "map/map_score.hpp"
#include "pitseg/commands.hpp"
#include "pitseg/config/rig_yaml.hpp"
#include "pitseg/drivers/net/pcap_source.hpp"
#include "pitseg/drivers/rsm1/receiver.hpp"

namespace pitseg::tools {
namespace {

namespace fs = std::filesystem;

struct BuildOptions {
  std::vector<std::string> surveys;
  std::string out;
  std::string rig;
  std::vector<std::string> poses;
  map::BuildConfig config;
  bool force = false;
  bool score_truth = false;
};

// Hands every assembled frame to the builder; with a truth folder (--score-truth), with the
// truth labels of the simulator's frame of the same first-packet stamp.
class BuilderSink : public drivers::rsm1::FrameSink {
 public:
  BuilderSink(map::MapBuilder& b, const core::PoseBuffer& p, int pass, const std::string& truth_dir)
      : builder_(b), poses_(p), pass_(pass), truth_dir_(truth_dir) {
    if (truth_dir_.empty()) return;
    for (const FrameRecord& r : read_frames_csv(fs::path(truth_dir_) / kFramesCsv)) {
      truth_frames_.emplace_back(r.stamp_utc_us, r.frame);
    }
    std::sort(truth_frames_.begin(), truth_frames_.end());
  }
  core::Frame* acquire_frame() noexcept override { return &frame_; }
  void frame_ready(core::Frame& f) noexcept override {
    std::span<const std::uint8_t> truth;
    if (!truth_frames_.empty() && f.view().meta != nullptr) {
      const std::int64_t stamp = f.view().meta->stamp_utc_us;
      auto it = std::lower_bound(truth_frames_.begin(), truth_frames_.end(),
                                 std::pair<std::int64_t, std::uint64_t>{stamp - kToleranceUs, 0});
      if (it != truth_frames_.end() && std::llabs(it->first - stamp) <= kToleranceUs) {
        try {
          const fs::path file = frame_file(truth_dir_, it->second, kLabelExt);
          read_labels(file, labels_);
          if (labels_.size() == f.size()) {
            truth = labels_;
          } else if (++truth_errors_ <= 3) {
            std::fprintf(stderr, "warning: %s: %zu labels for a frame of %zu points: not scored\n",
                         file.string().c_str(), labels_.size(), f.size());
          }
        } catch (const std::exception& e) {
          if (++truth_errors_ <= 3) std::fprintf(stderr, "warning: %s\n", e.what());
        }
      } else if (++truth_missing_ <= 3) {
        std::fprintf(stderr, "warning: no truth frame within 5 ms of the frame at %lld us: not scored\n",
                     static_cast<long long>(stamp));
      }
    }
    (void)builder_.add_frame(f.view(), poses_, pass_, truth);
  }

 private:
  static constexpr std::int64_t kToleranceUs = 5'000;
  map::MapBuilder& builder_;
  const core::PoseBuffer& poses_;
  int pass_;
  std::string truth_dir_;
  std::vector<std::pair<std::int64_t, std::uint64_t>> truth_frames_;  // (stamp, frame), sorted
  std::vector<std::uint8_t> labels_;
  std::uint64_t truth_errors_ = 0, truth_missing_ = 0;
  core::Frame frame_;
};

std::vector<core::PoseSample> survey_poses(const Recording& rec, const std::string& override_csv,
                                           const core::Rig& rig) {
  if (!override_csv.empty()) return load_pose_csv(override_csv);
  const std::string nav = !rec.nav_serial.empty() ? rec.nav_serial : rec.nav_can;
  if (nav.empty()) {
    throw std::runtime_error(rec.dir + ": no navigation (nav.gpchc, nav.candump.log) and no --poses");
  }
  NavLoadResult r = load_nav_poses(nav, rig);
  if (r.usable == 0) throw std::runtime_error(nav + ": no usable navigation sample (no fix?)");
  std::printf("survey %s: %zu nav samples, %zu usable\n", rec.dir.c_str(), r.samples, r.usable);
  return std::move(r.poses);
}

int run_build(const BuildOptions& o) {
  if (fs::exists(fs::path(o.out) / "map.yaml") && !o.force) {
    throw std::runtime_error(o.out + " already holds a map (use --force to replace it)");
  }
  if (!o.poses.empty() && o.poses.size() != o.surveys.size()) {
    throw std::invalid_argument("give one --poses per --survey");
  }
  const auto t0 = std::chrono::steady_clock::now();
  std::vector<Recording> recs;
  for (const auto& s : o.surveys) recs.push_back(open_recording(s));
  if (o.score_truth) {
    for (const auto& r : recs) {
      if (r.truth.empty()) throw std::runtime_error(r.dir + ": --score-truth needs a truth/ folder (a simulated survey)");
    }
  }
  const std::string rig_path = !o.rig.empty() ? o.rig : recs.front().rig;
  if (rig_path.empty()) throw std::runtime_error("no rig: pass --rig or put rig.yaml in the survey folder");
  const core::Rig rig = config::load_rig(rig_path);
  map::MapBuilder builder(o.config, rig);
  std::uintmax_t total = 0;
  for (const auto& r : recs) total += fs::file_size(r.lidar);
  ProgressBar bar("map build", total);
  std::uintmax_t done = 0;
  for (std::size_t k = 0; k < recs.size(); ++k) {
    const auto samples = survey_poses(recs[k], o.poses.empty() ? "" : o.poses[k], rig);
    if (samples.empty()) throw std::runtime_error(recs[k].dir + ": no pose samples");
    const core::PoseBuffer poses = make_pose_buffer(samples);
    BuilderSink sink(builder, poses, static_cast<int>(k), o.score_truth ? recs[k].truth : std::string{});
    drivers::rsm1::Receiver receiver(drivers::rsm1::ReceiverConfig{}, sink);
    drivers::net::PcapSource source({recs[k].lidar, {6699, 7788}, 0.0});
    drivers::net::Datagram d;
    std::uint64_t n = 0;
    while (source.next(d, std::chrono::milliseconds(0)) == drivers::net::ReadStatus::kOk) {
      receiver.on_datagram(d);
      if (++n % 2000 == 0) bar.update(done + source.stats().bytes);
    }
    receiver.flush();
    done += fs::file_size(recs[k].lidar);
    if (!source.error().empty()) std::fprintf(stderr, "warning: %s\n", source.error().c_str());
  }
  bar.update(total);
  bar.finish();
  const auto t1 = std::chrono::steady_clock::now();
  builder.finish();
  const auto t2 = std::chrono::steady_clock::now();

  config::MapFolderInfo info;
  info.meta.origin = rig.origin;
  info.meta.cell_size = o.config.cell;
  info.meta.tile_cells = o.config.tile_cells;
  for (const auto& r : recs) info.inputs.push_back(fs::absolute(r.dir).lexically_normal().string());
  const auto& st = builder.stats();
  const std::time_t now = std::time(nullptr);
  char date[32];
  std::strftime(date, sizeof date, "%Y-%m-%dT%H:%M:%SZ", std::gmtime(&now));
  info.build = {{"tool", "pitseg 0.1.0"},
                {"date", date},
                {"frames", std::to_string(st.frames)},
                {"voxel_m", std::to_string(o.config.voxel)},
                {"voxels", std::to_string(st.voxels)},
                {"voxels_transient", std::to_string(st.voxels_transient)},
                {"boundary_points", std::to_string(st.boundary_points)}};
  map::write_map(o.out, builder, info);
  const auto t3 = std::chrono::steady_clock::now();
  auto secs = [](auto a, auto b) { return std::chrono::duration<double>(b - a).count(); };
  std::printf("map %s\n", o.out.c_str());
  std::printf("  frames %llu (%.1f frames/s accumulate), points %llu used of %llu\n",
              static_cast<unsigned long long>(st.frames), static_cast<double>(st.frames) / std::max(1e-9, secs(t0, t1)),
              static_cast<unsigned long long>(st.points_used), static_cast<unsigned long long>(st.points_in));
  std::printf("  voxels %llu (%llu transient removed)\n", static_cast<unsigned long long>(st.voxels),
              static_cast<unsigned long long>(st.voxels_transient));
  std::printf("  cells ground %llu, non-ground %llu, mixed %llu, interpolated %llu, boundary %llu; ledges %llu, "
              "refilled %llu, far scraps %llu, crest rows %llu joined + %llu flat by their floor side, toe rows %llu + %llu with a ground layer; "
              "undecided (left unknown) %llu\n",
              static_cast<unsigned long long>(st.cells_ground), static_cast<unsigned long long>(st.cells_nonground),
              static_cast<unsigned long long>(st.cells_mixed), static_cast<unsigned long long>(st.cells_interpolated),
              static_cast<unsigned long long>(st.cells_boundary), static_cast<unsigned long long>(st.ledges),
              static_cast<unsigned long long>(st.cells_refilled), static_cast<unsigned long long>(st.cells_scraps),
              static_cast<unsigned long long>(st.cells_crest), static_cast<unsigned long long>(st.cells_floor_side),
              static_cast<unsigned long long>(st.cells_toe), static_cast<unsigned long long>(st.cells_toe_layer),
              static_cast<unsigned long long>(st.cells_undecided));
  std::printf("  tiles %llu; times: accumulate %.1f s, label %.1f s, write %.1f s\n",
              static_cast<unsigned long long>(st.tiles), secs(t0, t1), secs(t1, t2), secs(t2, t3));
  if (o.score_truth) {
    const map::TruthScore& ts = builder.truth_score();
    using ull = unsigned long long;
    auto pct = [](std::uint64_t a, std::uint64_t b) {
      return b == 0 ? 0.0 : 100.0 * static_cast<double>(a) / static_cast<double>(b);
    };
    std::printf("  against the survey points' truth (truth for %llu of %llu frames): map points right %.3f %% "
                "(%llu of %llu); cells right %.3f %% (%llu of %llu; truth ground as non-ground %llu, "
                "non-ground as ground %llu; undecided %llu, in the ignore band %llu)\n",
                ull{ts.frames_with_truth}, ull{st.frames}, pct(ts.points_right, ts.points_scored),
                ull{ts.points_right}, ull{ts.points_scored}, pct(ts.cells_right, ts.cells_scored),
                ull{ts.cells_right}, ull{ts.cells_scored}, ull{ts.ground_as_nonground},
                ull{ts.nonground_as_ground}, ull{ts.cells_undecided}, ull{ts.cells_ignored});
  }
  if (st.frames_without_pose > 0) {
    std::printf("  warning: %llu frames had no pose and were skipped\n",
                static_cast<unsigned long long>(st.frames_without_pose));
  }
  return 0;
}

int run_info(const std::string& folder) {
  const config::MapFolderInfo info = config::load_map_info(folder);
  const map::MapSummary s = map::summarise_map(folder, info);
  std::printf("map %s (format %d)\n", folder.c_str(), info.meta.format_version);
  std::printf("  origin %.8f, %.8f, %.2f m\n", info.meta.origin.latitude_deg, info.meta.origin.longitude_deg,
              info.meta.origin.height_m);
  std::printf("  cell %.2f m, tile %u cells (%.0f m), %zu tiles listed, %zu readable\n", double{info.meta.cell_size},
              info.meta.tile_cells, info.meta.tile_size(), info.meta.tiles.size(), s.tiles);
  std::printf("  extent E %.1f .. %.1f, N %.1f .. %.1f, height %.1f .. %.1f m\n", s.min_x, s.max_x, s.min_y,
              s.max_y, s.min_z, s.max_z);
  std::printf("  cells %zu known: ground %zu, non-ground %zu, mixed %zu; interpolated %zu, boundary %zu "
              "(%zu boundary points)\n",
              s.cells_known, s.cells_ground, s.cells_nonground, s.cells_mixed, s.cells_interpolated,
              s.cells_boundary, s.boundary_points);
  std::printf("  cells undecided %zu (seen in too few points for a class, left unknown: judged as off the map)\n",
              s.cells_undecided);
  for (const auto& in : info.inputs) std::printf("  input %s\n", in.c_str());
  for (const auto& [k, v] : info.build) std::printf("  %s: %s\n", k.c_str(), v.c_str());
  for (const auto& e : s.errors) std::printf("  ERROR %s\n", e.c_str());
  return s.errors.empty() ? 0 : 1;
}

}  // namespace

void add_map_command(CLI::App& app) {
  CLI::App* cmd = app.add_subcommand("map", "Build, inspect and render the prior map");
  cmd->require_subcommand(1);

  auto b = std::make_shared<BuildOptions>();
  CLI::App* build = cmd->add_subcommand("build", "Build a map folder from survey recordings");
  build->add_option("--survey", b->surveys, "survey recording folder (lidar.pcap + nav, repeatable)")
      ->required()
      ->check(CLI::ExistingDirectory);
  build->add_option("--out", b->out, "map folder to write")->required();
  build->add_option("--rig", b->rig, "rig.yaml (default: the first survey's)")->check(CLI::ExistingFile);
  build->add_option("--poses", b->poses, "pose CSV per survey instead of its nav capture")->check(CLI::ExistingFile);
  build->add_option("--cell", b->config.cell, "raster cell, m")->capture_default_str();
  build->add_option("--tile-cells", b->config.tile_cells, "cells per tile side (power of two)")->capture_default_str();
  build->add_option("--voxel", b->config.voxel, "accumulation voxel, m")->capture_default_str();
  build->add_option("--max-range", b->config.max_range, "ignore points farther than this, m")->capture_default_str();
  build->add_option("--max-slope", b->config.max_ground_slope_deg, "steepest ground, degrees")->capture_default_str();
  build->add_flag("--force", b->force, "replace an existing map");
  build->add_flag("--score-truth", b->score_truth,
                  "simulated surveys: score the labels against the truth of the survey points in each map point "
                  "and cell (what the survey saw; `map score` judges each cell by the surface at its centre)");
  build->callback([b]() {
    if ((b->config.tile_cells & (b->config.tile_cells - 1)) != 0) {
      throw CLI::ValidationError("--tile-cells", "must be a power of two");
    }
    run_build(*b);
  });

  auto folder = std::make_shared<std::string>();
  CLI::App* info = cmd->add_subcommand("info", "Summarise a map folder");
  info->add_option("map", *folder, "map folder")->required()->check(CLI::ExistingDirectory);
  info->callback([folder]() {
    if (run_info(*folder) != 0) throw CLI::RuntimeError(1);
  });

  auto sm = std::make_shared<std::string>();
  auto st = std::make_shared<std::string>();
  auto spng = std::make_shared<std::string>();
  CLI::App* score = cmd->add_subcommand("score", "Score a map against a simulated survey's truth");
  score->add_option("map", *sm, "map folder")->required()->check(CLI::ExistingDirectory);
  score->add_option("--truth", *st, "the survey's truth/ folder (topdown.raster, road_boundary.csv)")
      ->required()
      ->check(CLI::ExistingDirectory);
  score->add_option("--png", *spng, "write a picture of the cell errors");
  auto scsv = std::make_shared<std::string>();
  score->add_option("--cells-csv", *scsv,
                    "write one row per scored cell (truth class, semantic, height, slope, distance to the true "
                    "road edge; map class, flags, counts, heights)");
  score->callback([sm, st, spng, scsv]() {
    const auto info_ = config::load_map_info(*sm);
    const map::MapScore s = map::score_map(*sm, info_, *st, 3.0, *spng, *scsv);
    std::printf("map %s against %s\n", sm->c_str(), st->c_str());
    std::printf("  cells right %.3f %% (%zu of %zu scored; truth ground as non-ground %zu, non-ground as ground %zu;"
                " %zu in the ignore band or unseen)\n",
                100.0 * s.accuracy(), s.cells_right, s.cells_scored, s.ground_as_nonground, s.nonground_as_ground,
                s.cells_ignored);
    std::printf("  undecided %zu (seen in too few level points, left unknown: truth ground %zu, non-ground %zu);"
                " counted as wrong, cells right %.3f %%\n",
                s.undecided_ground + s.undecided_nonground, s.undecided_ground, s.undecided_nonground,
                100.0 * s.accuracy_with_undecided());
    std::printf("  boundary error median %.3f m, p95 %.3f m over %zu points near a true road edge (%zu others:"
                " walls, drops); true edge covered %.1f %%\n",
                s.boundary_median, s.boundary_p95, s.boundary_points, s.boundary_far, 100.0 * s.edge_covered);
    std::printf("  from the true edge (where the survey saw it) to the nearest boundary point: median %.3f m, p95 %.3f m\n",
                s.edge_median, s.edge_p95);
  });

  auto vf = std::make_shared<std::string>();
  auto png = std::make_shared<std::string>();
  auto ppc = std::make_shared<int>(2);
  CLI::App* view = cmd->add_subcommand("view", "Render a map top-down as a PNG");
  view->add_option("map", *vf, "map folder")->required()->check(CLI::ExistingDirectory);
  view->add_option("--out", *png, "PNG to write")->required();
  view->add_option("--pixels-per-cell", *ppc, "zoom")->capture_default_str()->check(CLI::Range(1, 16));
  view->callback([vf, png, ppc]() {
    const auto info_ = config::load_map_info(*vf);
    map::render_map_png(*vf, info_, *png, *ppc);
    std::printf("wrote %s\n", png->c_str());
  });
}

}  // namespace pitseg::tools
