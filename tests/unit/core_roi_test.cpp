// ROI: a road between two berm lines gives a corridor; shrink/grow; a closed pocket; leaks.
#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <span>
#include <vector>

#include "pitseg/core/roi.hpp"

namespace pitseg::core {
namespace {

std::vector<BoundaryPoint> corridor(float half_width, float x0, float x1) {
  std::vector<BoundaryPoint> b;
  for (float x = x0; x <= x1; x += 0.25F) {
    b.push_back({x, half_width, 0.0F});
    b.push_back({x, -half_width, 0.0F});
  }
  return b;
}

/// Berm lines at y = left and y = right along x (vehicle frame = map frame at the origin), the
/// left one missing its points for x in (gap_x0, gap_x1): the survey saw little there.
std::vector<BoundaryPoint> berms(float left, float right, float gap_x0 = 0.0F,
                                 float gap_x1 = 0.0F) {
  std::vector<BoundaryPoint> b;
  for (float x = -20.0F; x <= 80.0F; x += 0.25F) {
    if (!(x > gap_x0 && x < gap_x1)) b.push_back({x, left, 0.0F});
    b.push_back({x, right, 0.0F});
  }
  return b;
}

RoiConfig no_closing() {
  RoiConfig c;
  c.close_radius = 0.0F;
  return c;
}

float max_abs_y(std::span<const Eigen::Vector2f> poly) {
  float m = 0.0F;
  for (const auto& p : poly) m = std::max(m, std::abs(p.y()));
  return m;
}

TEST(Roi, CorridorBetweenBerms) {
  RoiExtractor roi;
  const auto b = corridor(8.0F, -20.0F, 80.0F);
  const RoiStats s = roi.extract(b, 0.0, 0.0, 0.0);
  ASSERT_TRUE(s.seeded);
  EXPECT_TRUE(s.leaked);  // the road runs out of the window ahead and behind
  EXPECT_GT(s.boundary_cells, 100U);
  // Region: 16 m wide minus the two boundary rows, 60 m long.
  EXPECT_NEAR(s.area_m2(1.0F), 60.0F * 15.0F, 60.0F * 2.0F);
  EXPECT_TRUE(roi.inside(20.0F, 0.0F));
  EXPECT_TRUE(roi.inside(20.0F, 7.2F));
  EXPECT_FALSE(roi.inside(20.0F, 9.5F));   // beyond the berm line
  EXPECT_FALSE(roi.inside(20.0F, -12.0F));
  EXPECT_FALSE(roi.inside(60.0F, 0.0F));   // outside the 50 m window
  // Shrunk by 1.5 m for registration: 7.2 m from the centre is too close to the edge.
  EXPECT_FALSE(roi.inside_for_registration(20.0F, 7.2F));
  EXPECT_TRUE(roi.inside_for_registration(20.0F, 6.0F));
  // Grown by 1 m: a point just past the boundary line is inside.
  EXPECT_TRUE(roi.inside(20.0F, 8.5F, 1.0F));
  EXPECT_FALSE(roi.inside(20.0F, 9.5F, 1.0F));
  // The polygon: ordered, counter-clockwise, on the berm lines.
  const auto poly = roi.polygon();
  ASSERT_GE(poly.size(), 4U);
  float area = 0;
  float max_abs_y = 0;
  for (std::size_t i = 0; i < poly.size(); ++i) {
    const auto& p = poly[i];
    const auto& q = poly[(i + 1) % poly.size()];
    area += p.x() * q.y() - q.x() * p.y();
    max_abs_y = std::max(max_abs_y, std::abs(p.y()));
  }
  EXPECT_GT(area, 0.0F);
  EXPECT_NEAR(max_abs_y, 8.0F, 0.6F);
}

TEST(Roi, HeadingRotatesTheWindow) {
  RoiExtractor roi;
  // The same corridor running north, vehicle heading north at (100, 200).
  std::vector<BoundaryPoint> b;
  for (float t = -20.0F; t <= 80.0F; t += 0.25F) {
    b.push_back({100.0F + 8.0F, 200.0F + t, 0.0F});
    b.push_back({100.0F - 8.0F, 200.0F + t, 0.0F});
  }
  const RoiStats s = roi.extract(b, 100.0, 200.0, M_PI / 2);
  ASSERT_TRUE(s.seeded);
  EXPECT_TRUE(roi.inside(100.0F, 230.0F));
  EXPECT_TRUE(roi.inside(106.0F, 230.0F));
  EXPECT_FALSE(roi.inside(110.0F, 230.0F));
  EXPECT_FALSE(roi.inside(100.0F, 170.0F));  // more than 10 m behind
}

TEST(Roi, ClosedPocketDoesNotLeak) {
  RoiExtractor roi;
  std::vector<BoundaryPoint> b;
  for (float t = -5.0F; t <= 20.0F; t += 0.2F) {
    b.push_back({t, 6.0F, 0.0F});
    b.push_back({t, -6.0F, 0.0F});
  }
  for (float t = -6.0F; t <= 6.0F; t += 0.2F) {
    b.push_back({-5.0F, t, 0.0F});
    b.push_back({20.0F, t, 0.0F});
  }
  const RoiStats s = roi.extract(b, 0.0, 0.0, 0.0);
  EXPECT_FALSE(s.leaked);
  EXPECT_NEAR(s.area_m2(1.0F), 24.0F * 11.0F, 40.0F);
  EXPECT_FALSE(roi.inside(30.0F, 0.0F));
}

TEST(Roi, NoBoundaryMeansTheWholeWindow) {
  RoiExtractor roi;
  const RoiStats s = roi.extract({}, 0.0, 0.0, 0.0);
  EXPECT_TRUE(s.seeded);
  EXPECT_TRUE(s.leaked);
  EXPECT_EQ(s.region_cells, 60U * 100U);
  EXPECT_TRUE(roi.inside(40.0F, 40.0F));
  EXPECT_TRUE(roi.inside_for_registration(40.0F, 40.0F));
}

/// A map that knows the ground for x below `end` (the survey stopped there), except in the
/// rectangle `hole` (x0, x1, y0, y1): a puddle that returned nothing.
class SurveyedUpTo final : public RoiCoverage {
 public:
  explicit SurveyedUpTo(float end, std::array<float, 4> hole = {0, 0, 0, 0}) : end_(end), hole_(hole) {}
  [[nodiscard]] bool known(float mx, float my) const noexcept override {
    if (mx > hole_[0] && mx < hole_[1] && my > hole_[2] && my < hole_[3]) return false;
    return mx < end_;
  }

 private:
  float end_;
  std::array<float, 4> hole_;
};

TEST(Roi, TheFillStopsWhereTheMapDoes) {
  // The survey ended 25 m ahead: the berm lines stop there, and the map knows nothing beyond. The
  // land beside the road, behind the berms, is mapped (benches seen over them).
  std::vector<BoundaryPoint> b;
  for (float x = -20.0F; x <= 25.0F; x += 0.25F) {
    b.push_back({x, 8.0F, 0.0F});
    b.push_back({x, -8.0F, 0.0F});
  }
  RoiExtractor blind;
  const RoiStats s0 = blind.extract(b, 0.0, 0.0, 0.0);
  EXPECT_TRUE(s0.leaked_sideways);  // without the coverage: round the berms' ends, over the benches
  EXPECT_GT(s0.area_m2(1.0F), 3000.0F);
  EXPECT_TRUE(blind.inside(10.0F, 30.0F));

  RoiExtractor roi;
  const SurveyedUpTo map(25.0F);
  const RoiStats s = roi.extract(b, 0.0, 0.0, 0.0, &map);
  ASSERT_TRUE(s.seeded);
  EXPECT_FALSE(s.leaked_sideways);
  EXPECT_GT(s.unmapped_cells, 1000U);
  // The corridor from 10 m behind to the map's end, and the cell past it that the tolerance lets in.
  EXPECT_NEAR(s.area_m2(1.0F), 36.0F * 15.0F, 2.0F * 15.0F);
  EXPECT_TRUE(roi.inside(20.0F, 0.0F));
  EXPECT_FALSE(roi.inside(30.0F, 0.0F));   // past the map's end
  EXPECT_FALSE(roi.inside(10.0F, 30.0F));  // behind the berm

  // A hole in the map across the whole road, 2 m long (a puddle), does not cut it.
  RoiExtractor puddle;
  const SurveyedUpTo holed(25.0F, {14.0F, 16.0F, -9.0F, 9.0F});
  const RoiStats sp = puddle.extract(b, 0.0, 0.0, 0.0, &holed);
  EXPECT_NEAR(sp.area_m2(1.0F), s.area_m2(1.0F), 1.0F);
  EXPECT_TRUE(puddle.inside(20.0F, 0.0F));

  // A vehicle where the survey started: the map knows the road from 20 m ahead of it, nothing
  // under or behind it (the lidar's blind zone). The fill runs from it to the mapped road.
  RoiExtractor start;
  const auto long_road = berms(8.0F, -8.0F);  // berm lines from 20 m behind to 80 m ahead
  const SurveyedUpTo ahead_only(60.0F, {-20.0F, 20.0F, -60.0F, 60.0F});
  const RoiStats ss = start.extract(long_road, 0.0, 0.0, 0.0, &ahead_only);
  ASSERT_TRUE(ss.seeded);
  EXPECT_FALSE(ss.leaked_sideways);
  EXPECT_TRUE(start.inside(0.0F, 0.0F));
  EXPECT_TRUE(start.inside(15.0F, 0.0F));
  EXPECT_TRUE(start.inside(45.0F, 0.0F));
  EXPECT_FALSE(start.inside(10.0F, 30.0F));
  RoiConfig narrow_blind;
  narrow_blind.blind_radius = 10.0F;
  RoiExtractor cut(narrow_blind);
  (void)cut.extract(long_road, 0.0, 0.0, 0.0, &ahead_only);
  EXPECT_TRUE(cut.inside(0.0F, 0.0F));
  EXPECT_FALSE(cut.inside(30.0F, 0.0F));  // the blind zone's rest blocks: the ROI ends at 11 m

  // A vehicle on mapped road 10 m before the map's end: no blind zone, the fill stops there.
  RoiExtractor near_end;
  const SurveyedUpTo ends_ahead(10.0F);
  const RoiStats se = near_end.extract(b, 0.0, 0.0, 0.0, &ends_ahead);
  ASSERT_TRUE(se.seeded);
  EXPECT_FALSE(se.leaked_sideways);
  EXPECT_TRUE(near_end.inside(5.0F, 0.0F));
  EXPECT_FALSE(near_end.inside(20.0F, 0.0F));
}

TEST(Roi, GapInABermLineDoesNotLeakSideways) {
  // A 16 m road whose left berm line misses 3 m of points.
  const auto b = berms(8.0F, -8.0F, 20.0F, 23.0F);
  RoiExtractor open(no_closing());
  const RoiStats s0 = open.extract(b, 0.0, 0.0, 0.0);
  EXPECT_TRUE(s0.leaked_sideways);  // the defect: the fill runs out through the gap
  EXPECT_GT(s0.area_m2(1.0F), 2000.0F);

  RoiExtractor roi;
  const RoiStats s = roi.extract(b, 0.0, 0.0, 0.0);
  ASSERT_TRUE(s.seeded);
  EXPECT_FALSE(s.closing_skipped);
  EXPECT_TRUE(s.leaked);  // the road still runs out ahead and behind
  EXPECT_FALSE(s.leaked_sideways);
  EXPECT_NEAR(s.area_m2(1.0F), 60.0F * 15.0F, 10.0F);  // the corridor, a bulge in the gap at most
  EXPECT_LE(max_abs_y(roi.polygon()), 8.0F + 1.0F);
  EXPECT_FALSE(roi.inside(21.5F, 10.5F));  // beyond the gap
  EXPECT_FALSE(roi.inside(21.5F, 30.0F));
  // Open ends: the region reaches the window's ahead and behind edges along the road.
  EXPECT_TRUE(roi.inside(49.5F, 0.0F));
  EXPECT_TRUE(roi.inside(-9.5F, 0.0F));
  EXPECT_TRUE(roi.inside(49.5F, 7.5F));
  EXPECT_FALSE(roi.inside(49.5F, 12.0F));
}

TEST(Roi, FourMetreGapIsClosedWhereverItFallsOnTheRaster) {
  // The default close_radius is sized for this: 4 m gaps, at any offset to the 1 m cells.
  RoiExtractor roi;
  for (float x0 = 20.0F; x0 < 21.0F; x0 += 0.125F) {
    const RoiStats s = roi.extract(berms(8.0F, -8.0F, x0, x0 + 4.0F), 0.0, 0.0, 0.0);
    EXPECT_FALSE(s.leaked_sideways) << "gap from x = " << x0;
    EXPECT_LT(s.area_m2(1.0F), 60.0F * 15.0F + 10.0F) << "gap from x = " << x0;
  }
}

TEST(Roi, ClosingKeepsTheBermToe) {
  // Lines at y = 8 and y = -7.5, so that a point 0.5 m inside either falls in a free 1 m cell.
  const auto b = berms(8.0F, -7.5F);
  RoiExtractor open(no_closing());
  RoiExtractor roi;
  const RoiStats s0 = open.extract(b, 0.0, 0.0, 0.0);
  const RoiStats s = roi.extract(b, 0.0, 0.0, 0.0);
  EXPECT_EQ(s.region_cells, s0.region_cells);  // grown back all the way: the same region
  for (float x = -9.5F; x < 50.0F; x += 1.0F) {
    EXPECT_TRUE(roi.inside(x, 7.5F)) << x;
    EXPECT_TRUE(roi.inside(x, -7.0F)) << x;
    EXPECT_FALSE(roi.inside(x, 8.5F)) << x;
  }
  // The berm lines at 10 degrees to the heading: diagonal on the raster, still the same region.
  std::vector<BoundaryPoint> r;
  const float c = std::cos(0.1745F), sn = std::sin(0.1745F);
  for (const auto& p : b) r.push_back({c * p.x - sn * p.y, sn * p.x + c * p.y, 0.0F});
  const std::uint32_t cells = roi.extract(r, 0.0, 0.0, 0.0).region_cells;
  EXPECT_EQ(cells, open.extract(r, 0.0, 0.0, 0.0).region_cells);
  for (float x = -9.75F; x < 50.0F; x += 0.5F) {
    for (float y = -49.75F; y < 50.0F; y += 0.5F) {
      ASSERT_EQ(roi.inside(x, y), open.inside(x, y)) << x << ", " << y;
    }
  }
}

TEST(Roi, NarrowCorridorSeedsAndFills) {
  // 8 m between the berm lines: the closing leaves a 3 m strip to seed and fill.
  const auto b = berms(4.0F, -4.0F);
  RoiExtractor open(no_closing());
  RoiExtractor roi;
  const RoiStats s = roi.extract(b, 0.0, 0.0, 0.0);
  ASSERT_TRUE(s.seeded);
  EXPECT_FALSE(s.closing_skipped);
  EXPECT_FALSE(s.leaked_sideways);
  EXPECT_EQ(s.region_cells, 60U * 7U);
  EXPECT_EQ(s.region_cells, open.extract(b, 0.0, 0.0, 0.0).region_cells);
  EXPECT_TRUE(roi.inside(49.5F, 0.0F));
  EXPECT_TRUE(roi.inside(-9.5F, 0.0F));
  EXPECT_TRUE(roi.inside(20.0F, 3.5F));
  EXPECT_FALSE(roi.inside(20.0F, 5.0F));
}

TEST(Roi, VehicleNextToTheBermSeedsOnItsOwnSide) {
  // The vehicle 0.7 m from the left line: the closing blocks its cell, and the nearest free
  // cells past the line (open ground beyond the berm) must not win over those on the road.
  const auto b = berms(4.0F, -4.0F);
  RoiExtractor roi;
  for (const float vy : {3.3F, -3.3F}) {
    const RoiStats s = roi.extract(b, 0.0, static_cast<double>(vy), 0.0);
    ASSERT_TRUE(s.seeded) << vy;
    EXPECT_FALSE(s.closing_skipped) << vy;
    EXPECT_EQ(s.region_cells, 60U * 7U) << vy;
    EXPECT_TRUE(roi.inside(20.0F, 0.0F)) << vy;
    // Beside the vehicle, 1.2 m from the line: a cell the closing blocked, grown back.
    EXPECT_TRUE(roi.inside(0.0F, 0.85F * vy)) << vy;
    EXPECT_FALSE(roi.inside(20.0F, 10.0F)) << vy;
    EXPECT_FALSE(roi.inside(20.0F, -10.0F)) << vy;
  }
}

TEST(Roi, RoadNarrowerThanTheClosingIsFilledWithoutIt) {
  // 4 m between the lines: every free cell is within close_radius of one.
  const auto b = berms(2.0F, -2.0F);
  RoiExtractor roi;
  const RoiStats s = roi.extract(b, 0.0, 0.0, 0.0);
  ASSERT_TRUE(s.seeded);
  EXPECT_TRUE(s.closing_skipped);
  EXPECT_FALSE(s.leaked_sideways);
  EXPECT_EQ(s.region_cells, 60U * 3U);
  EXPECT_TRUE(roi.inside(30.0F, 0.5F));
}

TEST(Roi, GapInAClosedPocketDoesNotLeak) {
  // The pocket of ClosedPocketDoesNotLeak, its far wall missing 3 m of points.
  RoiExtractor roi;
  std::vector<BoundaryPoint> b;
  for (float t = -5.0F; t <= 20.0F; t += 0.2F) {
    b.push_back({t, 6.0F, 0.0F});
    b.push_back({t, -6.0F, 0.0F});
  }
  for (float t = -6.0F; t <= 6.0F; t += 0.2F) {
    b.push_back({-5.0F, t, 0.0F});
    if (!(t > -1.5F && t < 1.5F)) b.push_back({20.0F, t, 0.0F});
  }
  const RoiStats s = roi.extract(b, 0.0, 0.0, 0.0);
  EXPECT_FALSE(s.leaked);
  EXPECT_NEAR(s.area_m2(1.0F), 24.0F * 11.0F, 40.0F);
  EXPECT_FALSE(roi.inside(30.0F, 0.0F));
  EXPECT_TRUE(roi.inside(19.5F, 4.5F));  // the corner cells are grown back too
}

// The per-cell tables behind in_roi() and inside_for_registration() answer exactly as the
// distance test inside() does, for every point of a dense sample (cell borders included), with
// the label offset shrinking, zero and growing, on a rotated, shifted scene with a berm gap.
TEST(Roi, TablesAnswerAsTheDistanceTest) {
  for (const float offset : {-1.0F, 0.0F, 0.7F}) {
    RoiConfig c;
    c.offset = offset;
    RoiExtractor roi(c);
    std::vector<BoundaryPoint> b = berms(9.0F, -7.5F, 20.0F, 23.0F);
    const float yaw = 0.3F, cy = std::cos(yaw), sy = std::sin(yaw);
    for (auto& p : b) p = {cy * p.x - sy * p.y + 1000.0F, sy * p.x + cy * p.y - 500.0F, 0.0F};
    ASSERT_TRUE(roi.extract(b, 1000.0, -500.0, yaw).seeded);
    std::size_t in_label = 0, in_reg = 0, points = 0;
    for (float x = -15.0F; x <= 55.0F; x += 0.0625F) {
      for (float y = -55.0F; y <= 55.0F; y += 0.0625F) {
        const float mx = cy * x - sy * y + 1000.0F, my = sy * x + cy * y - 500.0F;
        ++points;
        const bool l = roi.in_roi(mx, my), r = roi.inside_for_registration(mx, my);
        ASSERT_EQ(l, roi.inside(mx, my, offset)) << "offset " << offset << " at " << x << ", " << y;
        ASSERT_EQ(r, roi.inside(mx, my, -c.registration_shrink)) << "at " << x << ", " << y;
        in_label += l ? 1 : 0;
        in_reg += r ? 1 : 0;
      }
    }
    EXPECT_GT(in_label, points / 20);
    EXPECT_LT(in_reg, in_label);
  }
}

}  // namespace
}  // namespace pitseg::core
