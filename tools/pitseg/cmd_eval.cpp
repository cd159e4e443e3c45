// pitseg eval: score predicted labels against ground truth (label folders, or labelled
// SemanticKITTI / RELLIS-3D scans).
#include <CLI/CLI.hpp>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <memory>
#include <optional>
#include <stdexcept>
#include <string>

#include "common/evaluate.hpp"
#include "pitseg/config/rig_yaml.hpp"
#include "pitseg/commands.hpp"

namespace pitseg::tools {
namespace {

namespace fs = std::filesystem;

struct EvalOptions {
  std::string pred;
  std::string truth;
  std::string lidar;
  std::string recording;
  std::string rig;
  std::string match = "number";
  double tolerance_ms = 5.0;
  std::uint16_t msop_port = 6699;
  std::uint16_t difop_port = 7788;
  std::string kitti;
  std::string kitti_labels;
  std::string protocol = "patchwork";
  std::string csv;
  std::string json;
  std::string frames_csv;
  std::string errors_csv;
  std::size_t worst = 5;
  std::optional<double> min_rtp;
  std::optional<double> max_rfp;
  std::string gate_scope;
};

void check_fraction(const std::optional<double>& v, const char* name) {
  if (v && !(*v >= 0.0 && *v <= 1.0)) {
    throw std::invalid_argument(std::string(name) + " takes a fraction 0..1 (e.g. 0.995)");
  }
}

int run_eval(const EvalOptions& o) {
  check_fraction(o.min_rtp, "--min-rtp");
  check_fraction(o.max_rfp, "--max-rfp");
  if (o.pred.empty()) throw std::invalid_argument("--pred is required");

  EvalReport report;
  if (!o.kitti.empty()) {
    if (!o.truth.empty() || !o.recording.empty() || !o.lidar.empty()) {
      throw std::invalid_argument("--kitti does not mix with --truth, --recording or --lidar");
    }
    if (!o.errors_csv.empty()) {
      throw std::invalid_argument("--errors-csv is for label folders (--truth or --recording), not --kitti");
    }
    if (o.kitti_labels.empty()) throw std::invalid_argument("--kitti needs --kitti-labels");
    const auto protocol = parse_kitti_protocol(o.protocol);
    if (!protocol)
      throw std::invalid_argument("--protocol must be patchwork, patchwork++ or rellis");
    KittiEvalOptions ko;
    if (fs::is_directory(o.kitti)) {
      ko = kitti_folder_triples(o.kitti, o.kitti_labels, o.pred);
    } else {
      ko.scans = {o.kitti};
      ko.labels = {o.kitti_labels};
      ko.preds = {o.pred};
    }
    ko.protocol = *protocol;
    report = evaluate_kitti(ko);
  } else {
    FolderEvalOptions fo;
    fo.pred = o.pred;
    if (!o.recording.empty()) {
      const fs::path rec(o.recording);
      fo.truth = o.truth.empty() ? rec / "truth" : fs::path(o.truth);
      if (!o.lidar.empty()) {
        fo.lidar = fs::path(o.lidar);
      } else if (fs::exists(rec / "lidar.pcap")) {
        fo.lidar = rec / "lidar.pcap";
      }
    } else {
      if (o.truth.empty())
        throw std::invalid_argument("give --truth DIR, --recording DIR or --kitti");
      fo.truth = o.truth;
      if (!o.lidar.empty()) fo.lidar = fs::path(o.lidar);
    }
    if (o.match == "number") {
      fo.match.by = MatchBy::kNumber;
    } else if (o.match == "time") {
      fo.match.by = MatchBy::kTime;
    } else {
      throw std::invalid_argument("--match must be number or time");
    }
    if (!(o.tolerance_ms >= 0.0)) throw std::invalid_argument("--tolerance-ms must be >= 0");
    fo.match.tolerance_us = std::llround(o.tolerance_ms * 1000.0);
    fo.msop_port = o.msop_port;
    fo.difop_port = o.difop_port;
    fo.errors_csv = o.errors_csv;
    // The obstacles' heights along the vehicle's up: the rig's mount (a pitched lidar sees a
    // level truck's box as taller than it is).
    std::string rig = o.rig;
    if (rig.empty() && !o.recording.empty() && fs::exists(fs::path(o.recording) / "rig.yaml")) {
      rig = (fs::path(o.recording) / "rig.yaml").string();
    }
    if (!rig.empty()) {
      const Eigen::Matrix3d r = config::load_rig(rig).vehicle_from_lidar.linear();
      fo.obstacles.up = {static_cast<float>(r(2, 0)), static_cast<float>(r(2, 1)), static_cast<float>(r(2, 2))};
    }
    report = evaluate_folders(fo);
    if (report.obstacles.scored && rig.empty()) {
      std::printf("note: no rig (--rig, or rig.yaml in --recording): obstacle heights along the lidar's +z\n");
    }
  }

  print_report(stdout, report, PrintOptions{o.worst});
  if (!o.csv.empty()) write_report_csv(o.csv, report);
  if (!o.json.empty()) write_report_json(o.json, report);
  if (!o.frames_csv.empty()) write_frame_metrics_csv(o.frames_csv, report);
  for (const auto& [path, what] : {std::pair{o.csv, "tables"}, std::pair{o.json, "report"},
                                   std::pair{o.frames_csv, "per-frame metrics"}}) {
    if (!path.empty()) std::printf("\nwrote %s to %s", what, path.c_str());
  }
  if (!o.csv.empty() || !o.json.empty() || !o.frames_csv.empty()) std::printf("\n");
  std::fflush(stdout);

  if (o.min_rtp || o.max_rfp) {
    Gates g;
    g.min_r_tp = o.min_rtp;
    g.max_r_fp = o.max_rfp;
    const std::string scope =
        o.gate_scope.empty() ? (report.has_roi_scope ? "A" : "B") : o.gate_scope;
    if (scope == "A" || scope == "a") {
      if (!report.has_roi_scope)
        throw std::invalid_argument("--gate-scope A: this data has no ROI");
      g.scope = core::Scope::kRoi;
    } else if (scope == "B" || scope == "b") {
      g.scope = core::Scope::kAll;
    } else {
      throw std::invalid_argument("--gate-scope must be A or B");
    }
    const std::string failed = check_gates(report, g);
    if (!failed.empty()) {
      std::fprintf(stderr, "%s", failed.c_str());
      return 2;
    }
    std::printf("gates passed (scope %s)\n", scope.c_str());
  }
  return 0;
}

}  // namespace

void add_eval_command(CLI::App& app) {
  auto o = std::make_shared<EvalOptions>();
  CLI::App* cmd = app.add_subcommand(
      "eval",
      "Score predicted labels against ground truth: R_TP, R_FP, precision, F1, accuracy, "
      "(A) inside the true road and (B) over all valid points, per class, per range band, per "
      "frame; with the pcap, per obstacle (most of each 0.3 m+ obstacle's points non-ground?).\n"
      "  pitseg eval --pred LABELS --truth TRUTH [--lidar lidar.pcap]\n"
      "  pitseg eval --pred LABELS --recording RUN        (truth RUN/truth, ranges "
      "RUN/lidar.pcap)\n"
      "  pitseg eval --kitti SCAN.bin|DIR --kitti-labels SCAN.label|DIR --pred PRED.label|DIR\n"
      "Exit status: 0 done (whatever the scores), 1 error, 2 a --min-rtp/--max-rfp gate failed.");
  cmd->add_option("--pred", o->pred,
                  "predicted label folder (KITTI form: a .label file or folder)");
  cmd->add_option("--truth", o->truth, "ground-truth label folder");
  cmd->add_option("--recording", o->recording,
                  "recording folder: --truth defaults to RUN/truth, --lidar to RUN/lidar.pcap");
  cmd->add_option("--lidar", o->lidar,
                  "the recording's pcap: per-point ranges for the band tables, points for the "
                  "obstacle table")
      ->check(CLI::ExistingFile);
  cmd->add_option("--rig", o->rig,
                  "rig.yaml: the lidar's mount, for the obstacles' heights (default: RUN/rig.yaml)")
      ->check(CLI::ExistingFile);
  cmd->add_option("--match", o->match, "pair frames by number or by first-packet time")
      ->capture_default_str();
  cmd->add_option("--tolerance-ms", o->tolerance_ms, "--match time: largest stamp difference")
      ->capture_default_str();
  cmd->add_option("--msop-port", o->msop_port, "MSOP port in --lidar")->capture_default_str();
  cmd->add_option("--difop-port", o->difop_port, "DIFOP port in --lidar")->capture_default_str();
  cmd->add_option("--kitti", o->kitti, "SemanticKITTI / RELLIS-3D scan .bin (or a folder of them)")
      ->check(CLI::ExistingPath);
  cmd->add_option("--kitti-labels", o->kitti_labels, "the scan's dataset .label (or a folder)")
      ->check(CLI::ExistingPath);
  cmd->add_option("--protocol", o->protocol,
                  "KITTI form: patchwork | patchwork++ | rellis (ground/non-ground/ignore rules)")
      ->capture_default_str();
  cmd->add_option("--csv", o->csv, "write the pooled, per-class and per-band tables as CSV");
  cmd->add_option("--json", o->json, "write the whole report as JSON");
  cmd->add_option("--frames-csv", o->frames_csv, "write one row of metrics per frame");
  cmd->add_option("--errors-csv", o->errors_csv,
                  "write one row per wrongly labelled point (frame, index, sensor-frame x y z with the pcap, "
                  "range, truth class, semantic, inside the true road, predicted label byte)");
  cmd->add_option("--worst", o->worst, "worst frames listed")->capture_default_str();
  cmd->add_option("--min-rtp", o->min_rtp, "gate: exit 2 when pooled R_TP is below (0..1)");
  cmd->add_option("--max-rfp", o->max_rfp, "gate: exit 2 when pooled R_FP is above (0..1)");
  cmd->add_option("--gate-scope", o->gate_scope,
                  "scope the gates read: A (default) or B (KITTI: B)");
  cmd->callback([o]() {
    const int rc = run_eval(*o);
    if (rc != 0) throw CLI::RuntimeError(rc);
  });
}

}  // namespace pitseg::tools
