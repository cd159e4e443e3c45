#pragma once
/// @file
/// `pitseg eval`: scores predicted label folders (or labelled SemanticKITTI / RELLIS-3D scans)
/// against ground truth with core::SegmentationMetrics, and writes the reports.

#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "common/kitti.hpp"
#include "common/label_io.hpp"
#include "common/obstacles.hpp"
#include "pitseg/core/metrics.hpp"

namespace pitseg::tools {

/// How truth frames find their predictions.
enum class MatchBy : std::uint8_t {
  kNumber,  ///< same frame number (NNNNNN)
  kTime,    ///< nearest first-packet time (frames.csv stamp_utc_us) within a tolerance
};

struct MatchOptions {
  MatchBy by = MatchBy::kNumber;
  std::int64_t tolerance_us = 5'000;  ///< kTime: largest |stamp difference| accepted
};

/// A truth frame and its prediction.
struct FramePair {
  std::uint64_t truth_frame = 0;
  std::uint64_t pred_frame = 0;
  std::int64_t stamp_utc_us = 0;  ///< the truth frame's stamp
};

/// Result of matching; every list sorted by frame number.
struct FrameMatch {
  std::vector<FramePair> pairs;
  std::vector<std::uint64_t> truth_unmatched;  ///< truth frames with no prediction
  std::vector<std::uint64_t> pred_unmatched;   ///< predictions with no truth frame
};

/// Pairs frames one to one. kTime takes, for each truth frame in time order, the nearest unused
/// prediction within the tolerance (a stamp of 0 never matches by time).
[[nodiscard]] FrameMatch match_frames(const std::vector<FrameRecord>& truth,
                                      const std::vector<FrameRecord>& pred,
                                      const MatchOptions& options);

/// The scores of one frame.
struct FrameResult {
  std::uint64_t truth_frame = 0;
  std::uint64_t pred_frame = 0;
  std::int64_t stamp_utc_us = 0;
  bool has_range = false;
  bool fallback = false;     ///< from the prediction's frames.csv
  std::string registration;  ///< from the prediction's frames.csv
  std::string name;          ///< scan file stem (KITTI form), else ""
  core::Confusion roi;       ///< scope A
  core::Confusion all;       ///< scope B
  core::Coverage coverage;
};

/// Everything a report prints.
struct EvalReport {
  std::string mode;      ///< "label folders" or "labelled scans" (SemanticKITTI / RELLIS-3D)
  std::string protocol;  ///< KITTI form: the protocol's name; else ""
  std::vector<std::string> sources;  ///< "truth  <path>", ... lines for the header
  std::vector<std::string> notes;    ///< things the reader must know (skipped tables, ...)
  bool has_roi_scope = true;         ///< false where the truth has no ROI (KITTI form)
  core::SegmentationMetrics pooled;
  std::vector<FrameResult> frames;       ///< sorted by truth frame
  std::vector<std::string> class_names;  ///< semantic row -> name ("" when unnamed)
  FrameMatch match;                      ///< unmatched lists (pairs are in frames)
  /// Obstacle-level scores; scored only where the frames' points (a pcap) and semantics are known.
  ObstacleTally obstacles;
};

/// Label-folder form.
struct FolderEvalOptions {
  std::filesystem::path pred;                  ///< predicted label folder
  std::filesystem::path truth;                 ///< ground-truth label folder
  std::optional<std::filesystem::path> lidar;  ///< the recording's pcap: ranges per point
  std::uint16_t msop_port = 6699;              ///< for lidar
  std::uint16_t difop_port = 7788;             ///< for lidar
  MatchOptions match;
  /// When not empty: one row per wrongly labelled scored point (frame, index, sensor-frame x y z
  /// when `lidar` is given, the range (from `lidar` or the truth's .range files), truth class and
  /// semantic, inside the true road, the predicted label byte), to see where the errors are.
  std::filesystem::path errors_csv;
  /// The obstacles' grouping and heights (ObstacleOptions::is_obstacle is set from the truth's
  /// semantics.csv). Scored when `lidar` is given and the truth has .sem files.
  ObstacleOptions obstacles;
};

/// Scores every matched frame. Throws std::runtime_error naming the file on any unreadable
/// input or when a frame's point counts disagree (prediction, truth, .sem, .range, pcap).
[[nodiscard]] EvalReport evaluate_folders(const FolderEvalOptions& options);

/// KITTI form: scans[i], labels[i] and preds[i] belong together.
struct KittiEvalOptions {
  std::vector<std::filesystem::path> scans;   ///< .bin
  std::vector<std::filesystem::path> labels;  ///< dataset .label (uint32)
  std::vector<std::filesystem::path> preds;   ///< our label byte per point
  KittiProtocol protocol = KittiProtocol::kPatchwork;
};

/// Scores each scan. Throws std::runtime_error naming the file on errors and count mismatches.
[[nodiscard]] EvalReport evaluate_kitti(const KittiEvalOptions& options);

/// Finds the triples of the KITTI folder form: every NNNNNN.bin in scan_dir with
/// label_dir/NNNNNN.label and pred_dir/NNNNNN.label. Throws naming a missing file.
[[nodiscard]] KittiEvalOptions kitti_folder_triples(const std::filesystem::path& scan_dir,
                                                    const std::filesystem::path& label_dir,
                                                    const std::filesystem::path& pred_dir);

/// Terminal output settings.
struct PrintOptions {
  std::size_t worst = 5;  ///< worst frames listed
};

/// The readable report: pooled A and B, coverage, per class, per range band, worst frames.
void print_report(std::FILE* out, const EvalReport& report, const PrintOptions& options = {});
/// Tidy CSV:
/// scope,table,key,name,points,ground,non_ground,tp,fn,fp,tn,r_tp,r_fp,precision,f1,accuracy.
void write_report_csv(const std::filesystem::path& path, const EvalReport& report);
/// The same tables, coverage and per-frame scores as JSON (NaN as null).
void write_report_json(const std::filesystem::path& path, const EvalReport& report);
/// One row per frame: frame numbers, stamp, A and B counts and ratios, coverage.
void write_frame_metrics_csv(const std::filesystem::path& path, const EvalReport& report);

/// The frame ranking used for "worst frames": balanced accuracy (R_TP + 1 - R_FP) / 2 of scope
/// A (B where the report has no ROI scope or the frame has no A points), R_TP or 1 - R_FP alone
/// when one side is empty; NaN when nothing was scored.
[[nodiscard]] double frame_score(const FrameResult& frame, bool roi_scope);

/// CI gates on the pooled scores of one scope.
struct Gates {
  std::optional<double> min_r_tp;  ///< fail when R_TP is below (fraction 0..1)
  std::optional<double> max_r_fp;  ///< fail when R_FP is above (fraction 0..1)
  core::Scope scope = core::Scope::kRoi;
};

/// "" when every gate holds; else one line per violated gate. A gate on an undefined ratio
/// (nothing scored) fails.
[[nodiscard]] std::string check_gates(const EvalReport& report, const Gates& gates);

}  // namespace pitseg::tools
