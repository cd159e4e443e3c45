#include "common/evaluate.hpp"

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstring>
#include <ctime>
#include <fstream>
#include <limits>
#include <stdexcept>
#include <string_view>

#include "common/lidar_replay.hpp"

namespace pitseg::tools {

namespace fs = std::filesystem;
using core::Confusion;
using core::Scope;

// ---------------------------------------------------------------- matching

FrameMatch match_frames(const std::vector<FrameRecord>& truth, const std::vector<FrameRecord>& pred,
                        const MatchOptions& options) {
  FrameMatch m;
  if (options.by == MatchBy::kNumber) {
    std::size_t i = 0;
    std::size_t j = 0;
    while (i < truth.size() || j < pred.size()) {
      if (j == pred.size() || (i < truth.size() && truth[i].frame < pred[j].frame)) {
        m.truth_unmatched.push_back(truth[i++].frame);
      } else if (i == truth.size() || pred[j].frame < truth[i].frame) {
        m.pred_unmatched.push_back(pred[j++].frame);
      } else {
        m.pairs.push_back({truth[i].frame, pred[j].frame, truth[i].stamp_utc_us});
        ++i;
        ++j;
      }
    }
    return m;
  }

  // By time: predictions sorted by stamp; each truth frame (in time order) takes the nearest
  // unused one within the tolerance.
  std::vector<std::size_t> by_stamp;
  for (std::size_t j = 0; j < pred.size(); ++j) {
    if (pred[j].stamp_utc_us != 0) by_stamp.push_back(j);
  }
  std::sort(by_stamp.begin(), by_stamp.end(), [&](std::size_t a, std::size_t b) {
    return pred[a].stamp_utc_us < pred[b].stamp_utc_us;
  });
  std::vector<std::size_t> truth_order(truth.size());
  for (std::size_t i = 0; i < truth.size(); ++i) truth_order[i] = i;
  std::sort(truth_order.begin(), truth_order.end(), [&](std::size_t a, std::size_t b) {
    return truth[a].stamp_utc_us < truth[b].stamp_utc_us;
  });
  std::vector<bool> used(pred.size(), false);
  for (const std::size_t i : truth_order) {
    const std::int64_t t = truth[i].stamp_utc_us;
    if (t == 0) {
      m.truth_unmatched.push_back(truth[i].frame);
      continue;
    }
    const auto it =
        std::lower_bound(by_stamp.begin(), by_stamp.end(), t,
                         [&](std::size_t j, std::int64_t v) { return pred[j].stamp_utc_us < v; });
    std::size_t best = pred.size();
    std::int64_t best_d = std::numeric_limits<std::int64_t>::max();
    auto consider = [&](std::vector<std::size_t>::const_iterator c) {
      const std::size_t j = *c;
      const std::int64_t d = std::abs(pred[j].stamp_utc_us - t);
      if (!used[j] && d <= options.tolerance_us && d < best_d) {
        best = j;
        best_d = d;
      }
    };
    // Walk outwards while stamps stay within the tolerance (skips used neighbours).
    for (auto c = it; c != by_stamp.end() && pred[*c].stamp_utc_us - t <= options.tolerance_us;
         ++c) {
      consider(c);
    }
    for (auto c = it; c != by_stamp.begin();) {
      --c;
      if (t - pred[*c].stamp_utc_us > options.tolerance_us) break;
      consider(c);
    }
    if (best == pred.size()) {
      m.truth_unmatched.push_back(truth[i].frame);
    } else {
      used[best] = true;
      m.pairs.push_back({truth[i].frame, pred[best].frame, t});
    }
  }
  for (std::size_t j = 0; j < pred.size(); ++j) {
    if (!used[j]) m.pred_unmatched.push_back(pred[j].frame);
  }
  std::sort(m.pairs.begin(), m.pairs.end(),
            [](const FramePair& a, const FramePair& b) { return a.truth_frame < b.truth_frame; });
  std::sort(m.truth_unmatched.begin(), m.truth_unmatched.end());
  std::sort(m.pred_unmatched.begin(), m.pred_unmatched.end());
  return m;
}

// ---------------------------------------------------------------- scoring

namespace {

std::string count_error(const std::string& what_a, std::size_t a, const std::string& what_b,
                        std::size_t b) {
  return what_a + " has " + std::to_string(a) + " points but " + what_b + " has " +
         std::to_string(b);
}

// Scores one frame into its FrameResult and the pooled tables.
class FrameScorer {
 public:
  explicit FrameScorer(EvalReport& report) : report_(report) {}

  void score(FrameResult r, std::span<const std::uint8_t> pred, std::span<const std::uint8_t> truth,
             std::span<const std::uint16_t> sem, std::span<const float> range) {
    frame_.reset();
    // Sizes were checked by the caller with file names; this cannot fail then.
    if (frame_.accumulate(pred, truth, sem, range) != core::AccumulateStatus::kOk) {
      throw std::logic_error("frame arrays of different sizes");
    }
    r.roi = frame_.pooled(Scope::kRoi);
    r.all = frame_.pooled(Scope::kAll);
    r.coverage = frame_.coverage();
    r.has_range = !range.empty();
    report_.pooled.merge(frame_);
    report_.frames.push_back(std::move(r));
  }

 private:
  EvalReport& report_;
  core::SegmentationMetrics frame_;
};

std::string join_frames(const std::vector<std::uint64_t>& frames, std::size_t max) {
  std::string s;
  for (std::size_t k = 0; k < frames.size() && k < max; ++k) {
    if (k != 0) s += ", ";
    s += frame_stem(frames[k]);
  }
  if (frames.size() > max) s += ", ... (" + std::to_string(frames.size() - max) + " more)";
  return s;
}

void add_common_notes(EvalReport& report) {
  const auto& p = report.pooled;
  if (p.frames() == 0) {
    report.notes.emplace_back("no frame was scored");
    return;
  }
  if (p.frames_with_semantic() == 0) {
    report.notes.emplace_back("no semantic ids: per-class tables skipped");
  } else if (p.frames_with_semantic() < p.frames()) {
    report.notes.push_back("semantic ids for " + std::to_string(p.frames_with_semantic()) + " of " +
                           std::to_string(p.frames()) +
                           " frames: per-class tables cover those only");
  }
  if (p.coverage().semantic_overflow != 0) {
    report.notes.push_back(std::to_string(p.coverage().semantic_overflow) +
                           " scored points have a semantic id >= " +
                           std::to_string(core::kMaxSemanticIds) + " and no class row");
  }
  if (p.frames_with_range() != 0 && p.frames_with_range() < p.frames()) {
    report.notes.push_back("ranges for " + std::to_string(p.frames_with_range()) + " of " +
                           std::to_string(p.frames()) +
                           " frames: per-range-band tables cover those only");
  }
}

}  // namespace

EvalReport evaluate_folders(const FolderEvalOptions& o) {
  EvalReport report;
  report.mode = "label folders";
  const LabelFolder truth(o.truth);
  const LabelFolder pred(o.pred);
  if (o.match.by == MatchBy::kTime) {
    for (const LabelFolder* f : {&truth, &pred}) {
      if (!f->has_frames_csv()) {
        throw std::runtime_error((f->dir() / kFramesCsv).string() +
                                 ": cannot open: matching by time needs the frame stamps");
      }
    }
  }
  if (truth.frames().empty()) {
    throw std::runtime_error(o.truth.string() +
                             ": no frames (no frames.csv rows, no .label files)");
  }
  report.match = match_frames(truth.frames(), pred.frames(), o.match);

  const SemanticNames names = truth.semantic_names();
  report.class_names.assign(core::kMaxSemanticIds, "");
  for (const auto& [id, name] : names) {
    if (id < core::kMaxSemanticIds) report.class_names[id] = name;
  }

  const bool by_time = o.match.by == MatchBy::kTime;
  report.sources.push_back("truth       " + o.truth.string() +
                           (truth.has_frames_csv() ? "" : "  (no frames.csv)"));
  report.sources.push_back("prediction  " + o.pred.string() +
                           (pred.has_frames_csv() ? "" : "  (no frames.csv)"));
  char tol[64];
  std::snprintf(tol, sizeof tol, " (tolerance %.3f ms)",
                static_cast<double>(o.match.tolerance_us) / 1000.0);
  report.sources.push_back(std::string("matched by  ") +
                           (by_time ? std::string("first-packet time") + tol : "frame number"));
  if (o.lidar) report.sources.push_back("ranges      " + o.lidar->string());

  FrameScorer scorer(report);
  ObstacleOptions obstacle_options = o.obstacles;
  obstacle_options.is_obstacle = obstacle_classes(report.class_names);
  ObstacleScorer obstacles(obstacle_options);
  std::vector<std::uint8_t> p_labels;
  std::vector<std::uint8_t> t_labels;
  std::vector<std::uint16_t> sem;
  std::vector<float> range;

  std::ofstream errors;
  if (!o.errors_csv.empty()) {
    errors.open(o.errors_csv);
    if (!errors) throw std::runtime_error(o.errors_csv.string() + ": cannot create");
    errors << "truth_frame,index,x,y,z,range,truth_class,semantic,true_road,pred_label,error\n";
  }
  auto score_pair = [&](const FramePair& pair, const std::vector<float>* lidar_range,
                        const std::string& lidar_what, const core::FrameView* points = nullptr) {
    pred.read_labels(pair.pred_frame, p_labels);
    truth.read_labels(pair.truth_frame, t_labels);
    if (p_labels.size() != t_labels.size()) {
      throw std::runtime_error(
          count_error(pred.label_path(pair.pred_frame).string(), p_labels.size(),
                      truth.label_path(pair.truth_frame).string(), t_labels.size()));
    }
    (void)truth.read_semantic_ids(pair.truth_frame, sem);
    if (!sem.empty() && sem.size() != t_labels.size()) {
      throw std::runtime_error(count_error(truth.semantic_path(pair.truth_frame).string(),
                                           sem.size(), truth.label_path(pair.truth_frame).string(),
                                           t_labels.size()));
    }
    const std::vector<float>* r = lidar_range;
    if (r == nullptr && truth.read_ranges(pair.truth_frame, range)) r = &range;
    if (r != nullptr && r->size() != t_labels.size()) {
      const std::string what =
          r == lidar_range ? lidar_what : truth.range_path(pair.truth_frame).string();
      throw std::runtime_error(count_error(
          what, r->size(), truth.label_path(pair.truth_frame).string(), t_labels.size()));
    }
    FrameResult fr;
    fr.truth_frame = pair.truth_frame;
    fr.pred_frame = pair.pred_frame;
    fr.stamp_utc_us = pair.stamp_utc_us;
    if (const FrameRecord* pr = pred.find(pair.pred_frame)) {
      fr.fallback = pr->fallback;
      fr.registration = pr->registration;
    }
    if (errors.is_open()) {
      constexpr float kNaN = std::numeric_limits<float>::quiet_NaN();
      for (std::size_t i = 0; i < t_labels.size(); ++i) {
        const unsigned tc = t_labels[i] & 0x03U, pc = p_labels[i] & 0x03U;
        if (tc != 1 && tc != 2) continue;             // no return or ignored in the truth
        if ((tc == 1) == (pc == 1)) continue;         // right (0 / 3 count as non-ground)
        const bool have = points != nullptr && i < points->size();
        char line[256];
        std::snprintf(line, sizeof line, "%llu,%zu,%.3f,%.3f,%.3f,%.3f,%u,%u,%d,%u,%s\n",
                      static_cast<unsigned long long>(pair.truth_frame), i,
                      static_cast<double>(have ? points->x[i] : kNaN), static_cast<double>(have ? points->y[i] : kNaN),
                      static_cast<double>(have ? points->z[i] : kNaN),
                      static_cast<double>(r != nullptr ? (*r)[i] : kNaN), tc, sem.empty() ? 0U : unsigned{sem[i]},
                      (t_labels[i] & 0x80U) != 0 ? 1 : 0, unsigned{p_labels[i]}, tc == 1 ? "FN" : "FP");
        errors << line;
      }
    }
    if (points != nullptr && !sem.empty() && points->size() == t_labels.size()) {
      obstacles.score(pair.truth_frame, *points, t_labels, p_labels, sem, report.obstacles);
    }
    scorer.score(std::move(fr), p_labels, t_labels, sem,
                 r != nullptr ? std::span<const float>(*r) : std::span<const float>());
  };

  const auto& pairs = report.match.pairs;
  std::vector<bool> done(pairs.size(), false);
  if (o.lidar) {
    // Stream the capture; each pcap frame scores the pair whose truth stamp it carries (or,
    // without stamps, whose truth frame number equals its sequence number).
    std::vector<std::pair<std::int64_t, std::size_t>> by_stamp;
    for (std::size_t k = 0; k < pairs.size(); ++k) {
      if (pairs[k].stamp_utc_us != 0) by_stamp.emplace_back(pairs[k].stamp_utc_us, k);
    }
    std::sort(by_stamp.begin(), by_stamp.end());
    const bool use_stamps = !by_stamp.empty();
    drivers::rsm1::ReceiverConfig rc;
    rc.msop_port = o.msop_port;
    rc.difop_port = o.difop_port;
    std::vector<float> lidar_range;
    std::uint64_t lidar_frames_unused = 0;
    const auto summary = replay_lidar(o.lidar->string(), rc, [&](const core::Frame& f) {
      std::size_t k = pairs.size();
      if (use_stamps) {
        const std::int64_t t = f.meta.stamp_utc_us;
        auto it = std::lower_bound(by_stamp.begin(), by_stamp.end(),
                                   std::make_pair(t - o.match.tolerance_us, std::size_t{0}));
        for (; it != by_stamp.end() && it->first <= t + o.match.tolerance_us; ++it) {
          if (!done[it->second]) {
            k = it->second;
            break;
          }
        }
      } else {
        const auto it =
            std::lower_bound(pairs.begin(), pairs.end(), f.meta.sequence,
                             [](const FramePair& p, std::uint64_t s) { return p.truth_frame < s; });
        if (it != pairs.end() && it->truth_frame == f.meta.sequence) {
          k = static_cast<std::size_t>(it - pairs.begin());
        }
      }
      if (k == pairs.size() || done[k]) {
        ++lidar_frames_unused;
        return true;
      }
      point_ranges(f.view(), lidar_range);
      const core::FrameView view = f.view();
      score_pair(pairs[k], &lidar_range,
                 o.lidar->string() + " frame " + std::to_string(f.meta.sequence), &view);
      done[k] = true;
      return true;
    });
    if (!summary.note.empty()) report.notes.push_back(o.lidar->string() + ": " + summary.note);
    const auto missing = static_cast<std::size_t>(std::count(done.begin(), done.end(), false));
    if (missing != 0) {
      report.notes.push_back(std::to_string(missing) + " matched frames have no frame in " +
                             o.lidar->string() + (use_stamps ? " with their stamp" : "") +
                             ": scored without ranges");
    }
    if (lidar_frames_unused != 0) {
      report.notes.push_back(std::to_string(lidar_frames_unused) + " frames of " +
                             o.lidar->string() + " have no matched truth frame");
    }
  }
  for (std::size_t k = 0; k < pairs.size(); ++k) {
    if (!done[k]) score_pair(pairs[k], nullptr, "");
  }
  if (errors.is_open() && !errors.flush()) throw std::runtime_error(o.errors_csv.string() + ": write failed");
  std::sort(
      report.frames.begin(), report.frames.end(),
      [](const FrameResult& a, const FrameResult& b) { return a.truth_frame < b.truth_frame; });

  if (!report.match.truth_unmatched.empty()) {
    report.notes.push_back(
        std::to_string(report.match.truth_unmatched.size()) +
        " truth frames have no prediction: " + join_frames(report.match.truth_unmatched, 10));
  }
  if (!report.match.pred_unmatched.empty()) {
    report.notes.push_back(
        std::to_string(report.match.pred_unmatched.size()) +
        " predictions have no truth frame: " + join_frames(report.match.pred_unmatched, 10));
  }
  if (report.pooled.frames_with_range() == 0 && report.pooled.frames() != 0) {
    report.notes.emplace_back(
        "no ranges (no --lidar, no NNNNNN.range in the truth folder): per-range-band tables "
        "skipped");
  }
  add_common_notes(report);
  return report;
}

KittiEvalOptions kitti_folder_triples(const fs::path& scan_dir, const fs::path& label_dir,
                                      const fs::path& pred_dir) {
  std::error_code ec;
  for (const fs::path* d : {&scan_dir, &label_dir, &pred_dir}) {
    if (!fs::is_directory(*d, ec)) throw std::runtime_error(d->string() + ": not a directory");
  }
  std::vector<std::string> stems;
  for (const auto& e : fs::directory_iterator(scan_dir, ec)) {
    if (e.path().extension() == ".bin") stems.push_back(e.path().stem().string());
  }
  if (ec) throw std::runtime_error(scan_dir.string() + ": cannot list: " + ec.message());
  if (stems.empty()) throw std::runtime_error(scan_dir.string() + ": no .bin scans");
  std::sort(stems.begin(), stems.end());
  KittiEvalOptions o;
  for (const auto& s : stems) {
    o.scans.push_back(scan_dir / (s + ".bin"));
    o.labels.push_back(label_dir / (s + ".label"));
    o.preds.push_back(pred_dir / (s + ".label"));
    for (const fs::path* p : {&o.labels.back(), &o.preds.back()}) {
      if (!fs::exists(*p, ec)) throw std::runtime_error(p->string() + ": missing (scan " + s + ")");
    }
  }
  return o;
}

EvalReport evaluate_kitti(const KittiEvalOptions& o) {
  if (o.scans.size() != o.labels.size() || o.scans.size() != o.preds.size()) {
    throw std::invalid_argument("kitti evaluation: scans, labels and predictions differ in number");
  }
  EvalReport report;
  report.mode = "labelled scans";
  report.protocol = to_string(o.protocol);
  report.has_roi_scope = false;
  report.sources.push_back(std::string("protocol    ") + to_string(o.protocol) + ": " +
                           describe(o.protocol));
  if (o.scans.size() == 1) {
    report.sources.push_back("scan        " + o.scans[0].string());
    report.sources.push_back("labels      " + o.labels[0].string());
    report.sources.push_back("prediction  " + o.preds[0].string());
  } else if (!o.scans.empty()) {
    report.sources.push_back("scans       " + std::to_string(o.scans.size()) + " in " +
                             o.scans[0].parent_path().string());
    report.sources.push_back("labels      " + o.labels[0].parent_path().string());
    report.sources.push_back("prediction  " + o.preds[0].parent_path().string());
  }
  report.sources.emplace_back("ranges      from the scans (distance from the sensor)");
  report.sources.emplace_back(
      "metrics     the Patchwork papers' recall is R_TP (ground points found), precision and F1 "
      "as tabled");
  report.notes.emplace_back("no ROI in this data: scope A (inside the true road) is not reported");

  FrameScorer scorer(report);
  std::vector<std::uint8_t> pred;
  std::uint64_t unknown = 0;
  for (std::size_t k = 0; k < o.scans.size(); ++k) {
    const KittiScan scan = read_kitti_scan(o.scans[k]);
    const auto labels = read_kitti_labels(o.labels[k]);
    if (labels.size() != scan.size()) {
      throw std::runtime_error(
          count_error(o.labels[k].string(), labels.size(), o.scans[k].string(), scan.size()));
    }
    read_labels(o.preds[k], pred);
    if (pred.size() != scan.size()) {
      throw std::runtime_error(
          count_error(o.preds[k].string(), pred.size(), o.scans[k].string(), scan.size()));
    }
    const KittiTruth t = make_kitti_truth(scan, labels, o.protocol);
    if (report.class_names.empty()) report.class_names = t.class_names;
    unknown += t.unknown_class_points;
    FrameResult fr;
    fr.truth_frame = k;
    fr.pred_frame = k;
    fr.name = o.scans[k].stem().string();
    scorer.score(std::move(fr), pred, t.truth, t.semantic, t.range_m);
  }
  if (unknown != 0) {
    report.notes.push_back(std::to_string(unknown) +
                           " points carry a class id the dataset does not define (row 'other id')");
  }
  add_common_notes(report);
  return report;
}

// ---------------------------------------------------------------- reports

double frame_score(const FrameResult& f, bool roi_scope) {
  const Confusion& c = (roi_scope && f.roi.total() != 0) ? f.roi : f.all;
  const double tp = c.r_tp();
  const double fp = c.r_fp();
  if (!std::isnan(tp) && !std::isnan(fp)) return (tp + 1.0 - fp) / 2.0;
  if (!std::isnan(tp)) return tp;
  if (!std::isnan(fp)) return 1.0 - fp;
  return std::numeric_limits<double>::quiet_NaN();
}

namespace {

std::string pct(double v) {
  if (std::isnan(v)) return "-";
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.2f", 100.0 * v);
  return buf;
}

std::string share(std::uint64_t part, std::uint64_t whole) {
  if (whole == 0) return "-";
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.1f %%",
                100.0 * static_cast<double>(part) / static_cast<double>(whole));
  return buf;
}

std::string utc(std::int64_t us) {
  if (us == 0) return "-";
  const std::time_t s = us / 1'000'000;
  std::tm tm{};
  gmtime_r(&s, &tm);
  char buf[48];
  std::snprintf(buf, sizeof buf, "%02d:%02d:%02d.%03lld", tm.tm_hour, tm.tm_min, tm.tm_sec,
                static_cast<long long>((us % 1'000'000) / 1000));
  return buf;
}

unsigned long long ull(std::uint64_t v) {
  return static_cast<unsigned long long>(v);
}

void print_header_row(std::FILE* out, const char* first, int width) {
  std::fprintf(out, "  %-*s %9s %9s %9s %9s %9s %9s %9s %7s %7s %7s %7s %7s\n", width, first,
               "points", "ground", "non-gnd", "TP", "FN", "FP", "TN", "R_TP%", "R_FP%", "prec%",
               "F1%", "acc%");
}

void print_row(std::FILE* out, const std::string& first, int width, const Confusion& c) {
  std::fprintf(out, "  %-*s %9llu %9llu %9llu %9llu %9llu %9llu %9llu %7s %7s %7s %7s %7s\n", width,
               first.c_str(), ull(c.total()), ull(c.ground()), ull(c.non_ground()), ull(c.tp),
               ull(c.fn), ull(c.fp), ull(c.tn), pct(c.r_tp()).c_str(), pct(c.r_fp()).c_str(),
               pct(c.precision()).c_str(), pct(c.f1()).c_str(), pct(c.accuracy()).c_str());
}

std::vector<Scope> scopes_of(const EvalReport& r) {
  if (r.has_roi_scope) return {Scope::kRoi, Scope::kAll};
  return {Scope::kAll};
}

std::string scope_title(Scope s) {
  return std::string("(") + core::scope_letter(s) + ") " + core::scope_name(s);
}

std::string class_label(const EvalReport& r, std::size_t id) {
  if (id < r.class_names.size() && !r.class_names[id].empty()) {
    return r.mode == "labelled scans" ? r.class_names[id]
                                      : std::to_string(id) + " " + r.class_names[id];
  }
  return std::to_string(id);
}

std::string frame_label(const FrameResult& f) {
  if (!f.name.empty()) return f.name;
  if (f.pred_frame == f.truth_frame) return frame_stem(f.truth_frame);
  return frame_stem(f.truth_frame) + "/" + frame_stem(f.pred_frame);
}

void print_obstacles(std::FILE* out, const EvalReport& r, const PrintOptions& options) {
  const ObstacleTally& t = r.obstacles;
  if (!t.scored) return;
  const ObstacleOptions& oo = t.options;
  std::fprintf(out,
               "\nobstacles: the truth's object points of a frame, one class, in touching %.2f m voxels;\n"
               "  %u returns or more. Judged from %.2f m tall; held: more than half its points not ground\n",
               static_cast<double>(oo.link_m), oo.min_points, static_cast<double>(oo.min_height_m));
  if (std::find(oo.is_obstacle.begin(), oo.is_obstacle.end(), true) == oo.is_obstacle.end()) {
    std::fprintf(out, "  no obstacle classes: semantics.csv names none of truck, shovel, light_vehicle, cone, "
                      "barrier, rock, person\n");
    return;
  }
  std::fprintf(out, "  %-22s %8s %8s %7s %10s %9s %8s %10s\n", "class", "judged", "held", "held%", "points",
               "n-gnd%", "lower", "low held%");
  auto row = [&](const std::string& name, const ObstacleClassTally& c) {
    std::fprintf(out, "  %-22s %8llu %8llu %7s %10llu %9s %8llu %10s\n", name.c_str(), ull(c.judged), ull(c.held),
                 share(c.held, c.judged).c_str(), ull(c.points), share(c.nonground, c.points).c_str(), ull(c.low),
                 share(c.low_held, c.low).c_str());
  };
  for (std::size_t id = 0; id < core::kMaxSemanticIds; ++id) {
    const ObstacleClassTally& c = t.by_class[id];
    if (c.judged + c.low != 0) row(class_label(r, id), c);
  }
  row("all", t.total());
  if (t.total().judged == 0) {
    std::fprintf(out, "  no obstacle judged\n");
    return;
  }
  if (t.misses.empty()) {
    std::fprintf(out, "  every judged obstacle held\n");
    return;
  }
  std::vector<const ObstacleMiss*> worst;
  for (const auto& m : t.misses) worst.push_back(&m);
  std::stable_sort(worst.begin(), worst.end(), [](const ObstacleMiss* a, const ObstacleMiss* b) {
    return a->nonground_share < b->nonground_share;
  });
  const std::size_t n = std::min<std::size_t>(std::max<std::size_t>(options.worst, 1), worst.size());
  std::fprintf(out, "  %zu judged obstacle%s mostly ground; the %zu lowest shares:\n", t.misses.size(),
               t.misses.size() == 1 ? "" : "s", n);
  std::fprintf(out, "    %-8s %-18s %7s %7s %8s %8s  %s\n", "frame", "class", "points", "n-gnd%", "height", "range",
               "at (lidar frame x y z)");
  for (std::size_t k = 0; k < n; ++k) {
    const ObstacleMiss& m = *worst[k];
    std::fprintf(out, "    %-8s %-18s %7u %7s %7.2fm %7.1fm  %.1f %.1f %.1f\n", frame_stem(m.frame).c_str(),
                 class_label(r, m.semantic).c_str(), m.points, pct(static_cast<double>(m.nonground_share)).c_str(),
                 static_cast<double>(m.height_m), static_cast<double>(m.range_m), static_cast<double>(m.x),
                 static_cast<double>(m.y), static_cast<double>(m.z));
  }
}

}  // namespace

void print_report(std::FILE* out, const EvalReport& r, const PrintOptions& options) {
  const auto& p = r.pooled;
  const auto& cov = p.coverage();
  std::fprintf(out, "pitseg eval: %s%s%s, %llu frame%s scored\n", r.mode.c_str(),
               r.protocol.empty() ? "" : ", protocol ", r.protocol.c_str(), ull(p.frames()),
               p.frames() == 1 ? "" : "s");
  for (const auto& s : r.sources) std::fprintf(out, "  %s\n", s.c_str());
  for (const auto& n : r.notes) std::fprintf(out, "  note: %s\n", n.c_str());

  const int w = 22;
  std::fprintf(out, "\npooled\n");
  print_header_row(out, "scope", w);
  for (const Scope s : scopes_of(r)) print_row(out, scope_title(s), w, p.pooled(s));

  std::fprintf(out, "\ncoverage: %llu points, %llu scored (truth ground or non-ground)\n",
               ull(cov.points), ull(cov.scored));
  if (r.has_roi_scope) {
    const std::uint64_t uni = cov.truth_roi + cov.pred_roi - cov.roi_both;
    char iou[32] = "-";
    if (uni != 0) {
      std::snprintf(iou, sizeof iou, "%.3f",
                    static_cast<double>(cov.roi_both) / static_cast<double>(uni));
    }
    std::fprintf(out, "  true road (scope A)      %s of scored points\n",
                 share(cov.truth_roi, cov.scored).c_str());
    std::fprintf(out,
                 "  predicted ROI (0x80)     %s of scored points (IoU with the true road %s)\n",
                 share(cov.pred_roi, cov.scored).c_str(), iou);
  }
  std::fprintf(out, "  labelled by fallback     %s of scored points\n",
               share(cov.pred_fallback, cov.scored).c_str());
  std::fprintf(out,
               "  predicted 0 / 3          %llu / %llu scored points (counted as non-ground)\n",
               ull(cov.pred_invalid), ull(cov.pred_unclassified));
  std::fprintf(out, "  left out                 truth ignore %llu, truth no-return %llu",
               ull(cov.truth_ignore), ull(cov.truth_no_return));
  if (cov.pred_on_no_return != 0) {
    std::fprintf(out, " (the prediction has a class on %llu of them)", ull(cov.pred_on_no_return));
  }
  std::fprintf(out, "\n");

  if (p.frames_with_semantic() != 0) {
    for (const Scope s : scopes_of(r)) {
      std::fprintf(out, "\nper class, %s\n", scope_title(s).c_str());
      print_header_row(out, "class", w);
      for (std::size_t id = 0; id < core::kMaxSemanticIds; ++id) {
        const Confusion& c = p.by_class(s, id);
        if (c.total() != 0) print_row(out, class_label(r, id), w, c);
      }
    }
  }
  if (p.frames_with_range() != 0) {
    for (const Scope s : scopes_of(r)) {
      std::fprintf(out, "\nper range band, %s\n", scope_title(s).c_str());
      print_header_row(out, "range", w);
      for (std::size_t b = 0; b < core::kRangeBands; ++b) {
        print_row(out, core::range_band_name(b), w, p.by_band(s, b));
      }
    }
  }

  print_obstacles(out, r, options);

  if (options.worst != 0 && r.frames.size() > 1) {
    std::vector<const FrameResult*> order;
    for (const auto& f : r.frames) {
      if (!std::isnan(frame_score(f, r.has_roi_scope))) order.push_back(&f);
    }
    std::stable_sort(order.begin(), order.end(), [&](const FrameResult* a, const FrameResult* b) {
      return frame_score(*a, r.has_roi_scope) < frame_score(*b, r.has_roi_scope);
    });
    const std::size_t n = std::min(options.worst, order.size());
    std::fprintf(out, "\nworst %zu frame%s by balanced accuracy (R_TP + 1 - R_FP) / 2, scope %s\n",
                 n, n == 1 ? "" : "s", r.has_roi_scope ? "A (B where A is empty)" : "B");
    std::fprintf(out, "  %-15s %-12s %8s %9s %7s %7s %7s %7s %7s  %s\n", "frame", "time", "bal%",
                 "points", "R_TP%", "R_FP%", "F1%", "B R_TP%", "B R_FP%", "fallback/registration");
    for (std::size_t k = 0; k < n; ++k) {
      const FrameResult& f = *order[k];
      const Confusion& c = (r.has_roi_scope && f.roi.total() != 0) ? f.roi : f.all;
      std::fprintf(
          out, "  %-15s %-12s %8s %9llu %7s %7s %7s %7s %7s  %s%s%s\n", frame_label(f).c_str(),
          utc(f.stamp_utc_us).c_str(), pct(frame_score(f, r.has_roi_scope)).c_str(), ull(c.total()),
          pct(c.r_tp()).c_str(), pct(c.r_fp()).c_str(), pct(c.f1()).c_str(),
          pct(f.all.r_tp()).c_str(), pct(f.all.r_fp()).c_str(), f.fallback ? "fallback " : "",
          f.registration.c_str(), (!f.fallback && f.registration.empty()) ? "-" : "");
    }
  }
}

// ---------------------------------------------------------------- CSV / JSON

namespace {

std::string num(double v) {
  if (std::isnan(v)) return "";
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.6f", v);
  return buf;
}

std::string json_num(double v) {
  if (std::isnan(v)) return "null";
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.6f", v);
  return buf;
}

std::string csv_field(const std::string& s) {
  if (s.find_first_of(",\"\n") == std::string::npos) return s;
  std::string q = "\"";
  for (const char c : s) {
    if (c == '"') q += '"';
    q += c;
  }
  return q + "\"";
}

std::string json_str(const std::string& s) {
  std::string q = "\"";
  for (const char c : s) {
    switch (c) {
      case '"':
        q += "\\\"";
        break;
      case '\\':
        q += "\\\\";
        break;
      case '\n':
        q += "\\n";
        break;
      case '\t':
        q += "\\t";
        break;
      default:
        if (static_cast<unsigned char>(c) < 0x20) {
          char buf[8];
          std::snprintf(buf, sizeof buf, "\\u%04x", c);
          q += buf;
        } else {
          q += c;
        }
    }
  }
  return q + "\"";
}

std::string confusion_csv(const Confusion& c) {
  return std::to_string(c.total()) + "," + std::to_string(c.ground()) + "," +
         std::to_string(c.non_ground()) + "," + std::to_string(c.tp) + "," + std::to_string(c.fn) +
         "," + std::to_string(c.fp) + "," + std::to_string(c.tn) + "," + num(c.r_tp()) + "," +
         num(c.r_fp()) + "," + num(c.precision()) + "," + num(c.f1()) + "," + num(c.accuracy());
}

std::string confusion_json(const Confusion& c) {
  return "{\"points\":" + std::to_string(c.total()) + ",\"ground\":" + std::to_string(c.ground()) +
         ",\"non_ground\":" + std::to_string(c.non_ground()) + ",\"tp\":" + std::to_string(c.tp) +
         ",\"fn\":" + std::to_string(c.fn) + ",\"fp\":" + std::to_string(c.fp) +
         ",\"tn\":" + std::to_string(c.tn) + ",\"r_tp\":" + json_num(c.r_tp()) +
         ",\"r_fp\":" + json_num(c.r_fp()) + ",\"precision\":" + json_num(c.precision()) +
         ",\"f1\":" + json_num(c.f1()) + ",\"accuracy\":" + json_num(c.accuracy()) + "}";
}

void write_text(const fs::path& path, const std::string& text) {
  std::FILE* f = std::fopen(path.c_str(), "w");
  if (f == nullptr) {
    throw std::runtime_error(path.string() + ": cannot create: " + std::strerror(errno));
  }
  const bool ok = std::fwrite(text.data(), 1, text.size(), f) == text.size();
  if (std::fclose(f) != 0 || !ok) throw std::runtime_error(path.string() + ": write failed");
}

std::string class_name_plain(const EvalReport& r, std::size_t id) {
  return id < r.class_names.size() ? r.class_names[id] : "";
}

}  // namespace

void write_report_csv(const fs::path& path, const EvalReport& r) {
  const auto& p = r.pooled;
  std::string t =
      "scope,table,key,name,points,ground,non_ground,tp,fn,fp,tn,r_tp,r_fp,precision,f1,"
      "accuracy\n";
  for (const Scope s : scopes_of(r)) {
    const std::string sc = core::scope_letter(s);
    t += sc + ",pooled,,," + confusion_csv(p.pooled(s)) + "\n";
    if (p.frames_with_semantic() != 0) {
      for (std::size_t id = 0; id < core::kMaxSemanticIds; ++id) {
        const Confusion& c = p.by_class(s, id);
        if (c.total() == 0) continue;
        t += sc + ",class," + std::to_string(id) + "," + csv_field(class_name_plain(r, id)) + "," +
             confusion_csv(c) + "\n";
      }
    }
    if (p.frames_with_range() != 0) {
      for (std::size_t b = 0; b < core::kRangeBands; ++b) {
        t += sc + ",band," + std::to_string(b) + "," + core::range_band_name(b) + "," +
             confusion_csv(p.by_band(s, b)) + "\n";
      }
    }
  }
  write_text(path, t);
}

void write_report_json(const fs::path& path, const EvalReport& r) {
  const auto& p = r.pooled;
  const auto& c = p.coverage();
  std::string j = "{\n";
  j += "  \"mode\": " + json_str(r.mode) + ",\n";
  j += "  \"protocol\": " + (r.protocol.empty() ? std::string("null") : json_str(r.protocol)) +
       ",\n";
  auto list = [&](const char* key, const std::vector<std::string>& v) {
    j += std::string("  \"") + key + "\": [";
    for (std::size_t k = 0; k < v.size(); ++k) j += (k ? ", " : "") + json_str(v[k]);
    j += "],\n";
  };
  list("sources", r.sources);
  list("notes", r.notes);
  auto ulist = [](const std::vector<std::uint64_t>& v) {
    std::string s = "[";
    for (std::size_t k = 0; k < v.size(); ++k) s += (k ? "," : "") + std::to_string(v[k]);
    return s + "]";
  };
  j += "  \"frames_scored\": " + std::to_string(p.frames()) + ",\n";
  j += "  \"unmatched\": {\"truth\": " + ulist(r.match.truth_unmatched) +
       ", \"prediction\": " + ulist(r.match.pred_unmatched) + "},\n";
  j += "  \"coverage\": {\"points\":" + std::to_string(c.points) +
       ",\"scored\":" + std::to_string(c.scored) + ",\"truth_roi\":" + std::to_string(c.truth_roi) +
       ",\"pred_roi\":" + std::to_string(c.pred_roi) +
       ",\"roi_both\":" + std::to_string(c.roi_both) +
       ",\"pred_fallback\":" + std::to_string(c.pred_fallback) +
       ",\"pred_invalid\":" + std::to_string(c.pred_invalid) +
       ",\"pred_unclassified\":" + std::to_string(c.pred_unclassified) +
       ",\"truth_ignore\":" + std::to_string(c.truth_ignore) +
       ",\"truth_no_return\":" + std::to_string(c.truth_no_return) +
       ",\"pred_on_no_return\":" + std::to_string(c.pred_on_no_return) +
       ",\"semantic_overflow\":" + std::to_string(c.semantic_overflow) +
       ",\"range_unknown\":" + std::to_string(c.range_unknown) + "},\n";
  j += "  \"scopes\": {\n";
  const auto scopes = scopes_of(r);
  for (std::size_t k = 0; k < scopes.size(); ++k) {
    const Scope s = scopes[k];
    j += std::string("    \"") + core::scope_letter(s) +
         "\": {\"name\": " + json_str(core::scope_name(s)) +
         ",\n      \"pooled\": " + confusion_json(p.pooled(s));
    j += ",\n      \"classes\": [";
    bool first = true;
    if (p.frames_with_semantic() != 0) {
      for (std::size_t id = 0; id < core::kMaxSemanticIds; ++id) {
        const Confusion& cc = p.by_class(s, id);
        if (cc.total() == 0) continue;
        j += std::string(first ? "\n" : ",\n") + "        {\"id\":" + std::to_string(id) +
             ",\"name\":" + json_str(class_name_plain(r, id)) +
             ",\"metrics\":" + confusion_json(cc) + "}";
        first = false;
      }
    }
    j += "],\n      \"bands\": [";
    if (p.frames_with_range() != 0) {
      for (std::size_t b = 0; b < core::kRangeBands; ++b) {
        j += std::string(b ? ",\n" : "\n") +
             "        {\"band\":" + json_str(core::range_band_name(b)) +
             ",\"from_m\":" + json_num(static_cast<double>(core::kRangeBandStartM[b])) +
             ",\"metrics\":" + confusion_json(p.by_band(s, b)) + "}";
      }
    }
    j += "]}";
    j += k + 1 < scopes.size() ? ",\n" : "\n";
  }
  j += "  },\n";
  if (r.obstacles.scored) {
    const ObstacleOptions& oo = r.obstacles.options;
    j += "  \"obstacles\": {\"link_m\": " + json_num(static_cast<double>(oo.link_m)) +
         ", \"min_points\": " + std::to_string(oo.min_points) +
         ", \"min_height_m\": " + json_num(static_cast<double>(oo.min_height_m)) + ", \"classes\": [";
    bool first = true;
    for (std::size_t id = 0; id < core::kMaxSemanticIds; ++id) {
      const ObstacleClassTally& oc = r.obstacles.by_class[id];
      if (oc.judged + oc.low == 0) continue;
      j += std::string(first ? "\n" : ",\n") + "    {\"id\":" + std::to_string(id) + ",\"name\":" +
           json_str(class_name_plain(r, id)) + ",\"judged\":" + std::to_string(oc.judged) +
           ",\"held\":" + std::to_string(oc.held) + ",\"points\":" + std::to_string(oc.points) +
           ",\"nonground\":" + std::to_string(oc.nonground) + ",\"lower\":" + std::to_string(oc.low) +
           ",\"lower_held\":" + std::to_string(oc.low_held) + "}";
      first = false;
    }
    j += "],\n    \"misses\": [";
    for (std::size_t k = 0; k < r.obstacles.misses.size(); ++k) {
      const ObstacleMiss& m = r.obstacles.misses[k];
      j += std::string(k ? ",\n" : "\n") + "      {\"frame\":" + std::to_string(m.frame) +
           ",\"semantic\":" + std::to_string(m.semantic) + ",\"name\":" + json_str(class_name_plain(r, m.semantic)) +
           ",\"points\":" + std::to_string(m.points) +
           ",\"nonground_share\":" + json_num(static_cast<double>(m.nonground_share)) +
           ",\"height_m\":" + json_num(static_cast<double>(m.height_m)) +
           ",\"range_m\":" + json_num(static_cast<double>(m.range_m)) +
           ",\"x\":" + json_num(static_cast<double>(m.x)) + ",\"y\":" + json_num(static_cast<double>(m.y)) +
           ",\"z\":" + json_num(static_cast<double>(m.z)) + "}";
    }
    j += "]},\n";
  }
  j += "  \"frames\": [";
  for (std::size_t k = 0; k < r.frames.size(); ++k) {
    const FrameResult& f = r.frames[k];
    j += std::string(k ? ",\n" : "\n") + "    {\"truth_frame\":" + std::to_string(f.truth_frame) +
         ",\"pred_frame\":" + std::to_string(f.pred_frame) + ",\"name\":" + json_str(f.name) +
         ",\"stamp_utc_us\":" + std::to_string(f.stamp_utc_us) +
         ",\"fallback\":" + (f.fallback ? "true" : "false") +
         ",\"registration\":" + json_str(f.registration) +
         ",\"score\":" + json_num(frame_score(f, r.has_roi_scope)) +
         (r.has_roi_scope ? ",\"A\":" + confusion_json(f.roi) : std::string()) +
         ",\"B\":" + confusion_json(f.all) + "}";
  }
  j += "\n  ]\n}\n";
  write_text(path, j);
}

void write_frame_metrics_csv(const fs::path& path, const EvalReport& r) {
  std::string t =
      "truth_frame,pred_frame,name,stamp_utc_us,fallback,registration,points,scored,"
      "truth_roi,pred_roi,pred_fallback,score";
  for (const char* s : {"a", "b"}) {
    for (const char* col :
         {"tp", "fn", "fp", "tn", "r_tp", "r_fp", "precision", "f1", "accuracy"}) {
      t += std::string(",") + s + "_" + col;
    }
  }
  t += "\n";
  auto conf = [](const Confusion& c) {
    return std::to_string(c.tp) + "," + std::to_string(c.fn) + "," + std::to_string(c.fp) + "," +
           std::to_string(c.tn) + "," + num(c.r_tp()) + "," + num(c.r_fp()) + "," +
           num(c.precision()) + "," + num(c.f1()) + "," + num(c.accuracy());
  };
  for (const FrameResult& f : r.frames) {
    t += std::to_string(f.truth_frame) + "," + std::to_string(f.pred_frame) + "," +
         csv_field(f.name) + "," + std::to_string(f.stamp_utc_us) + "," + (f.fallback ? "1" : "0") +
         "," + csv_field(f.registration) + "," + std::to_string(f.coverage.points) + "," +
         std::to_string(f.coverage.scored) + "," + std::to_string(f.coverage.truth_roi) + "," +
         std::to_string(f.coverage.pred_roi) + "," + std::to_string(f.coverage.pred_fallback) +
         "," + num(frame_score(f, r.has_roi_scope)) + "," + conf(f.roi) + "," + conf(f.all) + "\n";
  }
  write_text(path, t);
}

std::string check_gates(const EvalReport& r, const Gates& g) {
  const Confusion& c = r.pooled.pooled(g.scope);
  std::string msg;
  const std::string scope = scope_title(g.scope);
  if (g.min_r_tp) {
    const double v = c.r_tp();
    if (std::isnan(v)) {
      msg += "gate failed: --min-rtp: no ground points scored in " + scope + "\n";
    } else if (v < *g.min_r_tp) {
      msg += "gate failed: R_TP " + pct(v) + " % " + scope + " is below --min-rtp " +
             pct(*g.min_r_tp) + " %\n";
    }
  }
  if (g.max_r_fp) {
    const double v = c.r_fp();
    if (std::isnan(v)) {
      msg += "gate failed: --max-rfp: no non-ground points scored in " + scope + "\n";
    } else if (v > *g.max_r_fp) {
      msg += "gate failed: R_FP " + pct(v) + " % " + scope + " is above --max-rfp " +
             pct(*g.max_r_fp) + " %\n";
    }
  }
  return msg;
}

}  // namespace pitseg::tools
