// The off-map paths' two searches (core/include/pitseg/core/off_map_search.hpp): the nearest cell
// by square rings, and azimuth sectors that wrap at ±180°.

#include <gtest/gtest.h>

#include <cmath>
#include <cstddef>
#include <numbers>
#include <set>
#include <utility>

#include "pitseg/core/off_map_search.hpp"

using namespace pitseg::core;

namespace {
float rad(double deg) {
  return static_cast<float>(deg * std::numbers::pi / 180.0);
}
}  // namespace

TEST(NearestInRings, ANearerCellInTheNextRingWinsOverTheFirstRingsCorner) {
  // Ground at (3, 3) (ring 3, 18 cells²) and at (4, 0) (ring 4, 16): the search must not stop at
  // ring 3. The code before 8041275 took (3, 3).
  const std::set<std::pair<int, int>> ground{{3, 3}, {4, 0}};
  int dx = 0, dy = 0;
  const int d2 = nearest_in_rings(
      8,
      [&](int x, int y) {
        return ground.count({x, y}) != 0;
      },
      dx, dy);
  EXPECT_EQ(d2, 16);
  EXPECT_EQ(dx, 4);
  EXPECT_EQ(dy, 0);
}

TEST(NearestInRings, StopsWhenNoRingCanHoldANearerCellAndCallsOnlyForNearerCells) {
  // Ground at (0, -2): nothing in ring 3 can be nearer (9 > 4), so rings 3+ are never read.
  int calls = 0, farthest = 0;
  int dx = 0, dy = 0;
  const int d2 = nearest_in_rings(
      10,
      [&](int x, int y) {
        ++calls;
        farthest = std::max({farthest, std::abs(x), std::abs(y)});
        return x == 0 && y == -2;
      },
      dx, dy);
  EXPECT_EQ(d2, 4);
  EXPECT_EQ(dx, 0);
  EXPECT_EQ(dy, -2);
  EXPECT_EQ(farthest, 2);
  EXPECT_LE(calls, 8 + 16);  // rings 1 and 2 at most
}

TEST(NearestInRings, NothingWithinReachIsZeroAndReachIsAsked) {
  int dx = 7, dy = 7;
  EXPECT_EQ(nearest_in_rings(
                3, [](int, int) { return false; }, dx, dy),
            0);
  EXPECT_EQ(dx, 7);  // untouched
  // A cell just outside the disc of rmax (ring 3's corner, 18 > 9 + 1) is not taken.
  EXPECT_EQ(nearest_in_rings(
                3, [](int x, int y) { return x == 3 && y == 3; }, dx, dy),
            0);
  // rmax 0 searches nothing.
  EXPECT_EQ(nearest_in_rings(
                0, [](int, int) { return true; }, dx, dy),
            0);
}

TEST(NearestInRings, WithGroundEverywhereTheNearestIsASideNeighbour) {
  // Every cell holds ground: a side neighbour of ring 1 (1 cell²), not its corner met first (2).
  int dx = 0, dy = 0;
  EXPECT_EQ(nearest_in_rings(
                5, [](int, int) { return true; }, dx, dy),
            1);
  EXPECT_EQ(dx * dx + dy * dy, 1);
}

TEST(AzimuthSectors, WholeSectorsFillTheCircleWithNoSpareOne) {
  // 360 / 0.5 = 720 exactly: no 721st sector beyond +180° (the code before 8041275 had one, so
  // the first and the last were not neighbours).
  EXPECT_EQ(AzimuthSectors(0.5F).count(), 720U);
  EXPECT_EQ(AzimuthSectors(1.0F).count(), 360U);
  EXPECT_EQ(AzimuthSectors(0.7F).count(), 515U);  // 514.3: the last one partial
  EXPECT_EQ(AzimuthSectors(0.05F).count(), 7200U);
  EXPECT_EQ(AzimuthSectors(0.0F).count(), 7200U);  // narrower is taken as 0.05°
  EXPECT_EQ(AzimuthSectors(360.0F).count(), 1U);
}

TEST(AzimuthSectors, TheFirstAndTheLastAreNeighboursAcrossTheBack) {
  const AzimuthSectors s(0.5F);
  const std::size_t last = s.count() - 1;
  // Just anticlockwise of -180° is the first sector, just clockwise of +180° the last one.
  EXPECT_EQ(s.of(std::cos(rad(-179.9)), std::sin(rad(-179.9))), 0U);
  EXPECT_EQ(s.of(std::cos(rad(179.9)), std::sin(rad(179.9))), last);
  EXPECT_EQ(s.of(-1.0F, 0.0F), last);  // +180° itself: the last sector's edge
  EXPECT_EQ(s.of(-1.0F, -0.0F), 0U);   // -180°
  // Straight ahead: 180° from the back, sector 360.
  EXPECT_EQ(s.of(1.0F, 0.0F), 360U);
  EXPECT_EQ(s.of(std::cos(rad(0.1)), std::sin(rad(0.1))), 360U);
  EXPECT_EQ(s.of(std::cos(rad(-0.1)), std::sin(rad(-0.1))), 359U);
  // Stepping wraps round the circle both ways.
  EXPECT_EQ(s.step(0, -1), last);
  EXPECT_EQ(s.step(last, 1), 0U);
  EXPECT_EQ(s.step(2, -4), last - 1);
  EXPECT_EQ(s.step(last - 1, 4), 2U);
  EXPECT_EQ(s.step(10, 0), 10U);
  // A direction 0.4° either side of the back lands one sector either side of the wrap, and one
  // step joins them.
  const std::size_t a = s.of(std::cos(rad(179.8)), std::sin(rad(179.8)));
  const std::size_t b = s.of(std::cos(rad(-179.8)), std::sin(rad(-179.8)));
  EXPECT_EQ(s.step(a, 1), b);
}

TEST(AzimuthSectors, EverySectorIsItsWidthAndNoneIsEmptyOfDirections) {
  const AzimuthSectors s(0.7F);
  std::set<std::size_t> seen;
  for (int k = 0; k < 36'000; ++k) {
    const double deg = -180.0 + 0.01 * (k + 0.5);
    const std::size_t sec = s.of(std::cos(rad(deg)), std::sin(rad(deg)));
    ASSERT_LT(sec, s.count());
    // Within float rounding of its nominal place.
    EXPECT_NEAR(static_cast<double>(sec), std::floor((deg + 180.0) / 0.7), 1.0) << deg;
    seen.insert(sec);
  }
  EXPECT_EQ(seen.size(), s.count());
}
