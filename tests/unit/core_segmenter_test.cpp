// The whole core on an analytic haul road: correct labels with good nav, registration undoing a
// biased nav, and every fallback reason.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <tuple>

#include "pitseg/core/labels.hpp"
#include "pitseg/core/segmenter.hpp"
#include "support/synthetic_world.hpp"

namespace pitseg::core {
namespace {

constexpr std::int64_t kT = 1'700'000'000'000'000;

struct Scene {
  test::Road road;
  test::MemoryTiles store;
  MapMetadata meta;
  Rig rig;
  Frame frame;
  std::vector<std::uint8_t> truth, in_road, labels;
  Eigen::Isometry3d true_vehicle;

  explicit Scene(double x0 = 20.0, double map_x1 = 200.0, double box_x = 55.0,
                 double lidar_pitch_deg = 10.0, double grade = test::Road{}.grade) {
    road.grade = grade;
    meta = test::build_map(road, store, -80, map_x1, -30, 29.9, 0.5F, 64);
    rig.vehicle_from_lidar.linear() = rotation_from_rpy_deg(0.0, lidar_pitch_deg, 0.0);
    rig.vehicle_from_lidar.translation() = Eigen::Vector3d(4.0, 0.0, 3.5);
    true_vehicle = test::road_pose(road, x0, 1.0);
    test::make_frame(road, true_vehicle * rig.vehicle_from_lidar, frame, truth, in_road, box_x);
    frame.meta.stamp_utc_us = kT;
    labels.assign(frame.size(), 0);
  }
  PoseBuffer nav(const Eigen::Isometry3d& pose, NavFix fix = NavFix::kRtkFixed) const {
    PoseBuffer b;
    for (int k = -4; k <= 8; ++k) {
      PoseSample s = test::sample_at(pose, kT + k * 50'000);
      s.fix = fix;
      b.push(s);
    }
    return b;
  }
  struct Score {
    double rtp = 0, rfp = 0;
    std::size_t ground = 0, nonground = 0;
  };
  Score score(bool road_only) const {
    std::size_t tp = 0, fn = 0, fp = 0, tn = 0;
    for (std::size_t i = 0; i < truth.size(); ++i) {
      if (truth[i] == 0 || (road_only && in_road[i] == 0)) continue;
      const bool pred_ground = label_class(labels[i]) == LabelClass::kGround;
      if (truth[i] == 1) (pred_ground ? tp : fn)++;
      if (truth[i] == 2) (pred_ground ? fp : tn)++;
    }
    Score s;
    s.rtp = double(tp) / double(std::max<std::size_t>(tp + fn, 1));
    s.rfp = double(fp) / double(std::max<std::size_t>(fp + tn, 1));
    s.ground = tp + fn;
    s.nonground = fp + tn;
    return s;
  }
};

PriorMapConfig all_tiles() {
  PriorMapConfig c;
  c.max_loads_per_update = 100;
  return c;
}

TEST(Segmenter, GoodNavLabelsRoadBermAndObstacle) {
  Scene sc;
  PriorMap map(sc.meta, sc.store, all_tiles());
  Segmenter seg(SegmenterConfig{}, sc.rig, &map);
  const PoseBuffer nav = sc.nav(sc.true_vehicle);
  const FrameReport r = seg.segment(sc.frame.view(), nav, sc.labels);
  EXPECT_EQ(r.fallback, FallbackReason::kNone);
  EXPECT_EQ(r.registration.status, RegistrationStatus::kOk) << r.registration.reason;
  EXPECT_NEAR(r.registration.tz, 0.0, 0.02);
  const auto all = sc.score(false);
  const auto road = sc.score(true);
  EXPECT_GT(road.ground, 10000U);
  EXPECT_GT(all.nonground, 1000U);
  EXPECT_GE(road.rtp, 0.999);
  EXPECT_LE(road.rfp, 0.02);
  EXPECT_GE(all.rtp, 0.995);
  EXPECT_LE(all.rfp, 0.02);
  EXPECT_GT(r.in_roi, 10000U);
  EXPECT_FALSE(seg.roi_polygon().empty());
  // Labels carry the ROI bit on road points.
  std::size_t roi_road = 0, road_pts = 0;
  for (std::size_t i = 0; i < sc.truth.size(); ++i) {
    if (sc.truth[i] == 1 && sc.in_road[i] != 0) {
      ++road_pts;
      if (label_in_roi(sc.labels[i])) ++roi_road;
    }
  }
  EXPECT_GT(double(roi_road) / double(road_pts), 0.9);
}

// The road ahead runs on beyond the survey's reach (the map ends 25 m ahead of the truck, a box
// stands 7 m past that edge; the lidar looks far, pitched down 2 degrees only). Points off the map with no mapped ground nearby are judged against
// the ground surface continued along their line of sight, as far as that surface is still
// trusted to tell a max_threshold obstacle from ground; beyond, they stay unclassified.
TEST(Segmenter, RoadBeyondTheMapEdgeIsExtrapolatedAlongTheLineOfSight) {
  constexpr double kEdge = 45.0, kBox = 52.0;
  Scene sc(20.0, kEdge, kBox, 2.0);
  const Eigen::Isometry3d map_from_lidar = sc.true_vehicle * sc.rig.vehicle_from_lidar;
  SegmenterConfig cfg;
  cfg.fallback_min_uncovered = 2.0F;  // never the fallback: this test is about extrapolation
  cfg.continue_sector_deg = 0.0F;     // nor the live scan's continuation (its own test below)
  auto run = [&](const SegmenterConfig& c, FrameReport& r) {
    PriorMap map(sc.meta, sc.store, all_tiles());
    Segmenter seg(c, sc.rig, &map);
    r = seg.segment(sc.frame.view(), sc.nav(sc.true_vehicle), sc.labels);
  };
  struct Tally {
    std::size_t near_road = 0, near_road_ground = 0, near_road_unclassified = 0;
    std::size_t far_road = 0, far_road_classified = 0;
    std::size_t high_ng = 0, high_ng_ground = 0;  // non-ground 0.3 m+ above the road, off the map
    std::size_t box = 0, box_ground = 0;
  };
  auto tally = [&] {
    Tally t;
    for (std::size_t i = 0; i < sc.truth.size(); ++i) {
      if (sc.truth[i] == 0) continue;
      const Eigen::Vector3d p =
          map_from_lidar * Eigen::Vector3d(sc.frame.x()[i], sc.frame.y()[i], sc.frame.z()[i]);
      if (p.x() < kEdge + 5.0) continue;  // on the map or within extrapolate_radius of it
      const LabelClass c = label_class(sc.labels[i]);
      const double h = p.z() - sc.road.road_z(p.x(), p.y());
      if (sc.truth[i] == 1 && sc.in_road[i] != 0) {
        if (p.x() < kEdge + 10.0) {
          ++t.near_road;
          t.near_road_ground += c == LabelClass::kGround ? 1 : 0;
          t.near_road_unclassified += c == LabelClass::kUnclassified ? 1 : 0;
        } else if (p.x() > kEdge + 20.0) {
          ++t.far_road;
          t.far_road_classified += c != LabelClass::kUnclassified ? 1 : 0;
        }
      }
      if (sc.truth[i] == 2 && h > 0.3) {
        ++t.high_ng;
        t.high_ng_ground += c == LabelClass::kGround ? 1 : 0;
        if (std::abs(p.x() - kBox) < 1.05 && std::abs(p.y()) < 1.05) {
          ++t.box;
          t.box_ground += c == LabelClass::kGround ? 1 : 0;
        }
      }
    }
    return t;
  };

  FrameReport r;
  run(cfg, r);
  ASSERT_EQ(r.fallback, FallbackReason::kNone);
  ASSERT_EQ(r.fallback_points, 0U);
  const Tally on = tally();
  ASSERT_GT(on.near_road, 300U);
  ASSERT_GT(on.box, 30U);
  EXPECT_GE(double(on.near_road_ground), 0.99 * double(on.near_road))
      << on.near_road_ground << " of " << on.near_road << " road points 5-10 m past the edge";
  EXPECT_EQ(on.box_ground, 0U) << "of " << on.box << " box points 0.3 m+ above the road";
  EXPECT_EQ(on.high_ng_ground, 0U) << "of " << on.high_ng << " berm/box points 0.3 m+ above the road";
  EXPECT_GT(r.extrapolated, on.near_road_ground);
  const std::uint32_t extrapolated = r.extrapolated;
  // 20 m past the edge the continued surface is no longer trusted: no label either way.
  ASSERT_GT(on.far_road, 50U);
  EXPECT_EQ(on.far_road_classified, 0U) << "of " << on.far_road;

  // Without the line of sight only the nearest-cell extrapolation (4 m) runs: unclassified.
  SegmenterConfig off = cfg;
  off.extrapolate_ray_max = 0.0F;
  run(off, r);
  const Tally without = tally();
  EXPECT_EQ(without.near_road_ground, 0U);
  EXPECT_EQ(without.near_road_unclassified, without.near_road);

  // With fallback_min_unlabelled the map-free segmenter labels what extrapolation left: the far
  // road becomes ground (flagged 0x40), the box does not; what extrapolation labelled stays.
  SegmenterConfig rest = cfg;
  rest.fallback_min_unlabelled = 0.001F;
  run(rest, r);
  ASSERT_EQ(r.fallback, FallbackReason::kNone);
  EXPECT_GT(r.fallback_points, 0U);
  EXPECT_EQ(r.extrapolated, extrapolated);
  const Tally filled = tally();
  std::size_t far_ground_flagged = 0;
  for (std::size_t i = 0; i < sc.truth.size(); ++i) {
    if (label_fallback(sc.labels[i]) && label_class(sc.labels[i]) == LabelClass::kGround) ++far_ground_flagged;
  }
  EXPECT_GE(double(filled.far_road_classified), 0.95 * double(filled.far_road)) << "of " << filled.far_road;
  EXPECT_GT(far_ground_flagged, filled.far_road / 2);
  EXPECT_EQ(filled.box_ground, 0U) << "of " << filled.box << " box points";
  EXPECT_EQ(filled.near_road_ground, on.near_road_ground);
}

// A box 1.5-3.5 m past the map's edge (the lidar pitched 2 degrees only): its points are judged
// against the nearest mapped ground, whose threshold widens with the distance to it, so the box's
// lower face reads ground there. Its body marks its cells, and that lower face joins it as on the
// map (obstacle completion), while the road around it stays ground.
TEST(Segmenter, AnObstacleJustPastTheMapsEdgeTakesItsLowPartAsOnTheMap) {
  constexpr double kEdge = 45.0, kBox = 47.5;
  Scene sc(20.0, kEdge, kBox, 2.0);
  const Eigen::Isometry3d map_from_lidar = sc.true_vehicle * sc.rig.vehicle_from_lidar;
  SegmenterConfig cfg;
  cfg.fallback_min_uncovered = 2.0F;  // never the fallback: this is the nearest-ground extrapolation
  cfg.continue_sector_deg = 0.0F;
  cfg.extrapolate_ray_max = 0.0F;     // nor the line of sight (the box is within 4 m of the map)
  struct Tally {
    std::size_t box = 0, box_ground = 0, road = 0, road_ground = 0;
  };
  auto run = [&](const SegmenterConfig& c) {
    PriorMap map(sc.meta, sc.store, all_tiles());
    Segmenter seg(c, sc.rig, &map);
    const FrameReport r = seg.segment(sc.frame.view(), sc.nav(sc.true_vehicle), sc.labels);
    EXPECT_EQ(r.fallback, FallbackReason::kNone);
    Tally t;
    for (std::size_t i = 0; i < sc.truth.size(); ++i) {
      if (sc.truth[i] == 0) continue;
      const Eigen::Vector3d p =
          map_from_lidar * Eigen::Vector3d(sc.frame.x()[i], sc.frame.y()[i], sc.frame.z()[i]);
      const bool ground = label_class(sc.labels[i]) == LabelClass::kGround;
      if (std::abs(p.x() - kBox) < 1.05 && std::abs(p.y()) < 1.05 && sc.truth[i] == 2) {
        ++t.box;
        t.box_ground += ground ? 1 : 0;
      } else if (p.x() > kEdge && std::abs(p.x() - kBox) < 3.0 && std::abs(p.y()) < 3.0 &&
                 sc.truth[i] == 1) {
        ++t.road;
        t.road_ground += ground ? 1 : 0;
      }
    }
    return t;
  };
  SegmenterConfig no_completion = cfg;
  no_completion.background.obstacle_k = 0.0F;
  const Tally before = run(no_completion);
  const Tally on = run(cfg);
  ASSERT_GT(on.box, 50U);
  ASSERT_GT(on.road, 100U);
  // Without completion the lower face is ground (the wide threshold: 114 of 602 points); with
  // it, the part more than obstacle_k σ up joins the box (81 left, the lowest).
  EXPECT_GT(before.box_ground, 50U) << "of " << before.box;
  EXPECT_LT(double(on.box_ground), 0.8 * double(before.box_ground)) << "of " << on.box << " box points";
  // The road around the box keeps its labels.
  EXPECT_EQ(on.road_ground, before.road_ground) << "of " << on.road;
}

// A frame partly off the map (the map ends 25 m ahead; most of the road the lidar sees is beyond
// it): the fallback labels the points off the map, out to the ring that holds 99 % of them. Every
// point it reaches gets the label a fallback over the whole range gives; the farthest few beyond
// its reach are labelled like the few points off a mostly mapped frame, never flagged 0x40.
TEST(Segmenter, PartlyOffTheMapTheFallbackReachesNearlyAllOffMapPoints) {
  Scene sc(20.0, 45.0, 52.0, 2.0);
  auto run = [&](float quantile, std::vector<std::uint8_t>& labels) {
    SegmenterConfig cfg;
    cfg.fallback_reach_quantile = quantile;
    PriorMap map(sc.meta, sc.store, all_tiles());
    Segmenter seg(cfg, sc.rig, &map);
    const FrameReport r = seg.segment(sc.frame.view(), sc.nav(sc.true_vehicle), sc.labels);
    labels = sc.labels;
    return r;
  };
  std::vector<std::uint8_t> whole, reach;
  const FrameReport rw = run(1.0F, whole);
  ASSERT_EQ(rw.fallback, FallbackReason::kNone);
  ASSERT_GE(rw.uncovered, rw.valid / 20);  // enough points off the map for the fallback
  ASSERT_GT(rw.fallback_points, 1000U);
  EXPECT_EQ(rw.extrapolated, 0U);  // reaching every off-map point, the fallback labels them all
  // The default, and a reach short enough to leave a tenth of the off-map points to extrapolation.
  for (const float quantile : {SegmenterConfig{}.fallback_reach_quantile, 0.9F}) {
    const FrameReport rr = run(quantile, reach);
    std::size_t flagged = 0, moved = 0;
    for (std::size_t i = 0; i < reach.size(); ++i) {
      if (label_fallback(reach[i])) {
        ++flagged;
        EXPECT_EQ(reach[i], whole[i]) << i;  // within its reach, the same label
      } else if (label_fallback(whole[i])) {
        ++moved;  // beyond its reach: extrapolated or unclassified
        EXPECT_NE(label_class(reach[i]), LabelClass::kInvalid) << i;
      } else {
        EXPECT_EQ(reach[i], whole[i]) << i;  // on the map: untouched
      }
    }
    EXPECT_EQ(flagged, rr.fallback_points);
    // At most the share beyond the quantile (the reach is rounded up to whole rings).
    EXPECT_LE(static_cast<double>(moved), (1.0 - quantile) * rw.uncovered + 1.0) << quantile;
    if (quantile < 0.95F) {
      EXPECT_GT(moved, 0U);
    }
    EXPECT_LE(rr.extrapolated, moved);
    EXPECT_EQ(rr.fallback_points + moved, rw.fallback_points);
  }
  // The road stays found either way.
  sc.labels = reach;
  EXPECT_GE(sc.score(true).rtp, 0.99);
}

TEST(Segmenter, RegistrationUndoesABiasedNav) {
  Scene sc;
  Eigen::Isometry3d biased = sc.true_vehicle;
  biased.translation() += Eigen::Vector3d(0.2, -0.25, 0.3);
  biased.linear() = biased.linear() * rotation_from_rpy_deg(-0.5, 0.7, 0.6);

  PriorMap map(sc.meta, sc.store, all_tiles());
  Segmenter seg(SegmenterConfig{}, sc.rig, &map);
  const FrameReport r = seg.segment(sc.frame.view(), sc.nav(biased), sc.labels);
  ASSERT_EQ(r.registration.status, RegistrationStatus::kOk) << r.registration.reason;
  EXPECT_TRUE(r.registration.stage2_ok) << r.registration.reason;
  // The registered vehicle pose is back near the truth.
  const Eigen::Isometry3d err = sc.true_vehicle.inverse() * r.pose;
  EXPECT_LT(std::abs(err.translation().z()), 0.05);
  EXPECT_LT(std::abs(err.translation().y()), 0.15);
  const Eigen::Vector3d rpy = rpy_deg_from_rotation(err.linear());
  EXPECT_LT(std::abs(rpy.x()), 0.15);
  EXPECT_LT(std::abs(rpy.y()), 0.15);
  EXPECT_LT(std::abs(rpy.z()), 0.3);
  const auto road = sc.score(true);
  EXPECT_GE(road.rtp, 0.995);
  EXPECT_LE(road.rfp, 0.02);

  // Without registration the same nav error ruins the road.
  SegmenterConfig off;
  off.use_registration = false;
  PriorMap map2(sc.meta, sc.store, all_tiles());
  Segmenter plain(off, sc.rig, &map2);
  (void)plain.segment(sc.frame.view(), sc.nav(biased), sc.labels);
  EXPECT_LT(sc.score(true).rtp, 0.9);
}

// A frame in which registration finds too few ground points to sample (here: the road's interior
// hidden, as traffic or the map's end leave it) soon after a registered one, 15 m further along
// the road, applies that frame's correction rebuilt about the vehicle's new position instead of
// falling back; one too long after it (or before it: a replay looping), or with carrying
// switched off, falls back.
TEST(Segmenter, AStarvedRegistrationCarriesTheLastCorrectionForAWhile) {
  Scene sc;            // the registered frame, vehicle at x = 20 m
  Scene ahead(35.0);   // the starved frame, 15 m further along the 3 % grade
  const Eigen::Isometry3d bias = [] {
    Eigen::Isometry3d b = Eigen::Isometry3d::Identity();
    b.translation() = Eigen::Vector3d(0.1, -0.1, 0.3);
    b.linear() = rotation_from_rpy_deg(-0.4, 0.5, 0.0);
    return b;
  }();
  auto nav_at = [&](const Eigen::Isometry3d& truth, std::int64_t t0) {  // the same error in the vehicle frame
    PoseBuffer b;
    for (int k = -4; k <= 8; ++k) b.push(test::sample_at(truth * bias, t0 + k * 50'000));
    return b;
  };
  // The starved frame: only points within 1 m of the berm toes and beyond stay valid.
  Frame starved = ahead.frame;
  const Eigen::Isometry3d map_from_lidar = ahead.true_vehicle * ahead.rig.vehicle_from_lidar;
  std::size_t kept = 0;
  for (std::size_t i = 0; i < starved.size(); ++i) {
    const Eigen::Vector3d p = map_from_lidar * Eigen::Vector3d(starved.x()[i], starved.y()[i], starved.z()[i]);
    if (std::abs(p.y()) < ahead.road.half_width - 1.0) starved.valid()[i] = 0;
    kept += starved.valid()[i] != 0 ? 1 : 0;
  }
  ASSERT_GT(kept, 2000U);
  std::vector<std::uint8_t> labels(starved.size(), 0);
  auto berm_ground = [&] {  // non-ground points 0.3 m+ above the road labelled ground
    std::size_t n = 0, g = 0;
    for (std::size_t i = 0; i < starved.size(); ++i) {
      if (starved.valid()[i] == 0 || ahead.truth[i] != 2) continue;
      const Eigen::Vector3d p = map_from_lidar * Eigen::Vector3d(starved.x()[i], starved.y()[i], starved.z()[i]);
      if (p.z() - ahead.road.road_z(p.x(), p.y()) < 0.3) continue;
      ++n;
      g += label_class(labels[i]) == LabelClass::kGround ? 1 : 0;
    }
    return std::make_pair(n, g);
  };
  auto run = [&](const SegmenterConfig& cfg, std::int64_t later_us) {
    PriorMap map(sc.meta, sc.store, all_tiles());
    Segmenter seg(cfg, sc.rig, &map);
    const FrameReport first = seg.segment(sc.frame.view(), nav_at(sc.true_vehicle, kT), sc.labels);
    EXPECT_EQ(first.registration.status, RegistrationStatus::kOk) << first.registration.reason;
    starved.meta.stamp_utc_us = kT + later_us;
    return seg.segment(starved.view(), nav_at(ahead.true_vehicle, kT + later_us), labels);
  };
  const FrameReport r = run(SegmenterConfig{}, 1'000'000);
  EXPECT_EQ(r.registration.status, RegistrationStatus::kFailed);
  EXPECT_TRUE(r.registration.starved) << r.registration.reason;
  EXPECT_TRUE(r.registration.carried);
  ASSERT_EQ(r.fallback, FallbackReason::kNone);
  // The carried correction undid the nav's error at the new position: its pitch error, about the
  // old position, would have put the vehicle 15 m on some 13 cm off in height.
  const Eigen::Isometry3d err = ahead.true_vehicle.inverse() * r.pose;
  EXPECT_LT(std::abs(err.translation().z()), 0.04) << err.translation().transpose();
  EXPECT_LT(std::abs(err.translation().y()), 0.15) << err.translation().transpose();
  const auto [berm, berm_g] = berm_ground();
  ASSERT_GT(berm, 500U);
  EXPECT_LE(double(berm_g), 0.01 * double(berm)) << berm_g << " of " << berm;
  EXPECT_EQ(r.ground + r.nonground + r.unclassified, r.valid);

  EXPECT_EQ(run(SegmenterConfig{}, 2'500'000).fallback, FallbackReason::kRegistrationFailed);  // too old
  EXPECT_EQ(run(SegmenterConfig{}, -1'000'000).fallback, FallbackReason::kRegistrationFailed);  // before it
  SegmenterConfig never;
  never.carry_correction_us = 0;
  const FrameReport off = run(never, 1'000'000);
  EXPECT_EQ(off.fallback, FallbackReason::kRegistrationFailed);
  EXPECT_FALSE(off.registration.carried);

  // The road's interior seen through a dust cloud instead: its points hang 2.5-4 m over the road.
  // They hide the road, they do not contradict the map: the correction is carried as before.
  // The same points 3 m below the road or 3 m above it, as one surface, do (the nav jumped): the
  // frame falls back.
  auto shifted = [&](double lift_min, double lift_span) {
    Frame g = ahead.frame;
    const Eigen::Isometry3d lidar_from_map = map_from_lidar.inverse();
    std::size_t moved = 0;
    for (std::size_t i = 0; i < g.size(); ++i) {
      const Eigen::Vector3d p = map_from_lidar * Eigen::Vector3d(g.x()[i], g.y()[i], g.z()[i]);
      if (std::abs(p.y()) >= ahead.road.half_width - 1.0) continue;
      const double lift = lift_min + lift_span * static_cast<double>(i % 7) / 6.0;
      const Eigen::Vector3d q = lidar_from_map * (p + Eigen::Vector3d(0.0, 0.0, lift));
      g.x()[i] = static_cast<float>(q.x());
      g.y()[i] = static_cast<float>(q.y());
      g.z()[i] = static_cast<float>(q.z());
      ++moved;
    }
    EXPECT_GT(moved, 10'000U);
    return g;
  };
  for (const auto& [lift_min, lift_span, carried] : {std::tuple{2.5, 1.5, true}, std::tuple{-3.0, 0.0, false}, std::tuple{3.0, 0.0, false}}) {
    starved = shifted(lift_min, lift_span);
    const FrameReport d = run(SegmenterConfig{}, 1'000'000);
    EXPECT_EQ(d.registration.status, RegistrationStatus::kFailed) << lift_min;
    EXPECT_EQ(d.registration.carried, carried) << lift_min << ": " << d.registration.reason;
    EXPECT_EQ(d.fallback, carried ? FallbackReason::kNone : FallbackReason::kRegistrationFailed) << lift_min;
  }
}

// The nav turns to a single-point fix 150 ms after the frame's stamp. The fix at the reference
// time (stamp + 50 ms) is good either way; a frame whose last point falls after the last good
// sample was deskewed towards the bad one (perturbed_nav: 3,000-4,000 road points missed in such
// a frame) and falls back, one whose points all lie before it is kept.
TEST(Segmenter, AFrameWhoseEndReachesAWorseFixFallsBack) {
  Scene sc;
  PoseBuffer nav;
  for (int k = -4; k <= 8; ++k) {
    PoseSample s = test::sample_at(sc.true_vehicle, kT + k * 50'000);
    s.fix = k >= 3 ? NavFix::kSingle : NavFix::kRtkFixed;
    nav.push(s);
  }
  PriorMap map(sc.meta, sc.store, all_tiles());
  Segmenter seg(SegmenterConfig{}, sc.rig, &map);
  sc.frame.meta.last_point_utc_us = kT + 99'000;
  const FrameReport before = seg.segment(sc.frame.view(), nav, sc.labels);
  EXPECT_EQ(before.fallback, FallbackReason::kNone);
  EXPECT_EQ(before.fix, NavFix::kRtkFixed);
  sc.frame.meta.last_point_utc_us = kT + 120'000;
  const FrameReport after = seg.segment(sc.frame.view(), nav, sc.labels);
  EXPECT_EQ(after.fallback, FallbackReason::kNavQuality);
  EXPECT_EQ(after.fix, NavFix::kSingle);
  // The same from the frame's start: the nav was single up to the stamp, good from 50 ms after it.
  PoseBuffer recovering;
  for (int k = -4; k <= 8; ++k) {
    PoseSample s = test::sample_at(sc.true_vehicle, kT + k * 50'000);
    s.fix = k <= 0 ? NavFix::kSingle : NavFix::kRtkFixed;
    recovering.push(s);
  }
  sc.frame.meta.last_point_utc_us = kT + 99'000;
  EXPECT_EQ(seg.segment(sc.frame.view(), recovering, sc.labels).fallback, FallbackReason::kNavQuality);
}

TEST(Segmenter, FallbackReasons) {
  Scene sc;
  PriorMap map(sc.meta, sc.store, all_tiles());
  Segmenter seg(SegmenterConfig{}, sc.rig, &map);
  EXPECT_EQ(seg.segment(sc.frame.view(), PoseBuffer{}, sc.labels).fallback, FallbackReason::kNoNav);
  EXPECT_EQ(seg.segment(sc.frame.view(), sc.nav(sc.true_vehicle, NavFix::kSingle), sc.labels).fallback,
            FallbackReason::kNavQuality);
  Segmenter nomap(SegmenterConfig{}, sc.rig, nullptr);
  const FrameReport r = nomap.segment(sc.frame.view(), sc.nav(sc.true_vehicle), sc.labels);
  EXPECT_EQ(r.fallback, FallbackReason::kNoMap);
  // The map-free segmenter labelled the frame, flagged 0x40, and it still finds the road.
  EXPECT_GT(r.fallback_points, r.valid * 9 / 10);
  std::size_t flagged = 0;
  for (std::uint8_t l : sc.labels) flagged += label_fallback(l) ? 1 : 0;
  EXPECT_EQ(flagged, r.fallback_points);
  EXPECT_GE(sc.score(true).rtp, 0.97);
  EXPECT_LE(sc.score(false).rfp, 0.25);  // berm toes (no ignore band in this scene) cost most of it
  // Valid points are never left "invalid"; invalid points stay 0.
  for (std::size_t i = 0; i < sc.labels.size(); ++i) {
    EXPECT_EQ(sc.labels[i] != 0, sc.frame.valid()[i] != 0) << i;
  }
  // The vehicle far from the mapped road: no coverage.
  Eigen::Isometry3d far = sc.true_vehicle;
  far.translation().x() += 5000;
  EXPECT_EQ(seg.segment(sc.frame.view(), sc.nav(far), sc.labels).fallback, FallbackReason::kNoMap);
}

// Six half-buried rocks 6-26 m ahead of the lidar (ellipsoids 1 x 0.8 x 0.6 m, a third of their
// height below ground) in the Scene's frame, with the given range noise.
struct Rock {
  Eigen::Vector3d c, axes;
};
std::vector<Rock> add_rocks(Scene& sc, double noise, double shift = 0.0, double box_x = 55.0) {
  std::vector<Rock> rocks;
  const double xs[] = {30.0 + shift, 34.0 + shift, 38.0 + shift, 42.0 + shift, 46.0 + shift, 50.0 + shift};
  const double ys[] = {-3.0, 2.5, -1.0, 4.0, -4.5, 1.5};
  for (int k = 0; k < 6; ++k) {
    const Eigen::Vector3d axes(0.5, 0.4, 0.3);
    rocks.push_back({Eigen::Vector3d(xs[k], ys[k], sc.road.road_z(xs[k], ys[k]) + 0.7 * axes.z()), axes});
  }
  const test::RayHit hit_rocks = [&](const Eigen::Vector3d& o, const Eigen::Vector3d& d) {
    double best = std::numeric_limits<double>::infinity();
    for (const Rock& r : rocks) {
      const Eigen::Vector3d oo = (o - r.c).cwiseQuotient(r.axes), dd = d.cwiseQuotient(r.axes);
      const double a = dd.squaredNorm(), b = oo.dot(dd), c = oo.squaredNorm() - 1.0;
      const double disc = b * b - a * c;
      if (disc < 0) continue;
      const double t = (-b - std::sqrt(disc)) / a;
      if (t > 0 && t < best) best = t;
    }
    return best;
  };
  test::make_frame(sc.road, sc.true_vehicle * sc.rig.vehicle_from_lidar, sc.frame, sc.truth, sc.in_road, box_x,
                   noise, 1, hit_rocks);
  return rocks;
}
bool on_rock(const std::vector<Rock>& rocks, const Eigen::Vector3d& p, double margin) {
  for (const Rock& r : rocks) {
    if (std::hypot(p.x() - r.c.x(), p.y() - r.c.y()) < r.axes.x() + margin) return true;
  }
  return false;
}

// The road running on past the map's end, beyond extrapolation's reach (20 m and more past the
// edge, climbing at the Scene road's 3 % grade), with six rocks and the box out there: the live
// scan carries the ground on along each azimuth sector. The road becomes ground; nothing 0.3 m
// or more above it does, on the rocks, the box or the berms' faces.
TEST(Segmenter, RoadRunningOnPastTheMapIsCarriedAlongTheLiveScan) {
  constexpr double kEdge = 35.0;
  Scene sc(20.0, kEdge, 72.0, 2.0);
  const std::vector<Rock> rocks = add_rocks(sc, 0.01, 26.0, 72.0);  // rocks 56-76 m, box 72 m
  const Eigen::Isometry3d map_from_lidar = sc.true_vehicle * sc.rig.vehicle_from_lidar;
  struct Tally {
    std::size_t road = 0, road_ground = 0, road_nonground = 0;
    std::size_t high = 0, high_ground = 0, rock_high = 0;
  };
  auto run = [&](const SegmenterConfig& c, FrameReport& r) {
    PriorMap map(sc.meta, sc.store, all_tiles());
    Segmenter seg(c, sc.rig, &map);
    r = seg.segment(sc.frame.view(), sc.nav(sc.true_vehicle), sc.labels);
    Tally t;
    for (std::size_t i = 0; i < sc.truth.size(); ++i) {
      const Eigen::Vector3d p =
          map_from_lidar * Eigen::Vector3d(sc.frame.x()[i], sc.frame.y()[i], sc.frame.z()[i]);
      if (sc.truth[i] == 0 || p.x() < kEdge + 20.0) continue;
      const LabelClass lc = label_class(sc.labels[i]);
      if (sc.truth[i] == 1 && sc.in_road[i] != 0 && !on_rock(rocks, p, 1.0)) {
        ++t.road;
        t.road_ground += lc == LabelClass::kGround ? 1 : 0;
        t.road_nonground += lc == LabelClass::kNonGround ? 1 : 0;
      }
      if (sc.truth[i] == 2 && p.z() - sc.road.road_z(p.x(), p.y()) > 0.3) {
        ++t.high;
        t.high_ground += lc == LabelClass::kGround ? 1 : 0;
        t.rock_high += on_rock(rocks, p, 0.05) ? 1 : 0;
      }
    }
    return t;
  };
  SegmenterConfig cfg;
  cfg.fallback_min_uncovered = 2.0F;  // never the fallback: this test is about the map's edge
  FrameReport r;
  const Tally on = run(cfg, r);
  ASSERT_EQ(r.fallback, FallbackReason::kNone);
  ASSERT_EQ(r.fallback_points, 0U);
  EXPECT_EQ(r.ground + r.nonground + r.unclassified, r.valid);
  const std::uint32_t extrapolated_on = r.extrapolated;
  ASSERT_GT(on.road, 200U);
  ASSERT_GT(on.rock_high, 20U);
  EXPECT_GE(double(on.road_ground), 0.97 * double(on.road)) << on.road_ground << " of " << on.road;
  EXPECT_LE(double(on.road_nonground), 0.01 * double(on.road)) << on.road_nonground << " of " << on.road;
  EXPECT_EQ(on.high_ground, 0U) << "of " << on.high << " points 0.3 m+ above the road (" << on.rock_high
                                << " on the rocks)";
  // Without it that road stays unclassified (extrapolation trusts the map's surface only so far).
  SegmenterConfig off = cfg;
  off.continue_sector_deg = 0.0F;
  const Tally without = run(off, r);
  EXPECT_LE(double(without.road_ground), 0.05 * double(without.road)) << without.road_ground << " of " << without.road;
  EXPECT_GE(extrapolated_on, r.extrapolated + on.road_ground - without.road_ground);  // they count as extrapolated
  std::printf("road 20 m+ past the map's edge: %zu points, ground %zu (non-ground %zu), without it %zu; "
              "0.3 m+ above the road: %zu points (%zu on rocks), ground %zu\n",
              on.road, on.road_ground, on.road_nonground, without.road_ground, on.high, on.rock_high, on.high_ground);
}

// Past the map's end a box stands on the road (14 m past the edge, 25 m from the lidar): the
// sectors through it see the map's ground, the box, then its long shadow, and the road behind
// that 44 m and more out. Nothing labelled ground lies within the walk's reach before those
// points, so their own sectors carry nothing; the sectors beside the box carry the road on, and
// the road behind the box takes its ground from them. The box itself and everything 0.3 m above
// the road stay non-ground.
TEST(Segmenter, RoadBehindAnOccluderPastTheMapTakesTheGroundOfTheSectorsBeside) {
  constexpr double kEdge = 35.0, kBox = 49.0;
  Scene sc(20.0, kEdge, kBox, 2.0);
  const Eigen::Isometry3d map_from_lidar = sc.true_vehicle * sc.rig.vehicle_from_lidar;
  const Eigen::Vector3d o = map_from_lidar.translation();
  struct Tally {
    std::size_t behind = 0, behind_ground = 0, behind_unclassified = 0, high = 0, high_ground = 0;
  };
  auto run = [&](const SegmenterConfig& c, FrameReport& r) {
    PriorMap map(sc.meta, sc.store, all_tiles());
    Segmenter seg(c, sc.rig, &map);
    r = seg.segment(sc.frame.view(), sc.nav(sc.true_vehicle), sc.labels);
    Tally t;
    for (std::size_t i = 0; i < sc.truth.size(); ++i) {
      if (sc.truth[i] == 0) continue;
      const Eigen::Vector3d p =
          map_from_lidar * Eigen::Vector3d(sc.frame.x()[i], sc.frame.y()[i], sc.frame.z()[i]);
      const LabelClass lc = label_class(sc.labels[i]);
      // Beyond extrapolation's reach (the berms' toes just past the edge are its business).
      if (p.x() > kEdge + 14.0 && sc.truth[i] == 2 && p.z() - sc.road.road_z(p.x(), p.y()) > 0.3) {
        ++t.high;
        t.high_ground += lc == LabelClass::kGround ? 1 : 0;
      }
      // Road in the box's shadow: the line of sight crosses the box's footprint.
      if (sc.truth[i] != 1 || sc.in_road[i] == 0 || p.x() < kBox + 2.0) continue;
      const double y_at_box = o.y() + (p.y() - o.y()) * (kBox - o.x()) / (p.x() - o.x());
      if (std::abs(y_at_box) > 0.9) continue;
      ++t.behind;
      t.behind_ground += lc == LabelClass::kGround ? 1 : 0;
      t.behind_unclassified += lc == LabelClass::kUnclassified ? 1 : 0;
    }
    return t;
  };
  SegmenterConfig cfg;
  cfg.fallback_min_uncovered = 2.0F;  // never the fallback: this test is about the map's edge
  FrameReport r;
  const Tally on = run(cfg, r);
  ASSERT_EQ(r.fallback, FallbackReason::kNone);
  EXPECT_EQ(r.ground + r.nonground + r.unclassified, r.valid);
  ASSERT_GT(on.behind, 30U);
  ASSERT_GT(on.high, 100U);
  EXPECT_GE(double(on.behind_ground), 0.8 * double(on.behind)) << on.behind_ground << " of " << on.behind;
  EXPECT_EQ(on.behind_ground + on.behind_unclassified, on.behind) << "none of that road non-ground";
  EXPECT_EQ(on.high_ground, 0U) << "of " << on.high << " points 0.3 m+ above the road";
  SegmenterConfig off = cfg;
  off.continue_lateral_deg = 0.0F;
  const Tally without = run(off, r);
  EXPECT_GE(double(without.behind_unclassified), 0.9 * double(without.behind))
      << without.behind_unclassified << " of " << without.behind;
  std::printf("road behind the box past the map: %zu points, ground %zu, unclassified %zu (without the sectors beside: %zu, "
              "unclassified %zu); 0.3 m+ above the road: %zu points, ground %zu (without: %zu)\n",
              on.behind, on.behind_ground, on.behind_unclassified, without.behind_ground, without.behind_unclassified, on.high,
              on.high_ground, without.high_ground);
  // Obstacle completion switched off (obstacle_k 0, and no feet): no stage joins a point to an
  // obstacle, the walk past the map included.
  SegmenterConfig no_completion = cfg;
  no_completion.background.obstacle_k = 0.0F;
  no_completion.background.foot_radius = 0.0F;
  (void)run(no_completion, r);
  EXPECT_EQ(r.completed, 0U);
}

// Segments the scene with cfg on a fresh map, then calls visit(i, p, ground) for every point with
// a truth (p in the map frame, ground: labelled ground).
template <typename Visit>
void segment_and_visit(Scene& sc, const SegmenterConfig& cfg, Visit visit) {
  PriorMap map(sc.meta, sc.store, all_tiles());
  Segmenter seg(cfg, sc.rig, &map);
  (void)seg.segment(sc.frame.view(), sc.nav(sc.true_vehicle), sc.labels);
  const Eigen::Isometry3d map_from_lidar = sc.true_vehicle * sc.rig.vehicle_from_lidar;
  for (std::size_t i = 0; i < sc.truth.size(); ++i) {
    if (sc.truth[i] == 0) continue;
    const Eigen::Vector3d p = map_from_lidar * Eigen::Vector3d(sc.frame.x()[i], sc.frame.y()[i], sc.frame.z()[i]);
    visit(i, p, label_class(sc.labels[i]) == LabelClass::kGround);
  }
}

// Lifts every `every`-th road point between map x0 and x1, within 5 m of the road's centre line,
// by dz: a dust grain over the road (truth 0, so the score leaves it out). Points within 0.6 m of
// a rock in `avoid` stay. Returns the grains (map frame).
std::vector<Eigen::Vector3d> lift_dust(Scene& sc, double x0, double x1, std::size_t every, double dz,
                                       const std::vector<Rock>& avoid = {}) {
  const Eigen::Isometry3d map_from_lidar = sc.true_vehicle * sc.rig.vehicle_from_lidar;
  std::vector<Eigen::Vector3d> dust;
  std::size_t nth = 0;
  for (std::size_t i = 0; i < sc.truth.size(); ++i) {
    if (sc.truth[i] != 1 || sc.frame.valid()[i] == 0) continue;
    Eigen::Vector3d p = map_from_lidar * Eigen::Vector3d(sc.frame.x()[i], sc.frame.y()[i], sc.frame.z()[i]);
    if (p.x() < x0 || p.x() > x1 || std::abs(p.y()) > 5.0 || ++nth % every != 0 || on_rock(avoid, p, 0.6)) continue;
    p.z() += dz;
    dust.push_back(p);
    const Eigen::Vector3d l = map_from_lidar.inverse() * p;
    sc.frame.x()[i] = float(l.x());
    sc.frame.y()[i] = float(l.y());
    sc.frame.z()[i] = float(l.z());
    sc.truth[i] = 0;
  }
  return dust;
}

// What the feet tests count, on a scene with rocks and dust grains, segmented with cfg.
struct FeetTally {
  std::size_t rock = 0, rock_ground = 0;              // rock points; labelled ground
  std::size_t near_rock_road_missed = 0;              // road within 0.6 m of a rock, labelled non-ground
  std::size_t under_dust = 0, under_dust_missed = 0;  // road within 0.15 m of a grain
  std::size_t road_missed = 0;
};
FeetTally tally_feet(Scene& sc, const SegmenterConfig& cfg, const std::vector<Rock>& rocks,
                     const std::vector<Eigen::Vector3d>& dust) {
  FeetTally t;
  segment_and_visit(sc, cfg, [&](std::size_t i, const Eigen::Vector3d& p, bool ground) {
    if (sc.truth[i] == 2 && on_rock(rocks, p, 0.05)) {
      ++t.rock;
      if (ground) ++t.rock_ground;
    }
    if (sc.truth[i] != 1) return;
    if (!ground) ++t.road_missed;
    if (!ground && on_rock(rocks, p, 0.6)) ++t.near_rock_road_missed;
    for (const Eigen::Vector3d& d : dust) {
      if (std::hypot(p.x() - d.x(), p.y() - d.y()) < 0.15) {
        ++t.under_dust;
        if (!ground) ++t.under_dust_missed;
        break;
      }
    }
  });
  return t;
}

// Half-buried rocks on the road (ellipsoids, a third of their height below ground, so their
// lower half overhangs the road) and dust floating over it near the truck. A rock's lowest
// centimetres lie within the threshold of the ground; they are on a steep face, with the rock's
// clearly non-ground points just above them. The road under a rock's bulge has rock above it
// too, but lies on the surface; the road under a dust grain has nothing between it and the grain.
TEST(Segmenter, ObstacleFeetAreNonGroundButTheRoadUnderOverhangsAndDustIsNot) {
  Scene sc;
  const std::vector<Rock> rocks = add_rocks(sc, 0.01);
  // Dust: some road points 6-14 m ahead lifted 0.25 m.
  const std::vector<Eigen::Vector3d> dust = lift_dust(sc, 30.0, 38.0, 29, 0.25);
  ASSERT_GT(dust.size(), 50U);
  auto run = [&](float foot_radius, float foot_dz0, float foot_k = BackgroundConfig{}.foot_k) {
    SegmenterConfig cfg;
    cfg.background.foot_radius = foot_radius;
    cfg.background.foot_dz0 = foot_dz0;
    cfg.background.foot_k = foot_k;
    return tally_feet(sc, cfg, rocks, dust);
  };
  const BackgroundConfig defaults;
  const FeetTally off = run(0.0F, defaults.foot_dz0);
  const FeetTally on = run(defaults.foot_radius, defaults.foot_dz0);
  // Obstacle points anywhere up to foot_max_dz above, not only the face's next line: dust counts.
  const FeetTally any_height = run(defaults.foot_radius, defaults.foot_max_dz);
  // Every ground point a candidate, however close to the surface: the road under the bulges too.
  const FeetTally any_point = run(defaults.foot_radius, defaults.foot_dz0, -1e9F);
  ASSERT_GT(off.rock, 500U);
  ASSERT_GT(off.under_dust, 1000U);
  // Without the rule, a share of the rocks' lowest points read as ground.
  EXPECT_GT(off.rock_ground, 25U) << "the scene must show the problem";
  EXPECT_GT(any_height.under_dust_missed, off.under_dust_missed + 20) << "the dust must be a trap";
  EXPECT_GT(any_point.near_rock_road_missed, off.near_rock_road_missed + 20) << "the bulges must be a trap";
  EXPECT_LE(double(on.rock_ground), 0.5 * double(off.rock_ground))
      << "rock points labelled ground: " << off.rock_ground << " without, " << on.rock_ground << " with";
  // The road around the rocks (under their bulge included) and under the dust stays ground.
  EXPECT_LE(on.near_rock_road_missed, off.near_rock_road_missed + (off.rock_ground - on.rock_ground) / 5)
      << off.near_rock_road_missed << " -> " << on.near_rock_road_missed;
  EXPECT_LE(on.under_dust_missed, off.under_dust_missed + 2) << "of " << on.under_dust << " under dust";
  EXPECT_LE(on.road_missed, off.road_missed + (off.rock_ground - on.rock_ground) / 5);
  std::printf("rock points %zu, ground %zu -> %zu; road near rocks missed %zu -> %zu; under dust %zu, missed %zu -> %zu"
              " (%zu with any height); road near rocks missed %zu with any point\n",
              on.rock, off.rock_ground, on.rock_ground, off.near_rock_road_missed, on.near_rock_road_missed,
              on.under_dust, off.under_dust_missed, on.under_dust_missed, any_height.under_dust_missed,
              any_point.near_rock_road_missed);
}

// Dust grains a hand's width over the road, close enough above the road under them to pass for
// a face's next line up. A rock's foot has the rest of the rock's face over the obstacle point; a
// grain has nothing over it. With that test the road under the grains stays ground and the rocks'
// feet are still found; without it the road under each grain reads as an obstacle's foot.
TEST(Segmenter, TheRoadUnderALoneDustGrainLowOverItIsNoObstaclesFoot) {
  Scene sc;
  // A rougher road than the other tests' (2 cm noise instead of 1): its upper tail reaches the
  // feet's candidates (foot_k·σ_eff above the surface) as a real road's does, under the rocks'
  // bulges too.
  const std::vector<Rock> rocks = add_rocks(sc, 0.02);
  // Dust: some road points 10-14 m ahead of the sensor lifted 0.12 m, above the threshold there
  // and within a line's spacing of the road below; none next to a rock.
  const std::vector<Eigen::Vector3d> dust = lift_dust(sc, 34.0, 38.0, 61, 0.12, rocks);
  ASSERT_GT(dust.size(), 50U);
  auto run = [&](float foot_radius, bool face) {
    SegmenterConfig cfg;
    cfg.background.foot_radius = foot_radius;
    cfg.background.foot_face = face;
    return tally_feet(sc, cfg, rocks, dust);
  };
  const BackgroundConfig defaults;
  const FeetTally none = run(0.0F, true);
  const FeetTally any_point_above = run(defaults.foot_radius, false);  // a lone point will do
  const FeetTally on = run(defaults.foot_radius, true);
  ASSERT_GT(none.under_dust, 500U);
  EXPECT_GT(none.rock_ground, 25U) << "without the feet, a share of the rocks' lowest points must read as ground";
  EXPECT_GT(any_point_above.under_dust_missed, none.under_dust_missed + 20) << "the grains must be a trap";
  EXPECT_LE(on.under_dust_missed, none.under_dust_missed + (any_point_above.under_dust_missed - none.under_dust_missed) / 10)
      << "of " << on.under_dust << " under dust";
  EXPECT_LE(double(on.rock_ground), 0.5 * double(none.rock_ground))
      << "rock points labelled ground: " << none.rock_ground << " without the feet, " << on.rock_ground << " with";
  // A rock's face goes on above its foot: the test loses none of the rocks' feet, nor adds misses
  // on the road round them (the rule's own cost on a rough road, the road under the bulges, stays
  // what it was).
  EXPECT_LE(on.rock_ground, any_point_above.rock_ground + 2);
  EXPECT_LE(on.near_rock_road_missed, any_point_above.near_rock_road_missed + 2)
      << any_point_above.near_rock_road_missed << " -> " << on.near_rock_road_missed;
  std::printf("road under %zu grains: %zu points, missed %zu without the feet, %zu with any point above, %zu with the face"
              " test; rock points %zu, ground %zu -> %zu (%zu with any point above); road near rocks missed %zu -> %zu"
              " (%zu with any point above)\n",
              dust.size(), on.under_dust, none.under_dust_missed, any_point_above.under_dust_missed, on.under_dust_missed,
              on.rock, none.rock_ground, on.rock_ground, any_point_above.rock_ground, none.near_rock_road_missed,
              on.near_rock_road_missed, any_point_above.near_rock_road_missed);
}

// Obstacle completion lowers the threshold next to an obstacle's body. Noisy road points just
// over the threshold are not a body: with them counted, the road around each of them loses its
// upper noise tail (on a real drive: around every misaligned patch and dust grain too).
TEST(Segmenter, ObstacleCompletionIsTriggeredByAnObstaclesBodyNotByTheRoadsNoiseTail) {
  Scene sc;
  const std::vector<Rock> rocks = add_rocks(sc, 0.03);
  struct Tally {
    std::size_t rock = 0, rock_ground = 0, road = 0, road_missed = 0;
  };
  auto run = [&](float obstacle_k, float obstacle_margin) {
    SegmenterConfig cfg;
    cfg.background.obstacle_k = obstacle_k;
    cfg.background.obstacle_margin = obstacle_margin;
    cfg.background.foot_radius = 0.0F;  // completion alone
    Tally t;
    segment_and_visit(sc, cfg, [&](std::size_t i, const Eigen::Vector3d& p, bool ground) {
      if (sc.truth[i] == 2 && on_rock(rocks, p, 0.05)) {
        ++t.rock;
        if (ground) ++t.rock_ground;
      }
      if (sc.truth[i] == 1 && !on_rock(rocks, p, 1.0)) {
        ++t.road;
        if (!ground) ++t.road_missed;
      }
    });
    return t;
  };
  const BackgroundConfig defaults;
  const Tally none = run(0.0F, defaults.obstacle_margin);
  const Tally any_point = run(defaults.obstacle_k, 0.0F);
  const Tally body = run(defaults.obstacle_k, defaults.obstacle_margin);
  ASSERT_GT(none.road, 30000U);
  ASSERT_GT(none.rock, 500U);
  // Completion labels more of the rocks, triggered by their bodies either way.
  EXPECT_LT(body.rock_ground + 10, none.rock_ground) << none.rock_ground << " -> " << body.rock_ground;
  EXPECT_LE(body.rock_ground, any_point.rock_ground + 5);
  // Away from the rocks, the road's noise tail triggers it only when any point counts.
  EXPECT_GT(any_point.road_missed, none.road_missed + 30) << "the noise must be a trap";
  EXPECT_LE(body.road_missed, none.road_missed + 5)
      << "road missed: " << none.road_missed << " without completion, " << any_point.road_missed
      << " with any point, " << body.road_missed << " with bodies only";
  std::printf("rock ground: none %zu, any point %zu, bodies %zu; road missed: none %zu, any point %zu, bodies %zu\n",
              none.rock_ground, any_point.rock_ground, body.rock_ground, none.road_missed, any_point.road_missed,
              body.road_missed);
}

TEST(Segmenter, InvalidPointsAndNaNsStayInvalid) {
  Scene sc;
  sc.frame.x()[0] = std::nanf("");
  sc.frame.valid()[0] = 1;
  PriorMap map(sc.meta, sc.store, all_tiles());
  Segmenter seg(SegmenterConfig{}, sc.rig, &map);
  (void)seg.segment(sc.frame.view(), sc.nav(sc.true_vehicle), sc.labels);
  EXPECT_EQ(sc.labels[0], 0);
}

}  // namespace
}  // namespace pitseg::core

namespace pitseg::core {
namespace {

// The nav's heading error grows by 0.25 degrees a frame (an INS drifting while it still reports
// RTK fixed) to 2.75 degrees, past what one frame's registration from the nav recovers in this
// scene (about 2: 0.3 degrees left at 2, 1.1 at 2.5). Each frame is the same scan 0.1 s later,
// the nav turned about the vehicle. Run from the last good correction as well, registration
// follows the error as it grows; from the nav alone it loses it. When the nav comes good again in
// one step, the run from the nav fits better and wins at once.
TEST(Segmenter, AHeadingErrorGrowingPastOneFramesReachIsFollowedFromTheLastCorrection) {
  Scene sc;
  struct Step {
    double yaw_err_deg;  // left after registration
    bool warm;
    double road_rtp;
  };
  // Frame k: the scan at kT + k * 0.1 s, the nav turned by err_deg about the vehicle.
  auto nav_turned = [&](double err_deg) {
    Eigen::Isometry3d nav = sc.true_vehicle;
    nav.linear() = rotation_from_rpy_deg(0, 0, err_deg) * nav.linear();
    return nav;
  };
  auto segment_at = [&](Segmenter& seg, std::size_t k, const Eigen::Isometry3d& nav) {
    const std::int64_t t = kT + static_cast<std::int64_t>(k) * 100'000;
    PoseBuffer b;
    for (int j = -4; j <= 8; ++j) b.push(test::sample_at(nav, t + j * 50'000));
    sc.frame.meta.stamp_utc_us = t;
    const FrameReport r = seg.segment(sc.frame.view(), b, sc.labels);
    sc.frame.meta.stamp_utc_us = kT;
    return r;
  };
  auto drive = [&](bool warm_start, const std::vector<double>& nav_err_deg) {
    SegmenterConfig cfg;
    cfg.warm_start = warm_start;
    PriorMap map(sc.meta, sc.store, all_tiles());
    Segmenter seg(cfg, sc.rig, &map);
    std::vector<Step> out;
    for (std::size_t k = 0; k < nav_err_deg.size(); ++k) {
      const FrameReport r = segment_at(seg, k, nav_turned(nav_err_deg[k]));
      EXPECT_EQ(r.registration.status, RegistrationStatus::kOk) << k << ": " << r.registration.reason;
      out.push_back({rpy_deg_from_rotation((sc.true_vehicle.inverse() * r.pose).linear()).z(),
                     r.registration.warm, sc.score(true).rtp});
    }
    return out;
  };
  std::vector<double> err;
  for (int k = 0; k <= 11; ++k) err.push_back(0.25 * k);
  err.push_back(0.0);  // the nav comes good

  const std::vector<Step> cold = drive(false, err);
  EXPECT_GT(std::abs(cold[11].yaw_err_deg), 1.0) << "from the nav alone, 2.75 degrees are out of reach";
  for (const Step& st : cold) EXPECT_FALSE(st.warm);

  const std::vector<Step> warm = drive(true, err);
  for (std::size_t k = 0; k < warm.size(); ++k) {
    EXPECT_LT(std::abs(warm[k].yaw_err_deg), 0.1) << "frame " << k << ", nav off by " << err[k] << " degrees";
    EXPECT_GE(warm[k].road_rtp, 0.995) << "frame " << k;
  }
  EXPECT_FALSE(warm[0].warm);   // nothing to start from
  EXPECT_FALSE(warm[2].warm);   // frame 1's correction (0.25 degrees) too small to try it
  EXPECT_TRUE(warm[11].warm);   // out of the nav's reach: the run from the last correction won
  EXPECT_FALSE(warm[12].warm);  // the nav good again: the run from the nav won
  // On this straight, level road a heading error costs the labels little; still some.
  EXPECT_LT(cold[11].road_rtp, warm[11].road_rtp);

  // Past the sanity limits (3 degrees): no total beyond them is applied, however it fits.
  std::vector<double> far;
  for (int k = 0; k <= 13; ++k) far.push_back(0.35 * k);  // to 4.55 degrees
  SegmenterConfig cfg;
  PriorMap map(sc.meta, sc.store, all_tiles());
  Segmenter seg(cfg, sc.rig, &map);
  for (std::size_t k = 0; k < far.size(); ++k) {
    const Eigen::Isometry3d nav = nav_turned(far[k]);
    const FrameReport r = segment_at(seg, k, nav);
    const double applied = rpy_deg_from_rotation((r.pose * nav.inverse()).linear()).z();
    EXPECT_LE(std::abs(applied), cfg.registration.max_yaw_deg + 1e-3) << "frame " << k << ", nav off by " << far[k];
    EXPECT_NEAR(r.registration.yaw_deg, applied, 0.01) << "frame " << k << ": the reported total is the applied one";
  }
}

// On a 10 % grade, a nav turned by 1.5 degrees about the vehicle moves the ground points stage 1
// matches along the slope by as much as they lie to the side: a point 8 m out moves 0.21 m, 2 cm
// up or down the grade, so stage 1 at the nav's pose finds a tilt (about 0.1 degrees) that is not
// there, and stage 2 recovers the heading only in part (0.3 degrees are left). Run again from that
// result, stage 1 sees the points where they belong: the tilt and most of the heading error go,
// the labels keep more of the road, and the report says the second run won. The next frame, the
// same nav 0.1 s later, starts from that total as well: its error stays as small, and each
// frame's reported total is the correction applied.
TEST(Segmenter, AFarMovedRegistrationRunsAgainFromItsResultAndDropsTheTiltTheHeadingErrorLent) {
  Scene sc(20.0, 200.0, 55.0, 10.0, 0.10);
  Eigen::Isometry3d nav = sc.true_vehicle;
  nav.linear() = rotation_from_rpy_deg(0, 0, 1.5) * nav.linear();
  struct Out {
    Eigen::Vector3d err_rpy;
    bool refined;
    double rtp;
  };
  // Frame k: the scan at kT + k * 0.1 s under the same turned nav.
  auto run = [&](bool warm_start, int frames) {
    SegmenterConfig cfg;
    cfg.warm_start = warm_start;
    PriorMap map(sc.meta, sc.store, all_tiles());
    Segmenter seg(cfg, sc.rig, &map);
    std::vector<Out> out;
    for (int k = 0; k < frames; ++k) {
      const std::int64_t t = kT + k * 100'000;
      PoseBuffer b;
      for (int j = -4; j <= 8; ++j) b.push(test::sample_at(nav, t + j * 50'000));
      sc.frame.meta.stamp_utc_us = t;
      const FrameReport r = seg.segment(sc.frame.view(), b, sc.labels);
      sc.frame.meta.stamp_utc_us = kT;
      EXPECT_EQ(r.registration.status, RegistrationStatus::kOk) << k << ": " << r.registration.reason;
      if (k == 0) {
        EXPECT_FALSE(r.registration.warm) << "a first frame has no last correction";
      }
      const double applied = rpy_deg_from_rotation((r.pose * nav.inverse()).linear()).z();
      EXPECT_NEAR(r.registration.yaw_deg, applied, 0.01) << k << ": the reported total is the applied one";
      out.push_back({rpy_deg_from_rotation((sc.true_vehicle.inverse() * r.pose).linear()), r.registration.refined,
                     sc.score(true).rtp});
    }
    return out;
  };
  const Out once = run(false, 1)[0];
  const std::vector<Out> drive = run(true, 2);
  const Out& again = drive[0];
  const double tilt_once = std::hypot(once.err_rpy.x(), once.err_rpy.y());
  const double tilt_again = std::hypot(again.err_rpy.x(), again.err_rpy.y());
  std::printf("tilt error %.3f -> %.3f deg, yaw error %.3f -> %.3f deg, in-road R_TP %.5f -> %.5f; next frame %.3f, "
              "%.3f deg, %.5f\n", tilt_once, tilt_again, once.err_rpy.z(), again.err_rpy.z(), once.rtp, again.rtp,
              std::hypot(drive[1].err_rpy.x(), drive[1].err_rpy.y()), drive[1].err_rpy.z(), drive[1].rtp);
  EXPECT_FALSE(once.refined);
  EXPECT_TRUE(again.refined);
  EXPECT_GT(tilt_once, 0.08) << "the trap: stage 1 at the turned nav must lean";
  EXPECT_LT(tilt_again, 0.5 * tilt_once);
  EXPECT_GT(std::abs(once.err_rpy.z()), 0.2);
  EXPECT_LT(std::abs(again.err_rpy.z()), 0.5 * std::abs(once.err_rpy.z()));
  EXPECT_GT(again.rtp, once.rtp);
  const Out& next = drive[1];
  EXPECT_LT(std::hypot(next.err_rpy.x(), next.err_rpy.y()), 0.5 * tilt_once) << "the next frame";
  EXPECT_LT(std::abs(next.err_rpy.z()), 0.5 * std::abs(once.err_rpy.z())) << "the next frame";
  EXPECT_GE(next.rtp, once.rtp);
}

// Stage 2 alone: lateral and heading errors of the nav are recovered from the berms.
class LateralError : public ::testing::TestWithParam<std::tuple<double, double, double>> {};

TEST_P(LateralError, RecoveredByStage2) {
  const auto [dy, dyaw, x0] = GetParam();
  Scene sc(x0);  // x0 < 0 puts boundary cells at negative map coordinates
  Eigen::Isometry3d biased = sc.true_vehicle;
  biased.translation() += Eigen::Vector3d(0.0, -dy, 0.0);
  biased.linear() = biased.linear() * rotation_from_rpy_deg(0, 0, dyaw);
  PriorMap map(sc.meta, sc.store, all_tiles());
  Segmenter seg(SegmenterConfig{}, sc.rig, &map);
  const FrameReport r = seg.segment(sc.frame.view(), sc.nav(biased), sc.labels);
  ASSERT_TRUE(r.registration.stage2_ok) << r.registration.reason;
  const Eigen::Isometry3d err = sc.true_vehicle.inverse() * r.pose;
  EXPECT_LT(std::abs(err.translation().y()), 0.03);
  EXPECT_LT(std::abs(rpy_deg_from_rotation(err.linear()).z()), 0.06);
}

INSTANTIATE_TEST_SUITE_P(Nav, LateralError,
                         ::testing::Values(std::tuple{0.1, 0.0, 20.0}, std::tuple{0.25, 0.6, 20.0},
                                           std::tuple{0.5, 0.0, 20.0}, std::tuple{-0.4, -0.8, 20.0},
                                           std::tuple{0.3, 0.5, -60.0}));

// A stretch of one berm is in the map 0.6 m off where the live scan sees it (a survey pass with
// a nav error there, or structure since moved). With good nav, stage 2 must not follow it: its
// cell pairs cannot agree with the rest, and the robust loss lets them pull little.
TEST(Segmenter, Stage2IsNotPulledByAStretchOfMisplacedMapStructure) {
  Scene sc;
  for (auto& [key, bytes] : sc.store.bytes) {
    MapTile t;
    ASSERT_EQ(decode_tile(bytes, t), "");
    for (std::size_t i = 0; i < std::size_t{t.cells} * t.cells; ++i) {
      const float x = t.mean[3 * i], y = t.mean[3 * i + 1];
      if (std::isnan(x) || t.count[i] == 0) continue;
      if (x > 30.0F && x < 45.0F && y > 5.0F) t.mean[3 * i + 1] = y + 0.6F;
    }
    bytes = encode_tile(t);
  }
  PriorMap map(sc.meta, sc.store, all_tiles());
  Segmenter seg(SegmenterConfig{}, sc.rig, &map);
  const FrameReport r = seg.segment(sc.frame.view(), sc.nav(sc.true_vehicle), sc.labels);
  ASSERT_TRUE(r.registration.stage2_ok) << r.registration.reason;
  const Eigen::Isometry3d err = sc.true_vehicle.inverse() * r.pose;
  EXPECT_LT(std::abs(err.translation().y()), 0.05) << "ty " << r.registration.ty;
  EXPECT_LT(std::abs(rpy_deg_from_rotation(err.linear()).z()), 0.1) << "yaw " << r.registration.yaw_deg;
}

// Found by fuzz_segmenter: a valid-flagged point at 1e25 m overflowed the ROI's and the
// registration's cell indices. Such points (and NaN/Inf ones) are invalid: label 0, not counted.
TEST(Segmenter, GarbageCoordinatesAreInvalidPoints) {
  Scene sc;
  PriorMap map(sc.meta, sc.store, all_tiles());
  Segmenter seg(SegmenterConfig{}, sc.rig, &map);
  const PoseBuffer nav = sc.nav(sc.true_vehicle);
  const std::uint32_t valid = seg.segment(sc.frame.view(), nav, sc.labels).valid;
  std::vector<std::size_t> bad;
  for (std::size_t i = 0; i < sc.frame.size() && bad.size() < 3; ++i) {
    if (sc.frame.valid()[i] != 0) bad.push_back(i);
  }
  ASSERT_EQ(bad.size(), 3U);
  sc.frame.x()[bad[0]] = 1e25F;
  sc.frame.z()[bad[1]] = -20'000.0F;
  sc.frame.y()[bad[2]] = std::numeric_limits<float>::quiet_NaN();
  PriorMap map2(sc.meta, sc.store, all_tiles());
  Segmenter seg2(SegmenterConfig{}, sc.rig, &map2);
  const FrameReport r = seg2.segment(sc.frame.view(), nav, sc.labels);
  EXPECT_EQ(r.valid, valid - 3);
  for (const std::size_t i : bad) EXPECT_EQ(sc.labels[i], 0) << i;
  EXPECT_EQ(r.fallback, FallbackReason::kNone);

  // Without a map the map-free fallback labels the frame. It is given the frame's valid flags,
  // not the core's coordinate limits, so a point 20 km down reaches its patch; its floor (points
  // far below the ground further in seed nothing) keeps it out of the plane, and every other
  // label is as on the clean frame.
  Scene clean;
  Segmenter no_map(SegmenterConfig{}, clean.rig, nullptr);
  const FrameReport rc = no_map.segment(clean.frame.view(), nav, clean.labels);
  ASSERT_EQ(rc.fallback, FallbackReason::kNoMap);
  // Garbage where the fallback's patches are: a near point far below the road.
  std::size_t near = sc.frame.size();
  for (std::size_t i = 0; i < sc.frame.size(); ++i) {
    if (sc.frame.valid()[i] != 0 && std::find(bad.begin(), bad.end(), i) == bad.end() &&
        std::hypot(sc.frame.x()[i], sc.frame.y()[i]) > 15.0F) {
      near = i;
      break;
    }
  }
  ASSERT_LT(near, sc.frame.size());
  // 20 km straight down in the vehicle's frame (the lidar is pitched 10°): levelled, it stays
  // over its patch of the road.
  const Eigen::Vector3d down = sc.rig.vehicle_from_lidar.linear().transpose() * Eigen::Vector3d(0, 0, -20'000.0);
  sc.frame.x()[near] += static_cast<float>(down.x());
  sc.frame.y()[near] += static_cast<float>(down.y());
  sc.frame.z()[near] += static_cast<float>(down.z());
  bad.push_back(near);
  Segmenter no_map2(SegmenterConfig{}, sc.rig, nullptr);
  const FrameReport rg = no_map2.segment(sc.frame.view(), nav, sc.labels);
  ASSERT_EQ(rg.fallback, FallbackReason::kNoMap);
  EXPECT_EQ(rg.valid, rc.valid - 4);
  std::size_t differ = 0;
  for (std::size_t i = 0; i < sc.labels.size(); ++i) {
    if (std::find(bad.begin(), bad.end(), i) != bad.end()) {
      EXPECT_EQ(sc.labels[i], 0) << i;
    } else if (sc.labels[i] != clean.labels[i]) {
      ++differ;
    }
  }
  EXPECT_EQ(differ, 0U);
}

}  // namespace
}  // namespace pitseg::core

namespace pitseg::core {
namespace {

// The online map update (paper Eq. 11) over many passes of the same scene with static obstacles
// (a parked truck, rocks): the ground under them must not creep up. The low points at an
// obstacle's foot are labelled ground; if their cells were updated, the map's ground and with it
// the threshold would rise pass after pass until the obstacle's lower part read as ground.
TEST(Segmenter, OnlineUpdateDoesNotLiftTheGroundUnderStaticObstacles) {
  Scene sc;
  PriorMap map(sc.meta, sc.store, all_tiles());
  Segmenter seg(SegmenterConfig{}, sc.rig, &map);
  const PoseBuffer nav = sc.nav(sc.true_vehicle);
  std::size_t updated = 0;
  FrameReport r = seg.segment(sc.frame.view(), nav, sc.labels);
  const auto first = sc.score(false);
  for (int pass = 1; pass < 200; ++pass) {
    r = seg.segment(sc.frame.view(), nav, sc.labels);
    updated += r.cells_updated;
  }
  const auto last = sc.score(false);
  EXPECT_GT(updated, 1000U) << "the update must be running for this test to mean anything";
  EXPECT_LE(last.rfp, first.rfp + 0.002) << "R_FP after 1 pass " << first.rfp << ", after 200 " << last.rfp;
  EXPECT_GE(last.rtp, first.rtp - 0.002);
}

}  // namespace
}  // namespace pitseg::core
