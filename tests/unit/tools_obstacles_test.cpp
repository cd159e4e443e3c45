// pitseg eval's obstacle table: the truth's object points grouped per frame, judged by whether
// most of each obstacle's points were labelled other than ground.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <string>
#include <vector>

#include "common/obstacles.hpp"

namespace pitseg::tools {
namespace {

constexpr std::uint16_t kRoad = 1, kTruck = 8, kCone = 11, kRock = 13;

// One frame's points, truth, prediction and semantics, built object by object.
struct Scene {
  std::vector<float> x, y, z;
  std::vector<std::uint8_t> truth, pred;
  std::vector<std::uint16_t> sem;
  // n points on a vertical line at (px, py) from z0 to z0 + height; the first `ground` of them
  // (the lowest) predicted ground, the rest non-ground.
  void column(float px, float py, float z0, float height, int n, int ground, std::uint16_t s,
              std::uint8_t truth_class = 2) {
    for (int k = 0; k < n; ++k) {
      x.push_back(px + 0.01F * static_cast<float>(k % 3));
      y.push_back(py);
      z.push_back(z0 + height * static_cast<float>(k) / static_cast<float>(n - 1));
      truth.push_back(truth_class);
      pred.push_back(k < ground ? 1 : 2);
      sem.push_back(s);
    }
  }
  [[nodiscard]] core::FrameView view() const {
    core::FrameView v;
    v.x = x;
    v.y = y;
    v.z = z;
    return v;
  }
};

ObstacleOptions options_with_classes() {
  ObstacleOptions o;
  o.is_obstacle = obstacle_classes({});  // no names: DESIGN.md's ids 8 ... 14
  return o;
}

TEST(Obstacles, EachObstacleIsJudgedOnItsOwnPoints) {
  Scene s;
  s.column(10.0F, 0.0F, -1.8F, 0.7F, 20, 0, kCone);    // a cone, all non-ground: held
  s.column(10.0F, 3.0F, -1.8F, 0.7F, 20, 12, kCone);   // a cone 3 m away, 12 of 20 ground: a miss
  s.column(15.0F, -2.0F, -1.8F, 0.5F, 30, 10, kRock);  // a rock, its lowest third ground: held
  s.column(20.0F, 4.0F, -1.8F, 0.2F, 15, 15, kRock);   // a low rock, all ground: lower, not judged
  s.column(60.0F, 0.0F, -1.8F, 2.0F, 5, 5, kTruck);    // a truck's glimpse, 5 returns: not counted
  s.column(12.0F, 0.0F, -1.8F, 0.0F, 40, 40, kRoad, 1);  // the road: not an obstacle
  s.column(10.0F, 6.0F, -1.8F, 0.7F, 20, 20, kCone, 3);  // a cone in the ignore class: left out
  ObstacleScorer scorer(options_with_classes());
  ObstacleTally t;
  scorer.score(7, s.view(), s.truth, s.pred, s.sem, t);

  EXPECT_TRUE(t.scored);
  const ObstacleClassTally& cone = t.by_class[kCone];
  EXPECT_EQ(cone.judged, 2U);
  EXPECT_EQ(cone.held, 1U);
  EXPECT_EQ(cone.points, 40U);
  EXPECT_EQ(cone.nonground, 28U);
  const ObstacleClassTally& rock = t.by_class[kRock];
  EXPECT_EQ(rock.judged, 1U);
  EXPECT_EQ(rock.held, 1U);
  EXPECT_EQ(rock.low, 1U);
  EXPECT_EQ(rock.low_held, 0U);
  EXPECT_EQ(t.by_class[kTruck].judged + t.by_class[kTruck].low, 0U);
  EXPECT_EQ(t.by_class[kRoad].judged + t.by_class[kRoad].low, 0U);
  EXPECT_EQ(t.total().judged, 3U);
  EXPECT_EQ(t.total().held, 2U);

  ASSERT_EQ(t.misses.size(), 1U);
  const ObstacleMiss& m = t.misses[0];
  EXPECT_EQ(m.frame, 7U);
  EXPECT_EQ(m.semantic, kCone);
  EXPECT_EQ(m.points, 20U);
  EXPECT_FLOAT_EQ(m.nonground_share, 0.4F);
  EXPECT_NEAR(m.height_m, 0.7F, 1e-4F);
  EXPECT_NEAR(m.y, 3.0F, 1e-4F);
  EXPECT_NEAR(m.range_m, std::hypot(10.0F, 3.0F, 1.1F), 0.05F);  // its top is nearest
}

TEST(Obstacles, ExactlyHalfNonGroundIsAMissAndTallies) {
  // "Most of its points": 10 of 20 is not most. The tally adds up over frames.
  Scene s;
  s.column(10.0F, 0.0F, -1.8F, 0.7F, 20, 10, kCone);
  ObstacleScorer scorer(options_with_classes());
  ObstacleTally t;
  scorer.score(1, s.view(), s.truth, s.pred, s.sem, t);
  scorer.score(2, s.view(), s.truth, s.pred, s.sem, t);
  EXPECT_EQ(t.by_class[kCone].judged, 2U);
  EXPECT_EQ(t.by_class[kCone].held, 0U);
  ASSERT_EQ(t.misses.size(), 2U);
  EXPECT_EQ(t.misses[1].frame, 2U);
}

TEST(Obstacles, OneObjectsPointsLinkAcrossTouchingVoxelsButTwoClassesStayApart) {
  Scene s;
  // A truck's box 3 m long sampled every 0.25 m: one obstacle, not twelve.
  for (int k = 0; k < 12; ++k) s.column(20.0F + 0.25F * static_cast<float>(k), 0.0F, -1.0F, 2.0F, 10, 0, kTruck);
  // A rock against its side, of its own class: a second obstacle.
  s.column(23.1F, 0.0F, -1.8F, 0.6F, 12, 0, kRock);
  ObstacleScorer scorer(options_with_classes());
  ObstacleTally t;
  scorer.score(0, s.view(), s.truth, s.pred, s.sem, t);
  EXPECT_EQ(t.by_class[kTruck].judged, 1U);
  EXPECT_EQ(t.by_class[kTruck].points, 120U);
  EXPECT_EQ(t.by_class[kRock].judged, 1U);
}

TEST(Obstacles, EveryReturnCountsWithNoMinimumAndFineVoxelsReachFar) {
  // min_points 0: each obstacle is judged, and a voxel joined to another is no obstacle of its own.
  Scene s;
  for (int k = 0; k < 12; ++k) s.column(20.0F + 0.25F * static_cast<float>(k), 0.0F, -1.0F, 2.0F, 10, 0, kTruck);
  ObstacleOptions o = options_with_classes();
  o.min_points = 0;
  ObstacleTally t;
  ObstacleScorer(o).score(0, s.view(), s.truth, s.pred, s.sem, t);
  EXPECT_EQ(t.by_class[kTruck].judged, 1U);
  EXPECT_EQ(t.total().judged + t.total().low, 1U);
  // 0.1 m voxels: a cone 6.5 km out, where the 16-bit cells would wrap onto the near cone's, is
  // beyond the reach (32,000 cells, 3.2 km) and left out. The count alone cannot tell that from
  // the two merged into one obstacle (the wrap the reach prevents); the options are kept.
  Scene far;
  far.column(10.0F, 0.0F, -1.8F, 0.7F, 20, 0, kCone);
  far.column(10.0F + 6553.6F, 0.0F, -1.8F, 0.7F, 20, 0, kCone);
  ObstacleOptions fine = options_with_classes();
  fine.link_m = 0.1F;
  ObstacleTally tf;
  ObstacleScorer(fine).score(0, far.view(), far.truth, far.pred, far.sem, tf);
  EXPECT_EQ(tf.by_class[kCone].judged, 1U);  // the far one lies beyond 3.2 km: not an obstacle seen
  EXPECT_EQ(tf.options.link_m, 0.1F);
}

TEST(Obstacles, HeightIsAlongTheVehiclesUp) {
  // A flat slab 1 m long and 0.2 m tall, seen by a lidar pitched 10° down: in the lidar's own
  // frame its points span 0.2·cos 10° + 1.0·sin 10° = 0.37 m of z. Along the vehicle's up it is
  // 0.2 m, under the judged height.
  const float p = 10.0F * 3.14159265F / 180.0F;
  Scene s;
  for (int k = 0; k <= 10; ++k) {
    for (int h = 0; h <= 2; ++h) {
      // vehicle frame (u forward, w up) -> lidar frame: rotate by the pitch
      const float u = 10.0F + 0.1F * static_cast<float>(k), w = -1.8F + 0.1F * static_cast<float>(h);
      s.x.push_back(u * std::cos(p) - w * std::sin(p));
      s.y.push_back(0.0F);
      s.z.push_back(u * std::sin(p) + w * std::cos(p));
      s.truth.push_back(2);
      s.pred.push_back(1);
      s.sem.push_back(kRock);
    }
  }
  ObstacleOptions level = options_with_classes();
  ObstacleTally in_lidar_z;
  ObstacleScorer(level).score(0, s.view(), s.truth, s.pred, s.sem, in_lidar_z);
  EXPECT_EQ(in_lidar_z.by_class[kRock].judged, 1U);

  ObstacleOptions mounted = options_with_classes();
  mounted.up = {-std::sin(p), 0.0F, std::cos(p)};  // the vehicle's up in the lidar frame
  ObstacleTally along_up;
  ObstacleScorer(mounted).score(0, s.view(), s.truth, s.pred, s.sem, along_up);
  EXPECT_EQ(along_up.by_class[kRock].judged, 0U);
  EXPECT_EQ(along_up.by_class[kRock].low, 1U);
}

TEST(Obstacles, ClassesByTheTruthsNamesElseByDesignIds) {
  std::vector<std::string> names(16);
  names[3] = "bench_floor";
  names[5] = "rock";   // a truth that numbers its classes otherwise
  names[9] = "berm";
  const auto by_name = obstacle_classes(names);
  EXPECT_TRUE(by_name[5]);
  EXPECT_FALSE(by_name[9]);
  EXPECT_FALSE(by_name[13]);
  const auto by_id = obstacle_classes({});
  for (std::size_t id = 0; id < by_id.size(); ++id) EXPECT_EQ(by_id[id], id >= 8 && id <= 14) << id;
}

}  // namespace
}  // namespace pitseg::tools
