// Map-free fallback segmenter: synthetic scenes with known answers, the labelled SemanticKITTI and
// RELLIS-3D scans against measured floors, edge cases, and a count of heap allocations per call.
//
// This binary replaces the global operator new/delete with counting versions (hence its own
// executable), so "allocates: no" is checked, not assumed.

#include <gtest/gtest.h>

#include <atomic>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <limits>
#include <new>
#include <numbers>
#include <string>
#include <vector>

#include "pitseg/core/fallback.hpp"
#include "pitseg/core/labels.hpp"
#include "support/ground_eval.hpp"
#include "support/synthetic_scene.hpp"

namespace {
std::atomic<bool> g_counting{false};
std::atomic<std::size_t> g_allocations{0};

void* counted_alloc(std::size_t n) {
  if (g_counting.load(std::memory_order_relaxed)) {
    g_allocations.fetch_add(1, std::memory_order_relaxed);
  }
  if (void* p = std::malloc(n == 0 ? 1 : n)) return p;
  throw std::bad_alloc();
}
}  // namespace

void* operator new(std::size_t n) { return counted_alloc(n); }
void* operator new[](std::size_t n) { return counted_alloc(n); }
void operator delete(void* p) noexcept { std::free(p); }
void operator delete[](void* p) noexcept { std::free(p); }
void operator delete(void* p, std::size_t) noexcept { std::free(p); }
void operator delete[](void* p, std::size_t) noexcept { std::free(p); }

namespace {

using pitseg::core::FallbackConfig;
using pitseg::core::FallbackReport;
using pitseg::core::FallbackSegmenter;
using pitseg::test::Cast;
using pitseg::test::Protocol;
using pitseg::test::Scan;
using pitseg::test::Scene;
using pitseg::test::Score;

const std::string kData = PITSEG_TEST_DATA_DIR;

struct Result {
  Cast cast;
  std::vector<std::uint8_t> labels;
  FallbackReport report;
  Score score;
};

Result run_scene(const Scene& scene, const pitseg::test::Pattern& pattern, float sensor_height) {
  Result r;
  r.cast = pitseg::test::cast(scene, pattern);
  FallbackConfig cfg;
  cfg.sensor_height = sensor_height;
  FallbackSegmenter seg(cfg);
  r.labels.assign(r.cast.scan.size(), 0xFF);
  const Scan& s = r.cast.scan;
  r.report = seg.segment(s.x, s.y, s.z, s.valid, r.labels);
  r.score = pitseg::test::score_cast(r.cast, r.labels);
  return r;
}

// Share of scored non-ground terrain/box points more than `h` above `ground(x, y)` that were
// labelled ground.
double ground_share_above(const Result& r, const Scene& scene, float h) {
  std::size_t total = 0, wrong = 0;
  const Scan& s = r.cast.scan;
  for (std::size_t i = 0; i < s.size(); ++i) {
    if (r.cast.truth[i] != 2) continue;
    if (s.z[i] - scene.ground(s.x[i], 0.0F) <= h) continue;
    ++total;
    wrong += r.labels[i] == 1 ? 1U : 0U;
  }
  return total == 0 ? 0.0 : static_cast<double>(wrong) / static_cast<double>(total);
}

pitseg::test::Pattern spinning() { return pitseg::test::spinning_pattern(64, 1024, -24.9F, 2.0F); }

void print(const char* what, const Score& s) {
  std::printf("%-28s P %6.2f  R %6.2f  F1 %6.2f  R_FP %6.2f  (tp %llu fp %llu tn %llu fn %llu)\n",
              what, 100.0 * s.precision(), 100.0 * s.recall(), 100.0 * s.f1(), 100.0 * s.r_fp(),
              static_cast<unsigned long long>(s.tp), static_cast<unsigned long long>(s.fp),
              static_cast<unsigned long long>(s.tn), static_cast<unsigned long long>(s.fn));
}

// --- configuration -------------------------------------------------------------------------

TEST(FallbackConfig, DefaultsAreValid) { EXPECT_TRUE(FallbackConfig{}.validate().empty()); }

TEST(FallbackConfig, ReportsEveryProblem) {
  FallbackConfig c;
  c.sensor_height = -1.0F;
  c.ground_distance = 0.0F;
  c.max_ground_slope_deg = 95.0F;
  c.zones = {{5.0F, 2, 16}, {4.0F, 0, 8}};
  const std::vector<std::string> e = c.validate();
  ASSERT_GE(e.size(), 5U);
  std::string all;
  for (const std::string& m : e) all += m + "\n";
  EXPECT_NE(all.find("sensor_height"), std::string::npos) << all;
  EXPECT_NE(all.find("ground_distance"), std::string::npos) << all;
  EXPECT_NE(all.find("max_ground_slope_deg"), std::string::npos) << all;
  EXPECT_NE(all.find("zones[0]"), std::string::npos) << all;
  EXPECT_NE(all.find("zones[1].rings"), std::string::npos) << all;
  EXPECT_THROW(FallbackSegmenter{c}, std::invalid_argument);
}

// --- edge cases ----------------------------------------------------------------------------

TEST(Fallback, EmptyInput) {
  FallbackSegmenter seg;
  const std::vector<float> none;
  const std::vector<std::uint8_t> valid;
  std::vector<std::uint8_t> labels;
  const FallbackReport r = seg.segment(none, none, none, valid, labels);
  EXPECT_TRUE(r.input_ok);
  EXPECT_EQ(r.ground + r.nonground + r.invalid, 0U);
  EXPECT_EQ(r.patches_occupied, 0U);
}

TEST(Fallback, AllInvalidPointsGetZeroAndGarbageIsIgnored) {
  const std::size_t n = 1000;
  std::vector<float> x(n, 1e30F), y(n, -7.0F), z(n, std::numeric_limits<float>::quiet_NaN());
  const std::vector<std::uint8_t> valid(n, 0);
  std::vector<std::uint8_t> labels(n, 0xAA);
  FallbackSegmenter seg;
  const FallbackReport r = seg.segment(x, y, z, valid, labels);
  EXPECT_TRUE(r.input_ok);
  EXPECT_EQ(r.invalid, n);
  EXPECT_EQ(r.nonfinite, 0U);  // counted only for points flagged valid
  EXPECT_EQ(r.ground, 0U);
  EXPECT_EQ(r.nonground, 0U);
  for (const std::uint8_t l : labels) ASSERT_EQ(l, 0);
}

TEST(Fallback, SizeMismatchWritesNothing) {
  FallbackSegmenter seg(FallbackConfig{}, 100);
  std::vector<float> x(10, 1.0F), y(10, 1.0F), z(10, -1.7F), z9(9, -1.7F);
  std::vector<std::uint8_t> valid(10, 1), labels(10, 0xAA);
  EXPECT_FALSE(seg.segment(x, y, z9, valid, labels).input_ok);
  for (const std::uint8_t l : labels) EXPECT_EQ(l, 0xAA);
  std::vector<float> big(101, 1.0F);
  std::vector<std::uint8_t> bv(101, 1), bl(101, 0xAA);
  EXPECT_FALSE(seg.segment(big, big, big, bv, bl).input_ok);
  for (const std::uint8_t l : bl) EXPECT_EQ(l, 0xAA);
}

Scene flat_with_boxes() {
  Scene s;
  s.ground = [](float, float) { return -1.73F; };
  s.max_slope = 0.01F;
  s.boxes = {
      {8.0F, 12.0F, -1.0F, 1.0F, -1.73F, -0.2F},    // car-sized block ahead
      {-15.0F, -10.0F, 3.0F, 5.0F, -1.73F, 0.5F},   // van behind, left
      {20.0F, 22.0F, -6.0F, -4.0F, -1.73F, -1.2F},  // 0.5 m rock
      {5.0F, 5.5F, -5.0F, -4.5F, -1.73F, -1.33F},   // 0.4 m stone, near
  };
  return s;
}

TEST(Fallback, InvalidPointsAreUntouchedAndDoNotInfluence) {
  const Cast c = pitseg::test::cast(flat_with_boxes(), spinning());
  FallbackSegmenter seg;
  std::vector<std::uint8_t> ref(c.scan.size());
  seg.segment(c.scan.x, c.scan.y, c.scan.z, c.scan.valid, ref);

  // Interleave invalid points with absurd coordinates; the valid points' labels must not change.
  Scan s;
  std::vector<std::size_t> where;
  for (std::size_t i = 0; i < c.scan.size(); ++i) {
    where.push_back(s.x.size());
    s.x.push_back(c.scan.x[i]);
    s.y.push_back(c.scan.y[i]);
    s.z.push_back(c.scan.z[i]);
    s.valid.push_back(c.scan.valid[i]);
    if (i % 7 == 0) {
      s.x.push_back(3.0F);
      s.y.push_back(0.5F);
      s.z.push_back(i % 14 == 0 ? 40.0F : -30.0F);
      s.valid.push_back(0);
    }
  }
  std::vector<std::uint8_t> labels(s.x.size(), 0xAA);
  const FallbackReport r = seg.segment(s.x, s.y, s.z, s.valid, labels);
  for (std::size_t i = 0; i < c.scan.size(); ++i) ASSERT_EQ(labels[where[i]], ref[i]) << i;
  std::size_t zeros = 0;
  for (std::size_t i = 0; i < s.x.size(); ++i) {
    if (s.valid[i] == 0) {
      ASSERT_EQ(labels[i], 0);
      ++zeros;
    }
  }
  EXPECT_EQ(r.invalid, zeros);
}

TEST(Fallback, NonFiniteValidPointsAreLabelledInvalid) {
  Cast c = pitseg::test::cast(flat_with_boxes(), spinning());
  const float nan = std::numeric_limits<float>::quiet_NaN();
  const float inf = std::numeric_limits<float>::infinity();
  std::size_t poisoned = 0;
  for (std::size_t i = 0; i < c.scan.size(); i += 97) {
    if (c.scan.valid[i] == 0) continue;
    (i % 3 == 0 ? c.scan.x[i] : i % 3 == 1 ? c.scan.y[i] : c.scan.z[i]) = i % 2 ? nan : inf;
    ++poisoned;
  }
  ASSERT_GT(poisoned, 100U);
  FallbackSegmenter seg;
  std::vector<std::uint8_t> labels(c.scan.size(), 0xAA);
  const FallbackReport r = seg.segment(c.scan.x, c.scan.y, c.scan.z, c.scan.valid, labels);
  EXPECT_EQ(r.nonfinite, poisoned);
  std::size_t ground = 0;
  for (std::size_t i = 0; i < labels.size(); ++i) {
    const bool finite = std::isfinite(c.scan.x[i]) && std::isfinite(c.scan.y[i]) &&
                        std::isfinite(c.scan.z[i]);
    if (c.scan.valid[i] == 0 || !finite) {
      ASSERT_EQ(labels[i], 0) << i;
    } else {
      ASSERT_TRUE(labels[i] == 1 || labels[i] == 2) << i;  // class only: no 0x40, no 0x80
      ground += labels[i] == 1 ? 1U : 0U;
    }
  }
  EXPECT_EQ(r.ground, ground);
  EXPECT_GT(r.ground, 50'000U);
}

TEST(Fallback, OwnVehicleAndFarPointsAreNonGround) {
  std::vector<float> x = {1.0F, 0.0F, 200.0F, -160.0F}, y = {0.5F, -2.0F, 0.0F, 10.0F};
  std::vector<float> z = {-1.73F, -1.73F, -1.73F, -1.73F};
  std::vector<std::uint8_t> valid(4, 1), labels(4, 0);
  FallbackSegmenter seg;
  const FallbackReport r = seg.segment(x, y, z, valid, labels);
  EXPECT_EQ(r.out_of_range, 4U);
  for (const std::uint8_t l : labels) EXPECT_EQ(l, 2);
}

TEST(Fallback, IsDeterministicAndStateless) {
  const Cast a = pitseg::test::cast(flat_with_boxes(), spinning());
  const Cast b = pitseg::test::cast(pitseg::test::berm_road(1.73F), spinning());
  FallbackSegmenter seg;
  std::vector<std::uint8_t> first(a.scan.size()), again(a.scan.size()), other(b.scan.size());
  const FallbackReport r1 = seg.segment(a.scan.x, a.scan.y, a.scan.z, a.scan.valid, first);
  seg.segment(b.scan.x, b.scan.y, b.scan.z, b.scan.valid, other);  // something else in between
  const FallbackReport r2 = seg.segment(a.scan.x, a.scan.y, a.scan.z, a.scan.valid, again);
  EXPECT_EQ(first, again);
  EXPECT_EQ(r1.ground, r2.ground);
  EXPECT_EQ(r1.patches_ground, r2.patches_ground);
  EXPECT_EQ(r1.patches_steep, r2.patches_steep);
}

// The fallback's labels for points of an M1 3.5 m up (level frame), all valid.
std::vector<std::uint8_t> segment_m1(const std::vector<float>& x, const std::vector<float>& y,
                                     const std::vector<float>& z) {
  std::vector<std::uint8_t> valid(x.size(), 1), labels(x.size(), 0);
  FallbackConfig cfg;
  cfg.sensor_height = 3.5F;
  FallbackSegmenter seg(cfg);
  (void)seg.segment(x, y, z, valid, labels);
  return labels;
}

// The level frame of an M1 3.5 m up on a truck climbing an 8 % grade: the road seen 8-30 m ahead,
// from 6 m right to y_left, on a 0.25 m grid (the hood hides it nearer).
void add_climbing_road(std::vector<float>& x, std::vector<float>& y, std::vector<float>& z, float y_left) {
  for (float gx = 8.0F; gx <= 30.0F; gx += 0.25F) {
    for (float gy = -6.0F; gy <= y_left; gy += 0.25F) {
      x.push_back(gx);
      y.push_back(gy);
      z.push_back(-3.5F + 0.08F * gx);
    }
  }
}

TEST(Fallback, DustStreakBesideAHiddenNearPatchDoesNotRejectTheRoadBeyond) {
  // Level frame of an M1 3.5 m up on a truck climbing an 8 % grade. The hood hides the ground
  // out to 8 m straight ahead, so the nearest ring's patch there is empty. In the patch beside
  // it a streak of dust hangs low along one arc: a line fit whose tilt is borrowed (it rises
  // 0.7 m along the arc). It must not be the reference that the road beyond is compared with:
  // carried sideways it puts the ground a metre low, and the climbing road 8-12 m out would be
  // "elevated" above it.
  std::vector<float> x, y, z;
  add_climbing_road(x, y, z, 6.0F);
  const std::size_t road = x.size();
  constexpr float kDeg = std::numbers::pi_v<float> / 180.0F;
  for (int k = 0; k < 40; ++k) {  // the dust streak: range 7.3 m, azimuth 25..42 degrees
    const float az = (25.0F + 17.0F * static_cast<float>(k) / 39.0F) * kDeg;
    x.push_back(7.3F * std::cos(az));
    y.push_back(7.3F * std::sin(az));
    z.push_back(-2.9F + 0.7F * static_cast<float>(k) / 39.0F);
  }
  const std::vector<std::uint8_t> labels = segment_m1(x, y, z);
  std::size_t near = 0, near_ground = 0, all_ground = 0;
  for (std::size_t i = 0; i < road; ++i) {
    all_ground += labels[i] == 1 ? 1U : 0U;
    const float r = std::hypot(x[i], y[i]);
    if (r < 12.4F && std::atan2(y[i], x[i]) < 22.5F * kDeg && y[i] >= 0.0F) {
      ++near;
      near_ground += labels[i] == 1 ? 1U : 0U;
    }
  }
  ASSERT_GT(near, 100U);
  EXPECT_GE(static_cast<double>(near_ground), 0.99 * static_cast<double>(near));
  EXPECT_GE(static_cast<double>(all_ground), 0.99 * static_cast<double>(road));
}

TEST(Fallback, ASteepPlaneOfAFewLowPointsIsNotContinuedToTheRoadBeyond) {
  // Level frame of an M1 3.5 m up on a truck climbing an 8 % grade; the hood hides the ground
  // out to 8 m straight ahead. In the nearest ring beside it a vehicle stands, and all the ground
  // seen there is a few points at its foot that fall away at 16 degrees (accepted as ground: under
  // max_ground_slope, but steeper than any road). Continued at max_grade, carried and then
  // extrapolated, that plane puts the ground 0.8 m low under the climbing road 8-12 m out, which
  // would read as an object.
  std::vector<float> x, y, z;
  add_climbing_road(x, y, z, 8.0F);
  const std::size_t road = x.size();
  constexpr float kDeg = std::numbers::pi_v<float> / 180.0F;
  const float tilt = std::tan(16.0F * kDeg);
  for (int k = 0; k < 36; ++k) {  // the low points: range 6.0-7.3 m, azimuth 26..41 degrees
    const float az = (26.0F + 15.0F * static_cast<float>(k % 6) / 5.0F) * kDeg;
    const float r = 6.0F + 1.3F * static_cast<float>(k / 6) / 5.0F;
    x.push_back(r * std::cos(az));
    y.push_back(r * std::sin(az));
    z.push_back(-3.0F - tilt * (r - 6.0F));
  }
  for (int k = 0; k < 300; ++k) {  // the vehicle's side at 5.5 m, 0.5-3 m above its foot
    const float az = (26.0F + 15.0F * static_cast<float>(k % 15) / 14.0F) * kDeg;
    x.push_back(5.5F * std::cos(az));
    y.push_back(5.5F * std::sin(az));
    z.push_back(-2.5F + 2.5F * static_cast<float>(k / 15) / 19.0F);
  }
  const std::vector<std::uint8_t> labels = segment_m1(x, y, z);
  std::size_t beyond = 0, beyond_ground = 0, all_ground = 0;
  for (std::size_t i = 0; i < road; ++i) {
    all_ground += labels[i] == 1 ? 1U : 0U;
    const float r = std::hypot(x[i], y[i]), az = std::atan2(y[i], x[i]);
    if (r < 12.4F && az > 22.5F * kDeg && az < 45.0F * kDeg) {
      ++beyond;
      beyond_ground += labels[i] == 1 ? 1U : 0U;
    }
  }
  ASSERT_GT(beyond, 100U);
  EXPECT_GE(static_cast<double>(beyond_ground), 0.99 * static_cast<double>(beyond)) << beyond_ground << " of " << beyond;
  EXPECT_GE(static_cast<double>(all_ground), 0.99 * static_cast<double>(road));
}

// --- synthetic scenes with known answers ---------------------------------------------------

TEST(FallbackScene, FlatPlaneWithBoxes) {
  const Scene scene = flat_with_boxes();
  const Result r = run_scene(scene, spinning(), 1.73F);
  print("flat + boxes (spinning)", r.score);
  EXPECT_GE(r.score.recall(), 0.999);
  EXPECT_LE(r.score.r_fp(), 0.002);  // box points 0.25 m or more above the ground
  EXPECT_EQ(ground_share_above(r, scene, 0.5F), 0.0);
  EXPECT_GT(r.score.tn, 1500U);
}

// Rocks 0.3-0.4 m tall on a smooth road, seen with 2 cm range noise: the patches' own spread is
// a few centimetres, so their band narrows (band_k) and keeps the rocks' faces from 0.09 m up out
// of the ground; the fixed 0.15 m band (band_k 0, Patchwork's) takes them in. The road stays
// ground either way.
TEST(FallbackScene, ANarrowBandOnASmoothRoadKeepsTheLowPartOfRocksOut) {
  Scene scene;
  scene.ground = [](float, float) { return -1.73F; };
  scene.max_slope = 0.01F;
  for (int k = 0; k < 12; ++k) {
    const float x = 6.0F + 2.5F * static_cast<float>(k), y = (k % 2 == 0 ? -1.0F : 1.0F) * (2.0F + 0.3F * static_cast<float>(k % 5));
    scene.boxes.push_back({x, x + 0.6F, y, y + 0.6F, -1.73F, -1.73F + (k % 3 == 0 ? 0.4F : 0.3F)});
  }
  scene.box_ignore_height = 0.0F;
  const Cast c = pitseg::test::cast(scene, spinning());
  auto low_faces_ground = [&](float band_k, double& road_recall) {
    FallbackConfig cfg;
    cfg.band_k = band_k;
    FallbackSegmenter seg(cfg);
    std::vector<std::uint8_t> labels(c.scan.size());
    seg.segment(c.scan.x, c.scan.y, c.scan.z, c.scan.valid, labels);
    std::size_t low = 0, low_ground = 0, road = 0, road_ground = 0;
    for (std::size_t i = 0; i < c.scan.size(); ++i) {
      const float h = c.scan.z[i] + 1.73F;
      if (c.truth[i] == 2 && h > 0.09F && h < 0.15F) {
        ++low;
        low_ground += labels[i] == 1 ? 1U : 0U;
      }
      if (c.truth[i] == 1) {
        ++road;
        road_ground += labels[i] == 1 ? 1U : 0U;
      }
    }
    EXPECT_GT(low, 50U);
    road_recall = static_cast<double>(road_ground) / static_cast<double>(std::max<std::size_t>(road, 1));
    return static_cast<double>(low_ground) / static_cast<double>(std::max<std::size_t>(low, 1));
  };
  double recall_narrow = 0.0, recall_fixed = 0.0;
  const double narrow = low_faces_ground(FallbackConfig{}.band_k, recall_narrow);
  const double fixed = low_faces_ground(0.0F, recall_fixed);
  std::printf("rock faces 0.09-0.15 m up labelled ground: band_k %.1f %.1f %%, fixed band %.1f %%; road recall %.3f / %.3f %%\n",
              static_cast<double>(FallbackConfig{}.band_k), 100.0 * narrow, 100.0 * fixed, 100.0 * recall_narrow,
              100.0 * recall_fixed);
  EXPECT_LE(narrow, 0.2);
  EXPECT_GE(fixed, 0.9);
  EXPECT_GE(recall_narrow, 0.998);
  EXPECT_GE(recall_fixed, 0.998);
}

Scene ramp(float sensor_height, float grade, float start) {
  Scene s;
  s.ground = [=](float x, float) {
    return -sensor_height + grade * std::max(x - start, 0.0F) - grade * std::max(-x - start, 0.0F);
  };
  s.max_slope = std::fabs(grade) * 1.1F;
  return s;
}

TEST(FallbackScene, EightPercentRampSpinning) {
  // Climbs ahead from x = 10 m, descends behind from x = -10 m; a 3 m block stands on it at 40 m.
  Scene scene = ramp(1.73F, 0.08F, 10.0F);
  scene.boxes = {{40.0F, 45.0F, -2.0F, 2.0F, -1.73F + 0.08F * 30.0F, -1.73F + 0.08F * 35.0F + 3.0F}};
  const Result r = run_scene(scene, spinning(), 1.73F);
  print("8 % ramp (spinning)", r.score);
  EXPECT_GE(r.score.recall(), 0.995);
  EXPECT_EQ(r.score.fp, 0U);
}

TEST(FallbackScene, EightPercentRampM1UpAndDown) {
  for (const float grade : {0.08F, -0.08F}) {
    Scene scene = ramp(3.5F, grade, 20.0F);
    if (grade > 0.0F) {  // a haul truck on the climb
      const float z0 = -3.5F + grade * 30.0F;
      scene.boxes = {{50.0F, 58.0F, -3.0F, 3.0F, z0, z0 + 5.0F}};
    }
    const Result r = run_scene(scene, pitseg::test::m1_pattern(), 3.5F);
    print(grade > 0.0F ? "8 % climb (M1)" : "8 % descent (M1)", r.score);
    EXPECT_GE(r.score.recall(), 0.999) << grade;
    EXPECT_EQ(r.score.fp, 0U) << grade;
  }
}

TEST(FallbackScene, TiltedPlaneWithinLimits) {
  // 5 % pitch and 4 % crossfall: the whole ground is one tilted plane (6.4 %, 3.7°).
  for (const float h : {1.73F, 3.5F}) {
    Scene scene;
    scene.ground = [=](float x, float y) { return -h + 0.05F * x + 0.04F * y; };
    scene.max_slope = 0.07F;
    const Result r = run_scene(scene, h < 2.0F ? spinning() : pitseg::test::m1_pattern(), h);
    print(h < 2.0F ? "tilted plane (spinning)" : "tilted plane (M1)", r.score);
    EXPECT_GE(r.score.recall(), 0.999) << h;
  }
}

TEST(FallbackScene, RoadBetweenBerms) {
  struct Case {
    const char* name;
    float h, half_width, berm_h, slope_deg;
    bool m1;
    double min_recall, max_r_fp, max_above_half_m;
  };
  // Measured with the defaults; the lowest 0.25 m of each face is not scored. What remains wrong
  // is the 0.25-0.5 m band of the faces in patches shared with the road.
  const Case cases[] = {
      {"berm 1.5 m / 35° (spinning)", 1.73F, 6.0F, 1.5F, 35.0F, false, 0.995, 0.015, 0.0},
      {"berm 1.5 m / 35° (M1)", 3.5F, 6.0F, 1.5F, 35.0F, true, 0.995, 0.04, 0.02},
      {"berm 1.2 m / 33° (M1)", 3.5F, 6.0F, 1.2F, 33.0F, true, 0.995, 0.06, 0.04},
      {"berm 2.0 m / 40° (M1)", 3.5F, 8.0F, 2.0F, 40.0F, true, 0.995, 0.06, 0.01},
  };
  for (const Case& c : cases) {
    const Scene scene = pitseg::test::berm_road(c.h, c.half_width, c.berm_h, c.slope_deg);
    const Result r =
        run_scene(scene, c.m1 ? pitseg::test::m1_pattern() : spinning(), c.h);
    print(c.name, r.score);
    const double above = ground_share_above(r, scene, 0.5F);
    std::printf("%-28s berm points > 0.5 m labelled ground: %.2f %%\n", "", 100.0 * above);
    EXPECT_GE(r.score.recall(), c.min_recall) << c.name;
    EXPECT_LE(r.score.r_fp(), c.max_r_fp) << c.name;
    EXPECT_LE(above, c.max_above_half_m) << c.name;
  }
}

TEST(FallbackScene, MineHaulRoadM1) {
  const Scene scene = pitseg::test::mine_scene(3.5F);
  const Result r = run_scene(scene, pitseg::test::m1_pattern(), 3.5F);
  print("mine haul road (M1)", r.score);
  const double above = ground_share_above(r, scene, 1.0F);
  std::printf("%-28s points > 1 m labelled ground: %.2f %%\n", "", 100.0 * above);
  EXPECT_GE(r.score.recall(), 0.995);
  EXPECT_GE(r.score.precision(), 0.95);
  EXPECT_LE(above, 0.001);  // trucks, walls, berm crests
}

// --- real scans against measured floors ----------------------------------------------------

struct Labelled {
  Scan scan;
  std::vector<std::uint16_t> classes;
};

Labelled load(const std::string& stem) {
  Labelled l;
  l.scan = pitseg::test::read_kitti_bin(kData + "/" + stem + ".bin");
  l.classes = pitseg::test::read_semantic_labels(kData + "/" + stem + ".label");
  EXPECT_EQ(l.scan.size(), l.classes.size());
  return l;
}

// Floors are the defaults' measured values minus 1 point (F1, precision, recall) and plus 1 point
// (R_FP): a regression of more than a point fails.
struct Floor {
  double f1, precision, recall, max_r_fp;
};

void expect_floor(const char* what, const Score& s, const Floor& f) {
  print(what, s);
  EXPECT_GE(100.0 * s.f1(), f.f1) << what;
  EXPECT_GE(100.0 * s.precision(), f.precision) << what;
  EXPECT_GE(100.0 * s.recall(), f.recall) << what;
  EXPECT_LE(100.0 * s.r_fp(), f.max_r_fp) << what;
}

TEST(FallbackData, SemanticKittiBothProtocols) {
  const Labelled l = load("kitti/semantickitti_sample/000056");
  FallbackConfig cfg;
  cfg.sensor_height = 1.73F;
  FallbackSegmenter seg(cfg);
  std::vector<std::uint8_t> labels(l.scan.size());
  seg.segment(l.scan.x, l.scan.y, l.scan.z, l.scan.valid, labels);
  expect_floor("SemanticKITTI Patchwork", score(l.scan, l.classes, labels, Protocol::kPatchworkRepo),
               {91.08, 96.76, 86.03, 3.92});
  expect_floor("SemanticKITTI Patchwork++", score(l.scan, l.classes, labels, Protocol::kPatchworkPP),
               {94.99, 96.74, 93.31, 7.65});
}

TEST(FallbackData, Rellis3dOffRoad) {
  const Labelled l = load("offroad/rellis3d_frame_000001/000001");
  FallbackConfig cfg;
  cfg.sensor_height = 1.3F;  // tests/data/offroad/README.md
  FallbackSegmenter seg(cfg);
  std::vector<std::uint8_t> labels(l.scan.size());
  const FallbackReport r = seg.segment(l.scan.x, l.scan.y, l.scan.z, l.scan.valid, labels);
  EXPECT_EQ(r.invalid, 52'517U);  // the (0,0,0) no-return points
  expect_floor("RELLIS-3D", score(l.scan, l.classes, labels, Protocol::kRellis), {92.84, 89.68, 96.23, 19.17});
}

// A range limit cuts whole rings and changes no label inside them: a patch is judged against the
// rings inside it and its own ring only. Checked on a real scan at every zone edge and between.
TEST(FallbackData, RangeLimitKeepsEveryLabelInsideItsReach) {
  for (const char* stem : {"kitti/semantickitti_sample/000056", "offroad/rellis3d_frame_000001/000001"}) {
    const Labelled l = load(stem);
    FallbackSegmenter seg;
    std::vector<std::uint8_t> full(l.scan.size()), cut(l.scan.size());
    const FallbackReport rf = seg.segment(l.scan.x, l.scan.y, l.scan.z, l.scan.valid, full);
    EXPECT_EQ(rf.beyond_limit, 0U);
    for (const float limit : {0.0F, 5.0F, 12.4F, 20.0F, 41.4F, 60.0F, 149.0F}) {
      const float reach = seg.reach(limit);
      EXPECT_GT(reach, limit);
      const FallbackReport rc = seg.segment(l.scan.x, l.scan.y, l.scan.z, l.scan.valid, cut, limit);
      std::uint32_t inside = 0, beyond = 0, differ = 0;
      for (std::size_t i = 0; i < l.scan.size(); ++i) {
        if (l.scan.valid[i] == 0) continue;
        const float r = std::hypot(l.scan.x[i], l.scan.y[i]);
        if (r >= seg.config().max_range) {
          EXPECT_EQ(cut[i], 2);  // out of range: non-ground, limit or not
        } else if (r < reach) {
          ++inside;
          differ += cut[i] != full[i] ? 1U : 0U;
        } else {
          ++beyond;
          EXPECT_EQ(cut[i], 0) << stem << " limit " << limit << " point " << i;
        }
      }
      EXPECT_EQ(differ, 0U) << stem << " limit " << limit;
      EXPECT_EQ(rc.beyond_limit, beyond) << stem << " limit " << limit;
      EXPECT_EQ(rc.ground + rc.nonground + rc.invalid + rc.beyond_limit, l.scan.size());
      if (limit >= 12.4F) {
        EXPECT_GT(inside, 1000U) << stem << " limit " << limit;
      }
    }
    EXPECT_EQ(seg.reach(1000.0F), seg.config().max_range);
  }
}

// --- allocation count ----------------------------------------------------------------------

TEST(FallbackAllocation, SegmentAllocatesNothingAfterConstruction) {
  const Labelled l = load("kitti/semantickitti_sample/000056");
  const Cast m1 = pitseg::test::cast(pitseg::test::mine_scene(3.5F), pitseg::test::m1_pattern());
  FallbackSegmenter seg;
  std::vector<std::uint8_t> labels(l.scan.size()), m1_labels(m1.scan.size());
  seg.segment(l.scan.x, l.scan.y, l.scan.z, l.scan.valid, labels);  // warm-up
  g_allocations = 0;
  g_counting = true;
  for (int i = 0; i < 3; ++i) {
    seg.segment(l.scan.x, l.scan.y, l.scan.z, l.scan.valid, labels);
    seg.segment(m1.scan.x, m1.scan.y, m1.scan.z, m1.scan.valid, m1_labels);
  }
  g_counting = false;
  EXPECT_EQ(g_allocations.load(), 0U);
  // The counter works: a vector allocation is seen.
  g_counting = true;
  std::vector<int>* v = new std::vector<int>(10);
  g_counting = false;
  delete v;
  EXPECT_EQ(g_allocations.load(), 2U);
}

}  // namespace
