// pitseg eval's engine: label folders, frame matching, scoring hand-made sets whose counts are
// known, ranges from a pcap, SemanticKITTI / RELLIS-3D protocols.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <limits>
#include <sstream>
#include <string>
#include <vector>

#include "common/evaluate.hpp"
#include "common/kitti.hpp"
#include "common/label_io.hpp"
#include "common/lidar_replay.hpp"
#include "support/scene_pcap.hpp"
#include "support/temp_dir.hpp"

namespace pitseg::tools {
namespace {

namespace fs = std::filesystem;
using core::Confusion;
using core::Scope;
using test::TempDir;

constexpr std::uint8_t kX = 0;  // no return
constexpr std::uint8_t kG = 1;
constexpr std::uint8_t kN = 2;
constexpr std::uint8_t kU = 3;
constexpr std::uint8_t kR = 0x80;
constexpr std::uint8_t kF = 0x40;
constexpr float kNaN = std::numeric_limits<float>::quiet_NaN();
constexpr std::int64_t kT0 = 1'700'000'000'000'000;

const std::string kData = PITSEG_TEST_DATA_DIR;

Confusion c(std::uint64_t tp, std::uint64_t fn, std::uint64_t fp, std::uint64_t tn) {
  return Confusion{tp, fn, fp, tn};
}

template <typename Fn>
std::string error_of(Fn&& f) {
  try {
    f();
  } catch (const std::exception& e) {
    return e.what();
  }
  return "";
}

void write_text(const fs::path& p, const std::string& text) {
  std::ofstream(p) << text;
}

std::string read_text(const fs::path& p) {
  std::ifstream in(p);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

// The two hand-counted frames of core_metrics_test (same expectations).
const std::vector<std::uint8_t> kTruth1{kG | kR, kG | kR, kG, kN | kR, kN,      kN, kG | kR,
                                        kU | kR, kX,      kX, kG,      kN | kR, kN};
const std::vector<std::uint8_t> kPred1{kG | kR, kN | kR, kG | kR, kG | kR, kN,           kX, kU,
                                       kG,      kX,      kG,      kG | kF, kN | kR | kF, kG};
const std::vector<std::uint16_t> kSem1{1, 1, 1, 2, 3, 3, 1, 1, 0, 0, 4, 2, 70};
const std::vector<float> kRange1{5.0F, 25.0F, 50.0F, 10.0F, 90.0F, 30.0F, 45.0F,
                                 5.0F, kNaN,  0.0F,  85.0F, 15.0F, -1.0F};
const std::vector<std::uint8_t> kTruth2{kG | kR, kN | kR, kG, kN};
const std::vector<std::uint8_t> kPred2{kG | kR, kG, kN, kN | kR};

FolderEvalOptions opts(const fs::path& pred, const fs::path& truth, std::optional<fs::path> lidar) {
  FolderEvalOptions o;
  o.pred = pred;
  o.truth = truth;
  o.lidar = std::move(lidar);
  return o;
}

// truth/ and pred/ with frames 0 and 1 (frame 1 without .sem and .range).
void write_hand_made(const TempDir& dir, bool with_ranges = true) {
  LabelFolderWriter truth(dir / "truth");
  truth.write_frame({0, kT0, 0, 10, false, ""}, kTruth1);
  truth.write_semantic_ids(0, kSem1);
  if (with_ranges) truth.write_ranges(0, kRange1);
  truth.write_frame({1, kT0 + 100'000, 0, 4, false, ""}, kTruth2);
  truth.write_semantic_names({{1, "road"}, {2, "rock"}, {3, "berm"}, {4, "truck"}});
  truth.close();
  LabelFolderWriter pred(dir / "pred");
  pred.write_frame({0, kT0, 0, 10, false, "ok"}, kPred1);
  pred.write_frame({1, kT0 + 100'000, 0, 4, true, "failed"}, kPred2);
  pred.close();
}

// ------------------------------------------------------------------ label folders

TEST(LabelIo, FolderRoundTrip) {
  TempDir dir("label_io");
  const std::vector<std::uint16_t> sem{1, 300, 65535};
  const std::vector<float> range{1.5F, kNaN, 250.25F};
  const std::vector<Vertex2> roi{{0.0, -5.0}, {50.0, -5.5}, {50.0, 6.25}, {0.0, 5.0}};
  {
    LabelFolderWriter w(dir / "out");
    w.write_frame({3, kT0, 999, 2, true, "ok"}, std::vector<std::uint8_t>{0x81, 0x02, 0x00});
    w.write_frame({1, kT0 - 100'000, 0, 1, false, "failed"}, std::vector<std::uint8_t>{1, 0, 0});
    w.write_semantic_ids(3, sem);
    w.write_ranges(3, range);
    w.write_roi(3, roi);
    w.write_semantic_names({{1, "road"}, {300, "haul truck"}});
    w.close();
    EXPECT_THROW(w.write_frame({4, 0, 0, 0, false, ""}, std::vector<std::uint8_t>{1}),
                 std::runtime_error);
  }
  EXPECT_EQ(read_text(dir / "out/frames.csv"),
            "frame,stamp_utc_us,points,valid_points,fallback,registration\n"
            "3,1700000000000000,3,2,1,ok\n"
            "1,1699999999900000,3,1,0,failed\n");
  const LabelFolder f(dir / "out");
  ASSERT_TRUE(f.has_frames_csv());
  ASSERT_EQ(f.frames().size(), 2U);
  EXPECT_EQ(f.frames()[0].frame, 1U);  // sorted
  EXPECT_EQ(f.frames()[1].frame, 3U);
  EXPECT_EQ(f.frames()[1].points, 3U);  // from the labels, not the record passed in
  EXPECT_TRUE(f.frames()[1].fallback);
  EXPECT_EQ(f.frames()[1].registration, "ok");
  EXPECT_EQ(f.find(2), nullptr);
  std::vector<std::uint8_t> labels;
  f.read_labels(3, labels);
  EXPECT_EQ(labels, (std::vector<std::uint8_t>{0x81, 0x02, 0x00}));
  std::vector<std::uint16_t> sem_back;
  ASSERT_TRUE(f.read_semantic_ids(3, sem_back));
  EXPECT_EQ(sem_back, sem);
  EXPECT_FALSE(f.read_semantic_ids(1, sem_back));
  EXPECT_TRUE(sem_back.empty());
  std::vector<float> range_back;
  ASSERT_TRUE(f.read_ranges(3, range_back));
  ASSERT_EQ(range_back.size(), 3U);
  EXPECT_EQ(range_back[0], 1.5F);
  EXPECT_TRUE(std::isnan(range_back[1]));
  EXPECT_EQ(range_back[2], 250.25F);
  const auto roi_back = f.read_roi(3);
  ASSERT_TRUE(roi_back.has_value());
  ASSERT_EQ(roi_back->size(), 4U);
  EXPECT_DOUBLE_EQ((*roi_back)[2].y, 6.25);
  EXPECT_FALSE(f.read_roi(1).has_value());
  const auto names = f.semantic_names();
  EXPECT_EQ(names.at(300), "haul truck");
  // Bytes on disk are little-endian.
  const std::string sem_bytes = read_text(dir / "out/000003.sem");
  ASSERT_EQ(sem_bytes.size(), 6U);
  EXPECT_EQ(static_cast<unsigned char>(sem_bytes[2]), 0x2C);  // 300 = 0x012C
  EXPECT_EQ(static_cast<unsigned char>(sem_bytes[3]), 0x01);
}

TEST(LabelIo, FramesCsvErrorsNameFileAndLine) {
  TempDir dir("frames_csv");
  const fs::path p = dir / "frames.csv";
  write_text(p, "frame,points\n0,10\n");
  EXPECT_EQ(error_of([&] { (void)read_frames_csv(p); }),
            p.string() + ":1: header has no column 'stamp_utc_us'");
  write_text(p, "frame,stamp_utc_us,points\n0,5,10\n\n1,x,10\n");
  EXPECT_EQ(error_of([&] { (void)read_frames_csv(p); }),
            p.string() + ":4: stamp_utc_us: not an integer");
  write_text(p, "frame,stamp_utc_us,points,fallback\n0,5,10,maybe\n");
  EXPECT_EQ(error_of([&] { (void)read_frames_csv(p); }),
            p.string() + ":2: fallback: expected 0 or 1");
  write_text(p, "frame,stamp_utc_us,points\n0,5,10,7\n");
  EXPECT_EQ(error_of([&] { (void)read_frames_csv(p); }),
            p.string() + ":2: 4 fields, the header has 3");
  write_text(p, "frame,stamp_utc_us,points\n0,5,10\n0,6,10\n");
  EXPECT_EQ(error_of([&] { (void)read_frames_csv(p); }), p.string() + ": frame 0 is listed twice");
  // Columns in another order, optional ones absent, CR LF endings.
  write_text(p, "points,frame,stamp_utc_us\r\n7,2,-5\r\n");
  const auto rows = read_frames_csv(p);
  ASSERT_EQ(rows.size(), 1U);
  EXPECT_EQ(rows[0].frame, 2U);
  EXPECT_EQ(rows[0].points, 7U);
  EXPECT_EQ(rows[0].stamp_utc_us, -5);
  EXPECT_EQ(error_of([&] {
              (void)read_frames_csv(dir / "missing.csv");
            }).rfind((dir / "missing.csv").string() + ": cannot open", 0),
            0U);
}

TEST(LabelIo, FolderWithoutFramesCsvListsLabelFiles) {
  TempDir dir("no_csv");
  write_labels(dir / "000002.label", std::vector<std::uint8_t>(5, 1));
  write_labels(dir / "000000.label", std::vector<std::uint8_t>(3, 2));
  write_labels(dir / "notes.label", std::vector<std::uint8_t>(1, 2));
  write_text(dir / "readme.txt", "x");
  const LabelFolder f(dir.path());
  EXPECT_FALSE(f.has_frames_csv());
  ASSERT_EQ(f.frames().size(), 2U);
  EXPECT_EQ(f.frames()[0].frame, 0U);
  EXPECT_EQ(f.frames()[0].points, 3U);
  EXPECT_EQ(f.frames()[1].frame, 2U);
  EXPECT_EQ(f.frames()[1].points, 5U);
  EXPECT_EQ(f.frames()[1].stamp_utc_us, 0);
}

TEST(LabelIo, SizesDisagreeingWithFramesCsvNameTheFile) {
  TempDir dir("sizes");
  {
    LabelFolderWriter w(dir.path());
    w.write_frame({0, kT0, 0, 0, false, ""}, std::vector<std::uint8_t>(4, 1));
    w.write_semantic_ids(0, std::vector<std::uint16_t>(3, 1));
  }
  const LabelFolder f(dir.path());
  std::vector<std::uint16_t> sem;
  EXPECT_EQ(error_of([&] { (void)f.read_semantic_ids(0, sem); }),
            (dir / "000000.sem").string() + ": has 3 points but " + (dir / "frames.csv").string() +
                " lists 4 for frame 0");
  write_labels(dir / "000000.label", std::vector<std::uint8_t>(5, 1));
  std::vector<std::uint8_t> labels;
  EXPECT_EQ(error_of([&] { f.read_labels(0, labels); }),
            (dir / "000000.label").string() + ": has 5 points but " +
                (dir / "frames.csv").string() + " lists 4 for frame 0");
  write_text(dir / "000000.range", "abc");
  std::vector<float> range;
  EXPECT_EQ(error_of([&] { (void)f.read_ranges(0, range); }),
            (dir / "000000.range").string() + ": size 3 bytes is not a multiple of 4");
  EXPECT_EQ(error_of([&] {
              f.read_labels(9, labels);
            }).rfind((dir / "000009.label").string() + ": cannot open", 0),
            0U);
}

TEST(LabelIo, RoiPolygonAndSemanticsErrors) {
  TempDir dir("roi");
  write_text(dir / "a.roi.csv", "x,y\n0,0\n1,0\n");
  EXPECT_EQ(error_of([&] { (void)read_roi_polygon(dir / "a.roi.csv"); }),
            (dir / "a.roi.csv").string() + ": a polygon needs 3 or more vertices, found 2");
  write_text(dir / "b.roi.csv", "x,y\n0,0\n1,nan\n2,2\n");
  EXPECT_EQ(error_of([&] { (void)read_roi_polygon(dir / "b.roi.csv"); }),
            (dir / "b.roi.csv").string() + ":3: expected two finite numbers x,y");
  write_text(dir / "semantics.csv", "id,name\n1,road\n1,berm\n");
  EXPECT_EQ(error_of([&] { (void)read_semantic_names(dir / "semantics.csv"); }),
            (dir / "semantics.csv").string() + ":3: id 1 is listed twice");
}

// ------------------------------------------------------------------ matching

std::vector<FrameRecord> records(std::initializer_list<std::pair<std::uint64_t, std::int64_t>> v) {
  std::vector<FrameRecord> out;
  for (const auto& [frame, stamp] : v) out.push_back({frame, stamp, 1, 1, false, ""});
  return out;
}

TEST(MatchFrames, ByNumberReportsBothSides) {
  const auto truth = records({{0, 0}, {1, 0}, {2, 0}, {4, 0}});
  const auto pred = records({{1, 0}, {2, 0}, {3, 0}, {4, 0}});
  const FrameMatch m = match_frames(truth, pred, {MatchBy::kNumber, 0});
  ASSERT_EQ(m.pairs.size(), 3U);
  EXPECT_EQ(m.pairs[0].truth_frame, 1U);
  EXPECT_EQ(m.pairs[2].pred_frame, 4U);
  EXPECT_EQ(m.truth_unmatched, (std::vector<std::uint64_t>{0}));
  EXPECT_EQ(m.pred_unmatched, (std::vector<std::uint64_t>{3}));
}

TEST(MatchFrames, ByTimeWithOneMissingFrame) {
  // Truth frames 0..4 at 10 Hz; the predictions are numbered from 10, their stamps jitter by
  // up to 1.2 ms, the prediction for truth frame 2 is missing and one extra is far off.
  const auto truth = records(
      {{0, kT0}, {1, kT0 + 100'000}, {2, kT0 + 200'000}, {3, kT0 + 300'000}, {4, kT0 + 400'000}});
  const auto pred = records({{10, kT0 + 1'200},
                             {11, kT0 + 99'500},
                             {12, kT0 + 300'000},
                             {13, kT0 + 400'900},
                             {14, kT0 + 250'000}});
  const FrameMatch m = match_frames(truth, pred, {MatchBy::kTime, 5'000});
  ASSERT_EQ(m.pairs.size(), 4U);
  EXPECT_EQ(m.pairs[0].truth_frame, 0U);
  EXPECT_EQ(m.pairs[0].pred_frame, 10U);
  EXPECT_EQ(m.pairs[1].pred_frame, 11U);
  EXPECT_EQ(m.pairs[2].truth_frame, 3U);
  EXPECT_EQ(m.pairs[2].pred_frame, 12U);
  EXPECT_EQ(m.pairs[3].pred_frame, 13U);
  EXPECT_EQ(m.pairs[3].stamp_utc_us, kT0 + 400'000);
  EXPECT_EQ(m.truth_unmatched, (std::vector<std::uint64_t>{2}));
  EXPECT_EQ(m.pred_unmatched, (std::vector<std::uint64_t>{14}));
  // A tolerance below the jitter loses frames 0 and 4.
  const FrameMatch tight = match_frames(truth, pred, {MatchBy::kTime, 600});
  EXPECT_EQ(tight.pairs.size(), 2U);
  EXPECT_EQ(tight.truth_unmatched, (std::vector<std::uint64_t>{0, 2, 4}));
}

TEST(MatchFrames, ByTimeOneToOne) {
  // Two truth frames both within the tolerance of one prediction: only the nearer gets it.
  const auto truth = records({{0, kT0}, {1, kT0 + 3'000}});
  const auto pred = records({{7, kT0 + 2'000}});
  const FrameMatch m = match_frames(truth, pred, {MatchBy::kTime, 5'000});
  ASSERT_EQ(m.pairs.size(), 1U);
  EXPECT_EQ(m.pairs[0].truth_frame, 0U);  // in time order, frame 0 asks first
  EXPECT_EQ(m.truth_unmatched, (std::vector<std::uint64_t>{1}));
}

// ------------------------------------------------------------------ folder evaluation

TEST(EvaluateFolders, HandMadeSetExactCounts) {
  TempDir dir("hand_made");
  write_hand_made(dir);

  const EvalReport r = evaluate_folders(opts(dir / "pred", dir / "truth", std::nullopt));
  const auto& p = r.pooled;
  EXPECT_EQ(p.frames(), 2U);
  EXPECT_EQ(p.pooled(Scope::kRoi), c(2, 2, 2, 1));
  EXPECT_EQ(p.pooled(Scope::kAll), c(4, 3, 3, 4));
  EXPECT_EQ(p.by_class(Scope::kAll, 1), c(2, 2, 0, 0));
  EXPECT_EQ(p.by_class(Scope::kRoi, 1), c(1, 2, 0, 0));
  EXPECT_EQ(p.by_class(Scope::kAll, 2), c(0, 0, 1, 1));
  EXPECT_EQ(p.by_class(Scope::kAll, 3), c(0, 0, 0, 2));
  EXPECT_EQ(p.by_class(Scope::kAll, 4), c(1, 0, 0, 0));
  EXPECT_EQ(p.by_band(Scope::kAll, 0), c(1, 0, 1, 1));
  EXPECT_EQ(p.by_band(Scope::kAll, 1), c(0, 1, 0, 1));
  EXPECT_EQ(p.by_band(Scope::kAll, 2), c(1, 1, 0, 0));
  EXPECT_EQ(p.by_band(Scope::kAll, 3), c(1, 0, 0, 1));
  EXPECT_EQ(p.by_band(Scope::kRoi, 2), c(0, 1, 0, 0));
  EXPECT_EQ(p.coverage().pred_fallback, 2U);
  EXPECT_EQ(p.coverage().pred_roi, 7U);
  EXPECT_EQ(p.coverage().semantic_overflow, 1U);
  EXPECT_EQ(r.class_names[1], "road");
  EXPECT_EQ(r.class_names[4], "truck");
  ASSERT_EQ(r.frames.size(), 2U);
  EXPECT_EQ(r.frames[0].roi, c(1, 2, 1, 1));
  EXPECT_EQ(r.frames[0].all, c(3, 2, 2, 3));
  EXPECT_TRUE(r.frames[0].has_range);
  EXPECT_EQ(r.frames[0].registration, "ok");
  EXPECT_EQ(r.frames[1].roi, c(1, 0, 1, 0));
  EXPECT_EQ(r.frames[1].all, c(1, 1, 1, 1));
  EXPECT_FALSE(r.frames[1].has_range);
  EXPECT_TRUE(r.frames[1].fallback);
  EXPECT_EQ(r.frames[1].registration, "failed");
  EXPECT_EQ(r.frames[1].stamp_utc_us, kT0 + 100'000);
  // Frame 0: A balanced accuracy (1/3 + 1 - 1/2) / 2; frame 1: A has R_TP 1, R_FP 1.
  EXPECT_DOUBLE_EQ(frame_score(r.frames[0], true), (1.0 / 3.0 + 0.5) / 2.0);
  EXPECT_DOUBLE_EQ(frame_score(r.frames[1], true), 0.5);
  EXPECT_TRUE(r.match.truth_unmatched.empty());
  const auto has_note = [&](const std::string& s) {
    return std::any_of(r.notes.begin(), r.notes.end(),
                       [&](const std::string& n) { return n.find(s) != std::string::npos; });
  };
  EXPECT_TRUE(has_note("semantic ids for 1 of 2 frames"));
  EXPECT_TRUE(has_note("ranges for 1 of 2 frames"));
  EXPECT_TRUE(has_note("1 scored points have a semantic id >= 64"));

  // Gates read the pooled scope: A has R_TP 0.5, R_FP 2/3.
  EXPECT_EQ(check_gates(r, {0.5, 0.67, Scope::kRoi}), "");
  EXPECT_NE(check_gates(r, {0.51, std::nullopt, Scope::kRoi}).find("R_TP 50.00 %"),
            std::string::npos);
  EXPECT_NE(check_gates(r, {std::nullopt, 0.6, Scope::kRoi}).find("R_FP 66.67 %"),
            std::string::npos);
  EXPECT_EQ(check_gates(r, {0.57, 0.43, Scope::kAll}), "");  // B: 4/7, 3/7
  // A gate on a scope with nothing scored fails: a truth without the road bit has no scope A.
  {
    LabelFolderWriter truth(dir / "truth_no_road");
    truth.write_frame({1, kT0 + 100'000, 0, 4, false, ""},
                      std::vector<std::uint8_t>{kG, kN, kG, kN});
  }
  const EvalReport k = evaluate_folders(opts(dir / "pred", dir / "truth_no_road", std::nullopt));
  EXPECT_EQ(k.pooled.pooled(Scope::kRoi).total(), 0U);
  EXPECT_EQ(check_gates(k, {0.5, std::nullopt, Scope::kRoi}),
            "gate failed: --min-rtp: no ground points scored in (A) inside true road\n");
  EXPECT_EQ(check_gates(k, {std::nullopt, 0.1, Scope::kRoi}),
            "gate failed: --max-rfp: no non-ground points scored in (A) inside true road\n");
  EXPECT_EQ(check_gates(k, {0.5, 0.5, Scope::kAll}), "");  // B: pred kG kG kN kN -> 1/2, 1/2
}

// --errors-csv: one row per wrongly labelled scored point, FN and FP, with the truth semantic
// and the whole predicted byte; the hand-made set has 3 FN and 3 FP over all points.
TEST(EvaluateFolders, ErrorsCsvListsEveryWrongPoint) {
  TempDir dir("errors_csv");
  write_hand_made(dir);
  FolderEvalOptions o = opts(dir / "pred", dir / "truth", std::nullopt);
  o.errors_csv = dir / "errors.csv";
  const EvalReport r = evaluate_folders(o);
  std::ifstream in(o.errors_csv);
  std::string line;
  ASSERT_TRUE(std::getline(in, line));
  EXPECT_EQ(line, "truth_frame,index,x,y,z,range,truth_class,semantic,true_road,pred_label,error");
  std::size_t fn = 0, fp = 0, road = 0;
  while (std::getline(in, line)) {
    const bool is_fn = line.size() > 3 && line.compare(line.size() - 3, 3, ",FN") == 0;
    const bool is_fp = line.size() > 3 && line.compare(line.size() - 3, 3, ",FP") == 0;
    EXPECT_TRUE(is_fn || is_fp) << line;
    fn += is_fn ? 1 : 0;
    fp += is_fp ? 1 : 0;
    // Without a pcap there are no coordinates.
    EXPECT_NE(line.find(",nan,nan,nan,"), std::string::npos) << line;
    std::stringstream ss(line);
    std::string f[11];
    for (auto& x : f) std::getline(ss, x, ',');
    EXPECT_EQ(f[6], is_fn ? "1" : "2") << line;
    road += f[8] == "1" ? 1 : 0;
  }
  const auto all = r.pooled.pooled(Scope::kAll);
  const auto roi = r.pooled.pooled(Scope::kRoi);
  EXPECT_EQ(fn, all.fn);
  EXPECT_EQ(fp, all.fp);
  EXPECT_EQ(road, roi.fn + roi.fp);
}

TEST(EvaluateFolders, WithoutRangesSkipsBands) {
  TempDir dir("no_ranges");
  write_hand_made(dir, false);
  const EvalReport r = evaluate_folders(opts(dir / "pred", dir / "truth", std::nullopt));
  EXPECT_EQ(r.pooled.frames_with_range(), 0U);
  EXPECT_TRUE(std::any_of(r.notes.begin(), r.notes.end(), [](const std::string& n) {
    return n.find("per-range-band tables skipped") != std::string::npos;
  }));
}

TEST(EvaluateFolders, ByTimeWithMissingFrame) {
  TempDir dir("by_time");
  {
    LabelFolderWriter truth(dir / "truth");
    truth.write_frame({0, kT0, 0, 0, false, ""}, kTruth1);
    truth.write_frame({1, kT0 + 100'000, 0, 0, false, ""}, kTruth2);
    truth.write_frame({2, kT0 + 200'000, 0, 0, false, ""}, kTruth2);
    LabelFolderWriter pred(dir / "pred");
    pred.write_frame({40, kT0 + 800, 0, 0, false, "ok"}, kPred1);
    pred.write_frame({42, kT0 + 199'000, 0, 0, false, "ok"}, kPred2);
  }
  FolderEvalOptions o = opts(dir / "pred", dir / "truth", std::nullopt);
  o.match = {MatchBy::kTime, 2'000};
  const EvalReport r = evaluate_folders(o);
  ASSERT_EQ(r.frames.size(), 2U);
  EXPECT_EQ(r.frames[0].truth_frame, 0U);
  EXPECT_EQ(r.frames[0].pred_frame, 40U);
  EXPECT_EQ(r.frames[1].truth_frame, 2U);
  EXPECT_EQ(r.frames[1].pred_frame, 42U);
  EXPECT_EQ(r.match.truth_unmatched, (std::vector<std::uint64_t>{1}));
  EXPECT_TRUE(r.match.pred_unmatched.empty());
  EXPECT_EQ(r.pooled.pooled(Scope::kAll), c(4, 3, 3, 4));
  EXPECT_TRUE(std::any_of(r.notes.begin(), r.notes.end(), [](const std::string& n) {
    return n == "1 truth frames have no prediction: 000001";
  }));
  // Matching by number pairs nothing here: every frame is unmatched, nothing scored.
  o.match.by = MatchBy::kNumber;
  const EvalReport by_number = evaluate_folders(o);
  EXPECT_EQ(by_number.pooled.frames(), 0U);
  EXPECT_EQ(by_number.match.truth_unmatched.size(), 3U);
  EXPECT_EQ(by_number.match.pred_unmatched.size(), 2U);
}

TEST(EvaluateFolders, ByTimeNeedsFramesCsv) {
  TempDir dir("by_time_no_csv");
  fs::create_directories(dir / "truth");
  fs::create_directories(dir / "pred");
  write_labels(dir / "truth/000000.label", kTruth2);
  write_labels(dir / "pred/000000.label", kPred2);
  FolderEvalOptions o = opts(dir / "pred", dir / "truth", std::nullopt);
  EXPECT_EQ(evaluate_folders(o).pooled.pooled(Scope::kAll), c(1, 1, 1, 1));
  o.match.by = MatchBy::kTime;
  EXPECT_EQ(error_of([&] { (void)evaluate_folders(o); }),
            (dir / "truth/frames.csv").string() +
                ": cannot open: matching by time needs the frame stamps");
}

TEST(EvaluateFolders, MismatchedPointCountsNameTheFiles) {
  TempDir dir("mismatch");
  write_hand_made(dir);
  write_labels(dir / "pred/000001.label", std::vector<std::uint8_t>{1, 1, 1});
  fs::remove(dir / "pred/frames.csv");  // else frames.csv itself disagrees first
  EXPECT_EQ(
      error_of([&] { (void)evaluate_folders(opts(dir / "pred", dir / "truth", std::nullopt)); }),
      (dir / "pred/000001.label").string() + " has 3 points but " +
          (dir / "truth/000001.label").string() + " has 4");
  write_labels(dir / "pred/000001.label", kPred2);
  write_semantic_ids(dir / "truth/000001.sem", std::vector<std::uint16_t>{1, 2});
  EXPECT_EQ(
      error_of([&] { (void)evaluate_folders(opts(dir / "pred", dir / "truth", std::nullopt)); }),
      (dir / "truth/000001.sem").string() + ": has 2 points but " +
          (dir / "truth/frames.csv").string() + " lists 4 for frame 1");
}

TEST(EvaluateFolders, RangesFromTheLidarPcap) {
  TempDir dir("lidar");
  const auto frames = test::write_scene_pcap((dir / "lidar.pcap").string(), 2);
  {
    LabelFolderWriter truth(dir / "truth");
    LabelFolderWriter pred(dir / "pred");
    for (std::size_t f = 0; f < frames.size(); ++f) {
      truth.write_frame({f, frames[f].stamp_us, 0, 0, false, ""}, frames[f].truth);
      truth.write_semantic_ids(f, frames[f].sem);
      pred.write_frame({f, frames[f].stamp_us, 0, 0, false, "ok"}, frames[f].pred);
    }
  }
  FolderEvalOptions o = opts(dir / "pred", dir / "truth", dir / "lidar.pcap");
  const EvalReport r = evaluate_folders(o);
  ASSERT_EQ(r.pooled.frames(), 2U);
  EXPECT_EQ(r.pooled.frames_with_range(), 2U);

  // The pcap decodes to the points the scene was cast with (ranges within 1 cm) ...
  std::vector<std::vector<float>> decoded;
  const auto summary = replay_lidar((dir / "lidar.pcap").string(), {}, [&](const core::Frame& f) {
    decoded.emplace_back();
    point_ranges(f.view(), decoded.back());
    return true;
  });
  ASSERT_EQ(summary.frames, 2U);
  ASSERT_EQ(decoded.size(), 2U);
  for (std::size_t f = 0; f < 2; ++f) {
    ASSERT_EQ(decoded[f].size(), frames[f].range.size());
    for (std::size_t i = 0; i < decoded[f].size(); ++i) {
      ASSERT_EQ(std::isnan(decoded[f][i]), std::isnan(frames[f].range[i])) << i;
      if (!std::isnan(decoded[f][i])) {
        ASSERT_NEAR(decoded[f][i], frames[f].range[i], 0.01F) << i;
      }
    }
  }
  // ... and the evaluator put each frame's decoded ranges beside that frame's labels.
  core::SegmentationMetrics expect;
  for (std::size_t f = 0; f < 2; ++f) {
    ASSERT_EQ(expect.accumulate(frames[f].pred, frames[f].truth, frames[f].sem, decoded[f]),
              core::AccumulateStatus::kOk);
  }
  for (const Scope s : {Scope::kRoi, Scope::kAll}) {
    EXPECT_EQ(r.pooled.pooled(s), expect.pooled(s));
    for (std::size_t b = 0; b < core::kRangeBands; ++b) {
      EXPECT_EQ(r.pooled.by_band(s, b), expect.by_band(s, b)) << "band " << b;
    }
    for (std::size_t id = 1; id <= 4; ++id) {
      EXPECT_EQ(r.pooled.by_class(s, id), expect.by_class(s, id)) << "class " << id;
    }
  }
  EXPECT_EQ(r.pooled.coverage().range_unknown, 0U);
  // With the pcap's points and the truth's semantics, the obstacle table is scored.
  EXPECT_TRUE(r.obstacles.scored);
  // The scene has every kind of point the rules know.
  const auto& all = r.pooled.pooled(Scope::kAll);
  EXPECT_GT(all.tp, 1000U);
  EXPECT_GT(all.fn, 100U);
  EXPECT_GT(all.fp, 10U);
  EXPECT_GT(all.tn, 1000U);
  EXPECT_GT(r.pooled.coverage().truth_ignore, 0U);
  EXPECT_GT(r.pooled.coverage().pred_fallback, 0U);
  EXPECT_GT(r.pooled.coverage().pred_unclassified, 0U);
  EXPECT_GT(r.pooled.by_band(Scope::kAll, 3).total(), 0U);

  // The same ranges from truth .range files give the same tables; the pcap wins when given.
  {
    LabelFolderWriter truth(dir / "truth2");
    for (std::size_t f = 0; f < frames.size(); ++f) {
      truth.write_frame({f, frames[f].stamp_us, 0, 0, false, ""}, frames[f].truth);
      truth.write_ranges(f, frames[f].range);
    }
  }
  const EvalReport r2 = evaluate_folders(opts(dir / "pred", dir / "truth2", std::nullopt));
  EXPECT_EQ(r2.pooled.frames_with_range(), 2U);
  EXPECT_FALSE(r2.obstacles.scored);  // no points without the pcap
  core::SegmentationMetrics expect2;
  for (const auto& f : frames) {
    ASSERT_EQ(expect2.accumulate(f.pred, f.truth, {}, f.range), core::AccumulateStatus::kOk);
  }
  for (std::size_t b = 0; b < core::kRangeBands; ++b) {
    EXPECT_EQ(r2.pooled.by_band(Scope::kAll, b), expect2.by_band(Scope::kAll, b)) << "band " << b;
  }
  const EvalReport r3 = evaluate_folders(opts(dir / "pred", dir / "truth2", dir / "lidar.pcap"));
  for (std::size_t b = 0; b < core::kRangeBands; ++b) {
    EXPECT_EQ(r3.pooled.by_band(Scope::kAll, b), expect.by_band(Scope::kAll, b)) << "band " << b;
  }

  // A truth folder whose frame is longer than the pcap's frame is an error naming both.
  {
    LabelFolderWriter truth(dir / "truth3");
    LabelFolderWriter pred(dir / "pred3");
    std::vector<std::uint8_t> longer = frames[0].truth;
    longer.push_back(1);
    truth.write_frame({0, frames[0].stamp_us, 0, 0, false, ""}, longer);
    pred.write_frame({0, frames[0].stamp_us, 0, 0, false, ""}, longer);
  }
  EXPECT_EQ(error_of([&] {
              (void)evaluate_folders(opts(dir / "pred3", dir / "truth3", dir / "lidar.pcap"));
            }),
            (dir / "lidar.pcap").string() + " frame 0 has 78750 points but " +
                (dir / "truth3/000000.label").string() + " has 78751");
}

// ------------------------------------------------------------------ KITTI / RELLIS

const fs::path kRellisBin = fs::path(kData) / "offroad/rellis3d_frame_000001/000001.bin";
const fs::path kRellisLabel = fs::path(kData) / "offroad/rellis3d_frame_000001/000001.label";
const fs::path kKittiBin = fs::path(kData) / "kitti/semantickitti_sample/000056.bin";
const fs::path kKittiLabel = fs::path(kData) / "kitti/semantickitti_sample/000056.label";

EvalReport eval_scan(const fs::path& bin, const fs::path& label, const fs::path& pred,
                     KittiProtocol p) {
  return evaluate_kitti({{bin}, {label}, {pred}, p});
}

std::size_t row_of(const EvalReport& r, const std::string& name) {
  const auto it = std::find(r.class_names.begin(), r.class_names.end(), name);
  return static_cast<std::size_t>(it - r.class_names.begin());
}

TEST(KittiEval, RellisCountsUnderTheReadmeMapping) {
  TempDir dir("rellis");
  const KittiScan scan = read_kitti_scan(kRellisBin);
  const auto labels = read_kitti_labels(kRellisLabel);
  ASSERT_EQ(scan.size(), 131'072U);
  ASSERT_EQ(labels.size(), 131'072U);

  write_labels(dir / "all_ground.label", std::vector<std::uint8_t>(scan.size(), kG));
  const EvalReport all =
      eval_scan(kRellisBin, kRellisLabel, dir / "all_ground.label", KittiProtocol::kRellis);
  EXPECT_EQ(all.protocol, "rellis");
  EXPECT_FALSE(all.has_roi_scope);
  EXPECT_EQ(all.pooled.pooled(Scope::kAll), c(39'856, 0, 21'925, 0));
  EXPECT_EQ(all.pooled.pooled(Scope::kRoi).total(), 0U);
  EXPECT_EQ(all.pooled.coverage().truth_no_return, 52'517U);
  EXPECT_EQ(all.pooled.coverage().truth_ignore, 69'291U - 52'517U);
  // README class counts.
  const std::pair<const char*, std::uint64_t> counts[] = {
      {"3 grass", 18'569},  {"4 tree", 18'351}, {"23 concrete", 19'919}, {"19 bush", 2'532},
      {"31 puddle", 1'286}, {"18 fence", 522},  {"17 person", 520},      {"33 mud", 82}};
  for (const auto& [name, n] : counts) {
    EXPECT_EQ(all.pooled.by_class(Scope::kAll, row_of(all, name)).total(), n) << name;
  }
  EXPECT_DOUBLE_EQ(all.pooled.pooled(Scope::kAll).precision(), 39'856.0 / 61'781.0);

  // Oracle: the labels themselves.
  const KittiTruth t = make_kitti_truth(scan, labels, KittiProtocol::kRellis);
  std::vector<std::uint8_t> oracle(scan.size());
  for (std::size_t i = 0; i < oracle.size(); ++i) {
    oracle[i] = static_cast<std::uint8_t>(t.truth[i] & 0x03);
  }
  write_labels(dir / "oracle.label", oracle);
  const EvalReport o =
      eval_scan(kRellisBin, kRellisLabel, dir / "oracle.label", KittiProtocol::kRellis);
  EXPECT_DOUBLE_EQ(o.pooled.pooled(Scope::kAll).r_tp(), 1.0);
  EXPECT_DOUBLE_EQ(o.pooled.pooled(Scope::kAll).r_fp(), 0.0);
  EXPECT_DOUBLE_EQ(o.pooled.pooled(Scope::kAll).f1(), 1.0);

  // "z < -1.0 m is ground", counted here straight from the README mapping.
  std::vector<std::uint8_t> zpred(scan.size());
  Confusion expect;
  for (std::size_t i = 0; i < scan.size(); ++i) {
    const bool ground_pred = scan.z[i] < -1.0F;
    zpred[i] = ground_pred ? kG : kN;
    const std::uint32_t cls = labels[i] & 0xFFFF;
    const bool zero = scan.x[i] == 0.0F && scan.y[i] == 0.0F && scan.z[i] == 0.0F;
    if (zero) continue;
    const bool g =
        cls == 1 || cls == 3 || cls == 6 || cls == 10 || cls == 23 || cls == 31 || cls == 33;
    const bool ng = cls == 4 || cls == 5 || cls == 8 || cls == 9 || cls == 12 || cls == 15 ||
                    cls == 17 || cls == 18 || cls == 19 || cls == 27 || cls == 34;
    if (g || ng) expect.add(g, ground_pred);
  }
  write_labels(dir / "z.label", zpred);
  const EvalReport z = eval_scan(kRellisBin, kRellisLabel, dir / "z.label", KittiProtocol::kRellis);
  EXPECT_EQ(z.pooled.pooled(Scope::kAll), expect);
  EXPECT_EQ(expect.total(), 61'781U);
  EXPECT_GT(expect.tp, 0U);
  EXPECT_GT(expect.tn, 0U);
}

TEST(KittiEval, SemanticKittiPatchworkProtocols) {
  TempDir dir("kitti");
  const KittiScan scan = read_kitti_scan(kKittiBin);
  const auto labels = read_kitti_labels(kKittiLabel);
  ASSERT_EQ(scan.size(), 125'822U);
  write_labels(dir / "all_ground.label", std::vector<std::uint8_t>(scan.size(), kG));

  // Low vegetation, counted straight from the files.
  std::uint64_t veg_low = 0;
  for (std::size_t i = 0; i < scan.size(); ++i) {
    if ((labels[i] & 0xFFFF) == 70 && scan.z[i] < -1.2975F) ++veg_low;
  }
  EXPECT_GT(veg_low, 0U);
  EXPECT_LT(veg_low, 45'217U);
  // Road 42424 + parking 1 + sidewalk 7314 + other-ground 96 + terrain 9493 (README).
  constexpr std::uint64_t kGroundClasses = 59'328;

  const EvalReport pw =
      eval_scan(kKittiBin, kKittiLabel, dir / "all_ground.label", KittiProtocol::kPatchwork);
  EXPECT_EQ(pw.protocol, "patchwork");
  EXPECT_EQ(pw.pooled.coverage().truth_ignore, 1'829U);  // unlabeled
  EXPECT_EQ(pw.pooled.pooled(Scope::kAll).ground(), kGroundClasses + veg_low);
  EXPECT_EQ(pw.pooled.pooled(Scope::kAll).non_ground(),
            125'822U - 1'829U - kGroundClasses - veg_low);
  const std::pair<const char*, std::uint64_t> counts[] = {
      {"40 road", 42'424},       {"44 parking", 1},      {"48 sidewalk", 7'314},
      {"49 other-ground", 96},   {"50 building", 488},   {"51 fence", 17'485},
      {"70 vegetation", 45'217}, {"71 trunk", 474},      {"72 terrain", 9'493},
      {"80 pole", 331},          {"81 traffic-sign", 5}, {"99 other-object", 78},
      {"252 moving-car", 587}};
  for (const auto& [name, n] : counts) {
    EXPECT_EQ(pw.pooled.by_class(Scope::kAll, row_of(pw, name)).total(), n) << name;
  }
  EXPECT_EQ(pw.pooled.by_class(Scope::kAll, row_of(pw, "70 vegetation")).ground(), veg_low);

  const EvalReport pp = eval_scan(kKittiBin, kKittiLabel, dir / "all_ground.label",
                                  KittiProtocol::kPatchworkPlusPlus);
  EXPECT_EQ(pp.protocol, "patchwork++");
  EXPECT_EQ(pp.pooled.pooled(Scope::kAll),
            c(kGroundClasses, 0, 125'822 - 1'829 - 45'217 - kGroundClasses, 0));
  EXPECT_EQ(pp.pooled.coverage().truth_ignore, 1'829U + 45'217U);

  // Oracle under each protocol.
  for (const auto p : {KittiProtocol::kPatchwork, KittiProtocol::kPatchworkPlusPlus}) {
    const KittiTruth t = make_kitti_truth(scan, labels, p);
    std::vector<std::uint8_t> oracle(scan.size());
    for (std::size_t i = 0; i < oracle.size(); ++i) {
      oracle[i] = static_cast<std::uint8_t>(t.truth[i] & 0x03);
    }
    write_labels(dir / "oracle.label", oracle);
    const EvalReport o = eval_scan(kKittiBin, kKittiLabel, dir / "oracle.label", p);
    EXPECT_DOUBLE_EQ(o.pooled.pooled(Scope::kAll).r_tp(), 1.0) << to_string(p);
    EXPECT_DOUBLE_EQ(o.pooled.pooled(Scope::kAll).r_fp(), 0.0) << to_string(p);
    EXPECT_DOUBLE_EQ(o.pooled.pooled(Scope::kAll).precision(), 1.0) << to_string(p);
  }
  // Bands cover every scored point (ranges come from the scan).
  std::uint64_t banded = 0;
  for (std::size_t b = 0; b < core::kRangeBands; ++b) {
    banded += pw.pooled.by_band(Scope::kAll, b).total();
  }
  EXPECT_EQ(banded, pw.pooled.pooled(Scope::kAll).total());
}

TEST(KittiEval, ErrorsNameTheFile) {
  TempDir dir("kitti_err");
  write_labels(dir / "short.label", std::vector<std::uint8_t>(10, kG));
  EXPECT_EQ(
      error_of([&] {
        (void)eval_scan(kKittiBin, kKittiLabel, dir / "short.label", KittiProtocol::kPatchwork);
      }),
      (dir / "short.label").string() + " has 10 points but " + kKittiBin.string() + " has 125822");
  EXPECT_EQ(error_of([&] {
              (void)eval_scan(kKittiBin, kRellisLabel, dir / "short.label",
                              KittiProtocol::kPatchwork);
            }),
            kRellisLabel.string() + " has 131072 points but " + kKittiBin.string() + " has 125822");
  write_text(dir / "odd.bin", "0123456789");
  EXPECT_EQ(error_of([&] { (void)read_kitti_scan(dir / "odd.bin"); }),
            (dir / "odd.bin").string() +
                ": size 10 bytes is not a multiple of 16 (x,y,z,intensity float32)");
  EXPECT_EQ(parse_kitti_protocol("patchwork++"), KittiProtocol::kPatchworkPlusPlus);
  EXPECT_FALSE(parse_kitti_protocol("semantic").has_value());
}

TEST(KittiEval, FolderForm) {
  TempDir dir("kitti_folder");
  fs::create_directories(dir / "scans");
  fs::create_directories(dir / "labels");
  fs::create_directories(dir / "pred");
  fs::copy_file(kKittiBin, dir / "scans/000056.bin");
  fs::copy_file(kKittiLabel, dir / "labels/000056.label");
  write_labels(dir / "pred/000056.label", std::vector<std::uint8_t>(125'822, kN));
  const KittiEvalOptions o = kitti_folder_triples(dir / "scans", dir / "labels", dir / "pred");
  ASSERT_EQ(o.scans.size(), 1U);
  const EvalReport r = evaluate_kitti(o);
  ASSERT_EQ(r.frames.size(), 1U);
  EXPECT_EQ(r.frames[0].name, "000056");
  EXPECT_EQ(r.pooled.pooled(Scope::kAll).tp, 0U);
  EXPECT_EQ(r.pooled.pooled(Scope::kAll).fp, 0U);
  fs::copy_file(kKittiBin, dir / "scans/000057.bin");
  EXPECT_EQ(
      error_of([&] { (void)kitti_folder_triples(dir / "scans", dir / "labels", dir / "pred"); }),
      (dir / "labels/000057.label").string() + ": missing (scan 000057)");
}

}  // namespace
}  // namespace pitseg::tools
