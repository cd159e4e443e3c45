// The offline map builder's labelling rules on small synthetic surveys: points given directly
// in the map frame, seen from a static sensor over enough frames to pass the transient test.

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <functional>
#include <memory>
#include <limits>
#include <vector>

#include "map/map_builder.hpp"
#include "pitseg/core/frame.hpp"
#include "pitseg/core/map/tile.hpp"
#include "pitseg/core/pose.hpp"
#include "pitseg/core/rig.hpp"

namespace pitseg::tools::map {
namespace {

using Pts = std::vector<Eigen::Vector3f>;

/// Samples z = f(x, y) on a grid over [x0, x1) x [y0, y1), step metres; f returns NaN for no return.
void surface(Pts& out, float x0, float x1, float y0, float y1, float step,
             const std::function<float(float, float)>& f) {
  for (float x = x0; x < x1; x += step) {
    for (float y = y0; y < y1; y += step) {
      const float z = f(x, y);
      if (!std::isnan(z)) out.emplace_back(x, y, z);
    }
  }
}

/// Builds a map from `pts` seen by a sensor at `sensor` in 25 frames over 2.4 s (one pass);
/// truth, when given, is each point's truth label byte (scored by truth_score()).
std::unique_ptr<MapBuilder> build(const Pts& pts, const Eigen::Vector3d& sensor, const BuildConfig& config = {},
                                  const std::vector<std::uint8_t>& truth = {}) {
  core::Rig rig;  // lidar = vehicle frame, identity
  auto built = std::make_unique<MapBuilder>(config, rig);
  MapBuilder& b = *built;
  const std::int64_t t0 = 1'700'000'000'000'000;
  core::PoseBuffer poses;
  for (int k = 0; k <= 70; ++k) {
    core::PoseSample s;
    s.utc_us = t0 - 500'000 + k * 50'000;
    s.position = sensor;
    s.fix = core::NavFix::kRtkFixed;
    s.usable = true;
    s.sigma_xy = s.sigma_z = 0.02F;
    s.sigma_att_deg = s.sigma_yaw_deg = 0.05F;
    poses.push(s);
  }
  core::Frame f(pts.size());
  f.resize(pts.size());
  for (std::size_t i = 0; i < pts.size(); ++i) {
    f.x()[i] = pts[i].x() - static_cast<float>(sensor.x());
    f.y()[i] = pts[i].y() - static_cast<float>(sensor.y());
    f.z()[i] = pts[i].z() - static_cast<float>(sensor.z());
    f.valid()[i] = 1;
    f.time_us()[i] = 0;
    f.intensity()[i] = 50;
    f.return_num()[i] = 0;
  }
  for (int n = 0; n < 25; ++n) {
    f.meta.sequence = static_cast<std::uint64_t>(n);
    f.meta.stamp_utc_us = t0 + n * 100'000;
    EXPECT_TRUE(b.add_frame(f.view(), poses, 0, truth));
  }
  b.finish();
  return built;
}

/// Class and flags of the map cell containing (x, y); class kUnknown when no tile holds it.
struct CellInfo {
  core::CellClass cls = core::CellClass::kUnknown;
  std::uint8_t flags = 0;
  float ground_z = std::numeric_limits<float>::quiet_NaN();  ///< NaN: no ground model
  float ground_gx = 0, ground_gy = 0;                         ///< the ground plane's gradient
};
CellInfo cell(const std::unique_ptr<MapBuilder>& built, double x, double y) {
  const MapBuilder& b = *built;
  const BuildConfig& c = b.config();
  const auto gx = static_cast<std::int64_t>(std::floor(x / c.cell));
  const auto gy = static_cast<std::int64_t>(std::floor(y / c.cell));
  const auto n = static_cast<std::int64_t>(c.tile_cells);
  auto floor_div = [](std::int64_t a, std::int64_t d) { return a >= 0 ? a / d : -((-a - 1) / d) - 1; };
  const std::int64_t tx = floor_div(gx, n), ty = floor_div(gy, n);
  for (const core::MapTile& t : b.tiles()) {
    if (t.key.tx != tx || t.key.ty != ty) continue;
    const auto i = static_cast<std::size_t>((gy - ty * n) * n + (gx - tx * n));
    return {static_cast<core::CellClass>(t.cell_class[i]), t.flags[i], t.ground_z[i], t.ground_gx[i], t.ground_gy[i]};
  }
  return {};
}

constexpr float kNaN = std::numeric_limits<float>::quiet_NaN();

// A berm between the road and flat ground beyond it: the sensor on the road sees the berm's face
// and crest but not its far side. That far side is the berm's shadow, not a hole in the ground:
// it must not get an interpolated ground plane from the road and the ground beyond.
TEST(MapBuilder, ShadowBehindABermIsNotFilledAsGround) {
  Pts pts;
  surface(pts, 10.0F, 40.0F, -12.0F, 12.0F, 0.1F, [](float x, float) {
    if (x < 24.0F) return 0.0F;                       // road
    if (x < 25.5F) return x - 24.0F;                  // berm face, 45°
    if (x < 26.0F) return 1.5F;                       // crest
    if (x < 28.0F) return kNaN;                       // far side: never seen
    return 0.0F;                                      // flat ground beyond
  });
  const auto b = build(pts, {0.0, 0.0, 3.0});
  EXPECT_EQ(cell(b, 20.25, 0.25).cls, core::CellClass::kGround) << "road";
  EXPECT_NE(cell(b, 24.75, 0.25).cls, core::CellClass::kGround) << "berm face";
  for (const double x : {26.25, 26.75, 27.25}) {
    const CellInfo c = cell(b, x, 0.25);
    EXPECT_NE(c.cls, core::CellClass::kGround) << "the berm's far side at x = " << x;
    EXPECT_EQ(c.flags & core::kCellInterpolated, 0) << "x = " << x;
  }
  EXPECT_EQ(cell(b, 32.25, 0.25).cls, core::CellClass::kGround) << "ground beyond the berm";
}

// A puddle returns nothing, and ground surrounds it directly: it gets the interpolated plane.
TEST(MapBuilder, PuddleEnclosedByGroundIsFilled) {
  Pts pts;
  surface(pts, 10.0F, 30.0F, -10.0F, 10.0F, 0.1F, [](float x, float y) {
    return std::abs(x - 20.0F) < 1.0F && std::abs(y) < 1.0F ? kNaN : 0.0F;
  });
  const auto b = build(pts, {0.0, 0.0, 3.0});
  const CellInfo c = cell(b, 20.25, 0.25);
  EXPECT_EQ(c.cls, core::CellClass::kGround);
  EXPECT_NE(c.flags & core::kCellInterpolated, 0);
}

// Far pit floor seen in small patches: a flat patch smaller than any region-size rule, at the
// level of nothing around it (no lower terrain beside it, no accepted ground within reach), is
// the lowest surface there and so ground. An object's flat top the same size, with the ground
// lower beside it, is not.
TEST(MapBuilder, SmallFlatPatchStandingOnNothingIsGround) {
  Pts pts;
  surface(pts, 10.0F, 30.0F, -10.0F, 10.0F, 0.1F, [](float x, float y) {
    const bool under_box = x >= 20.0F && x < 21.5F && y >= 5.0F && y < 6.5F;
    return under_box ? kNaN : 0.0F;
  });
  // A 1.5 m box, 2 m tall, standing on that ground: flat top and vertical sides.
  surface(pts, 20.0F, 21.5F, 5.0F, 6.5F, 0.1F, [](float, float) { return 2.0F; });
  for (float z = 0.0F; z < 2.0F; z += 0.1F) {
    for (float t = 0.0F; t < 1.5F; t += 0.1F) {
      pts.emplace_back(20.0F, 5.0F + t, z);
      pts.emplace_back(20.0F + t, 5.0F, z);
    }
  }
  // A 1.5 m x 1.5 m patch of floor 60 m out, nothing else seen near it.
  surface(pts, 60.0F, 61.5F, 0.0F, 1.5F, 0.1F, [](float, float) { return 0.0F; });
  const auto b = build(pts, {0.0, 0.0, 3.0});
  EXPECT_EQ(cell(b, 60.75, 0.75).cls, core::CellClass::kGround) << "far patch of floor";
  EXPECT_NE(cell(b, 20.75, 5.75).cls, core::CellClass::kGround) << "the box top (mixed: an object on filled ground)";
  EXPECT_EQ(cell(b, 15.25, 0.25).cls, core::CellClass::kGround) << "the ground around it";
}

// Far out the survey's attitude and angular errors thicken the ground layer past the ground
// band, and its top is labelled non-ground. That tail, with ground all around it, does not make
// the cells mixed; an object standing well above the ground in a cell still does.
TEST(MapBuilder, ThickGroundLayerIsGroundNotMixed) {
  Pts pts;
  // Flat ground whose returns scatter over 0.24 m in height (a deterministic spread per column).
  for (float x = 10.0F; x < 40.0F; x += 0.1F) {
    for (float y = -10.0F; y < 10.0F; y += 0.1F) {
      const auto i = static_cast<int>(std::lround(x * 10.0F)), j = static_cast<int>(std::lround(y * 10.0F));
      pts.emplace_back(x, y, 0.06F * static_cast<float>(((i * 7 + j * 3) % 5 + 5) % 5));
    }
  }
  // A 0.3 m box, 0.8 m tall, on that ground.
  for (float z = 0.3F; z < 0.8F; z += 0.05F) {
    for (float t = 0.0F; t < 0.3F; t += 0.05F) {
      pts.emplace_back(20.1F + t, 5.1F, z);
      pts.emplace_back(20.1F, 5.1F + t, z);
    }
  }
  const auto b = build(pts, {0.0, 0.0, 3.0});
  int mixed = 0, cells = 0;
  for (double x = 12.25; x < 38.0; x += 0.5) {
    for (double y = -8.75; y < 9.0; y += 0.5) {
      if (std::abs(x - 20.25) < 1.5 && std::abs(y - 5.25) < 1.5) continue;  // around the box
      ++cells;
      const core::CellClass c = cell(b, x, y).cls;
      EXPECT_NE(c, core::CellClass::kNonGround) << "x = " << x << ", y = " << y;
      if (c == core::CellClass::kMixed) ++mixed;
    }
  }
  EXPECT_EQ(mixed, 0) << "of " << cells << " cells of thick ground";
  EXPECT_EQ(cell(b, 20.25, 5.25).cls, core::CellClass::kMixed) << "the box on the ground";
}

// A drain 0.6 m deep, one cell wide, in the road: the cells around it fail the 3x3 flatness test
// (their 3x3 neighbourhood holds its bottom, a step over max_step), though their own points lie on
// the road. Enclosed by ground, they are ground measured from their own points, not holes with an
// interpolated plane; the drain itself stays a hole below the ground. (On the 2 % grade the drain
// lies a metre below the cells uphill of it, as a face would: those are flat by their road side.)
TEST(MapBuilder, CellsBesideADeepDrainAreGroundAndTheDrainIsNot) {
  Pts pts;
  surface(pts, 10.0F, 30.0F, -10.0F, 10.0F, 0.1F, [](float x, float y) {
    const bool drain = x >= 20.0F && x < 20.5F && y >= 0.0F && y < 0.5F;
    return drain ? -0.6F : 0.02F * x;
  });
  const auto b = build(pts, {0.0, 0.0, 3.0});
  for (const double dx : {-0.5, 0.0, 0.5}) {
    for (const double dy : {-0.5, 0.0, 0.5}) {
      const CellInfo c = cell(b, 20.25 + dx, 0.25 + dy);
      if (dx == 0.0 && dy == 0.0) {
        EXPECT_NE(c.cls, core::CellClass::kGround) << "the drain";
        continue;
      }
      EXPECT_EQ(c.cls, core::CellClass::kGround) << "beside the drain, dx " << dx << " dy " << dy;
      EXPECT_EQ(c.flags & core::kCellInterpolated, 0) << "dx " << dx << " dy " << dy;
    }
  }
  // Flat by their road side (slopes(): the drain falls a metre below the 2 % grade, as a face
  // does), taken as the rows before a drop (extend_ground()), or else refilled (fill_holes()).
  EXPECT_EQ(b->stats().cells_floor_side + b->stats().cells_crest + b->stats().cells_refilled, 8U);
}

// Up a bench face: a strip of bench floor a cell wide between the crest and the foot of a berm
// that rises behind it (from below, only that strip of the bench is seen). Too narrow for the
// width test and for a 3x3 plane (its neighbours are the faces), it is ground: its own points lie
// level, terrain rises on one side and falls away on the other. The berm's crest, as narrow and
// as level, has lower terrain on both sides: not ground. The strip is no road edge.
TEST(MapBuilder, LedgeBetweenAFaceAndABermIsGroundButACrestIsNot) {
  Pts pts;
  surface(pts, 10.0F, 30.0F, -10.0F, 10.0F, 0.1F, [](float x, float) {
    if (x < 20.0F) return 0.0F;                  // road
    if (x < 22.0F) return 2.0F * (x - 20.0F);    // bench face, 63°, up to 4 m
    if (x < 22.6F) return 4.0F;                  // the ledge: 0.6 m of bench floor
    if (x < 24.1F) return 4.0F + (x - 22.6F);    // the berm's face, 45°, up 1.5 m
    if (x < 24.6F) return 5.5F;                  // its crest, 0.5 m
    if (x < 26.1F) return 5.5F - (x - 24.6F);    // its far face
    return 4.0F;                                 // the bench behind the berm
  });
  const auto b = build(pts, {0.0, 0.0, 3.0});
  EXPECT_EQ(cell(b, 15.25, 0.25).cls, core::CellClass::kGround) << "road";
  for (const double y : {-5.25, 0.25, 5.25}) {
    const CellInfo ledge = cell(b, 22.25, y);
    EXPECT_EQ(ledge.cls, core::CellClass::kGround) << "the ledge at y = " << y;
    EXPECT_EQ(ledge.flags & core::kCellBoundary, 0) << "y = " << y;
    EXPECT_NE(cell(b, 24.25, y).cls, core::CellClass::kGround) << "the berm's crest at y = " << y;
  }
}

// A bench floor ending at a crest, its face falling 4 m to the floor below. The last row of cells
// before the crest holds the face's top in its 3x3 plane, which tilts past the slope limit, yet
// its own points lie level with the floor beside it: ground. A berm with gentle 25° faces on the
// same floor: the cell on its face above the toe spans less than a step and lies next to ground,
// but the berm rises beside it: not taken.
TEST(MapBuilder, TheRowBeforeACrestIsGroundButABermsFaceIsNot) {
  Pts pts;
  surface(pts, 8.0F, 34.0F, -10.0F, 14.0F, 0.1F, [](float x, float y) {
    if (x < 24.0F) {
      const float berm = 1.5F - 0.466F * std::abs(y - 10.0F);  // along y = 10, 1.5 m high
      return std::max(0.0F, berm);                            // bench floor
    }
    if (x < 26.0F) return -2.0F * (x - 24.0F);  // the face, 63°, down 4 m
    return -4.0F;                              // the floor below
  });
  const auto b = build(pts, {0.0, 0.0, 3.0});
  for (const double y : {-5.25, 0.25, 5.25}) {
    EXPECT_EQ(cell(b, 15.25, y).cls, core::CellClass::kGround) << "bench floor, y = " << y;
    EXPECT_EQ(cell(b, 23.75, y).cls, core::CellClass::kGround) << "the row before the crest, y = " << y;
    EXPECT_NE(cell(b, 24.25, y).cls, core::CellClass::kGround) << "the face, y = " << y;
    EXPECT_EQ(cell(b, 30.25, y).cls, core::CellClass::kGround) << "the floor below, y = " << y;
  }
  for (const double x : {12.25, 16.25, 20.25}) {
    EXPECT_NE(cell(b, x, 7.25).cls, core::CellClass::kGround) << "the berm's face above its toe, x = " << x;
  }
  for (double y = -9.75; y < 6.5; y += 0.5) {  // the row along the crest, 16 m long
    EXPECT_EQ(cell(b, 23.75, y).cls, core::CellClass::kGround) << "the row before the crest, y = " << y;
  }
  // Flat by its floor side (slopes()) or level with the ground beside it (extend_ground()).
  EXPECT_GE(b->stats().cells_floor_side + b->stats().cells_crest, 30U);
  EXPECT_EQ(b->stats().cells_scraps, 0U);
}

// Far out the floor is seen in scraps: a cell here and there, beyond the regions' connection
// radius and too sparse for a plane. A scrap at the level of the ground a few metres off is
// ground; one standing well above it (an object's top), one with terrain rising beside it, and
// one farther than scrap_radius from any ground are not taken.
TEST(MapBuilder, FarScrapsAtTheLevelOfTheGroundNearThemAreGround) {
  Pts pts;
  surface(pts, 10.0F, 30.0F, -10.0F, 10.0F, 0.1F, [](float x, float) { return 0.01F * x; });  // 1 % grade
  auto scrap = [&](float x, float y, float z) { surface(pts, x, x + 0.2F, y, y + 0.2F, 0.1F, [z](float, float) { return z; }); };
  scrap(33.1F, -6.9F, 0.36F);  // 3 m past the ground's edge, on its grade
  scrap(34.1F, 3.1F, 0.40F);   // 4 m past it
  scrap(33.1F, 6.1F, 1.2F);    // an object's top 3 m out
  scrap(34.1F, -2.9F, 0.33F);  // at the ground's level, with a rise of 1 m next to it
  scrap(34.6F, -2.9F, 1.33F);
  scrap(40.1F, 0.1F, 0.40F);   // 10 m out: nothing to judge it by
  const auto b = build(pts, {0.0, 0.0, 3.0});
  EXPECT_EQ(cell(b, 33.25, -6.75).cls, core::CellClass::kGround) << "scrap 3 m out";
  EXPECT_EQ(cell(b, 34.25, 3.25).cls, core::CellClass::kGround) << "scrap 4 m out";
  EXPECT_NE(cell(b, 33.25, 6.25).cls, core::CellClass::kGround) << "an object's top";
  EXPECT_NE(cell(b, 34.25, -2.75).cls, core::CellClass::kGround) << "a scrap at a rise's foot";
  EXPECT_NE(cell(b, 40.25, 0.25).cls, core::CellClass::kGround) << "a scrap 10 m from any ground";
  EXPECT_EQ(b->stats().cells_scraps, 2U);
  EXPECT_EQ(b->stats().cells_crest, 0U);
}

// A berm with a flat top 1.5 m wide, seen from the road: its far face is hidden but for a strip
// lower down, and a boulder stands on it. The top's far row passes the width test (the unseen
// cells beyond it do not count against it), and the boulder rises beside it, as terrain beside a
// bench does. But the top has lower terrain beside most of its cells: it is not at the foot of
// anything, and stays non-ground. A setback at the foot of a wall, a berm between it and
// the road, has the same rise beside it and nothing lower: ground.
TEST(MapBuilder, ABermsFlatTopIsNotGroundButASetbackAtAWallsFootIs) {
  Pts pts;
  surface(pts, 10.0F, 34.0F, -12.0F, 12.0F, 0.1F, [](float x, float y) {
    if (x < 24.0F) return 0.0F;                                     // road
    if (x < 25.5F) return x - 24.0F;                                // the berm's face, 45°
    if (x < 27.0F) {                                                // its top, 1.5 m wide
      const bool boulder = x > 26.0F && std::abs(y - 5.25F) < 0.5F;
      return boulder ? 2.0F : 1.5F;
    }
    if (x > 27.5F && x < 28.0F) return 0.6F;  // the strip of its far face the road sees
    return kNaN;                              // the rest of the far face: never seen
  });
  // The same berm with its far face never seen at all: half of its top's cells have nothing
  // lower beside them. Half is not most.
  surface(pts, 10.0F, 34.0F, -40.0F, -20.0F, 0.1F, [](float x, float y) {
    if (x < 24.0F) return 0.0F;
    if (x < 25.5F) return x - 24.0F;
    if (x < 27.0F) return x > 26.0F && std::abs(y + 30.25F) < 0.5F ? 2.0F : 1.5F;
    return kNaN;
  });
  surface(pts, 10.0F, 34.0F, 14.0F, 30.0F, 0.1F, [](float x, float) {
    if (x < 20.0F) return 0.0F;                       // road
    if (x < 21.5F) return x - 20.0F;                  // a berm, 45°, 1.5 m
    if (x < 22.0F) return 1.5F;
    if (x < 23.5F) return 1.5F - (x - 22.0F);
    if (x < 26.5F) return 0.0F;                       // the setback, 3 m deep
    return std::min(4.0F, 2.0F * (x - 26.5F));        // the wall, 63°
  });
  const auto b = build(pts, {0.0, 0.0, 3.0});
  for (const double y : {-8.25, -2.25, 2.25, 8.25}) {
    EXPECT_EQ(cell(b, 20.25, y).cls, core::CellClass::kGround) << "road, y = " << y;
    for (const double x : {26.25, 26.75}) {
      EXPECT_NE(cell(b, x, y).cls, core::CellClass::kGround) << "the berm's top at x = " << x << ", y = " << y;
    }
  }
  for (const double y : {-36.25, -24.25}) {
    for (const double x : {26.25, 26.75}) {
      EXPECT_NE(cell(b, x, y).cls, core::CellClass::kGround) << "the unseen berm's top at x = " << x << ", y = " << y;
    }
  }
  for (const double y : {17.25, 22.25, 27.25}) {
    EXPECT_EQ(cell(b, 25.25, y).cls, core::CellClass::kGround) << "the setback, y = " << y;
  }
}

// A 1.2 m berm (38° faces, a 1 m crest) between the road and a setback at a wall's foot; over
// 4 m of its length it sinks to 0.3 m (a low spot), its crest rising from there over 4 m either
// way. In the low spot the crest is a step above the floors, and the ground's region grows onto
// it and up the crest: the 3x3 plane through a crest is level across it (both faces fall alike).
// The crest joined the ground, at its own height, and so did the faces' upper cells (narrow_curves
// seed 404: 51 berm cells, 0.3 m crests with rough faces). A crest falls by more than a step on
// two opposite sides: never flat. Its cells keep a ground model only as the floors' surface
// interpolated under the berm (mixed), within 8 m of the low spot, where the floor reaches through
// (fill_holes(): farther along, the berm runs on and is not filled).
TEST(MapBuilder, ACrestIsNotGroundWhereTheFloorBehindALowBermReachesIt) {
  Pts pts;
  const float tan38 = std::tan(38.0F * 3.14159265F / 180.0F);
  surface(pts, 10.0F, 30.0F, -20.0F, 20.0F, 0.1F, [tan38](float x, float y) {
    const float h = 0.3F + 0.9F * std::clamp((std::abs(y) - 2.0F) / 4.0F, 0.0F, 1.0F);  // the berm's height
    const float run = h / tan38;                       // each face's width
    const float crest0 = 20.0F + run, crest1 = crest0 + 1.0F, back = crest1 + run;
    if (x < 20.0F) return 0.0F;                          // road
    if (x < crest0) return (x - 20.0F) * tan38;          // front face
    if (x < crest1) return h;                            // crest
    if (x < back) return h - (x - crest1) * tan38;       // back face
    if (x < 26.5F) return 0.0F;                          // the setback's floor
    return std::min(4.0F, 2.0F * (x - 26.5F));           // the wall, 63°
  });
  const auto b = build(pts, {0.0, 0.0, 3.0});
  for (const double y : {-15.25, -8.25, 8.25, 15.25}) {
    EXPECT_EQ(cell(b, 15.25, y).cls, core::CellClass::kGround) << "road, y = " << y;
    EXPECT_EQ(cell(b, 25.25, y).cls, core::CellClass::kGround) << "the setback, y = " << y;
    for (double x = 20.75; x < 23.9; x += 0.5) {  // the berm's cells above its toes' rows
      const CellInfo c = cell(b, x, y);
      EXPECT_NE(c.cls, core::CellClass::kGround) << "the berm at x = " << x << ", y = " << y;
      EXPECT_FALSE(c.ground_z > 0.3F) << "the berm's ground at x = " << x << ", y = " << y << ": " << c.ground_z;
    }
  }
}

// A berm runs on along the road, with flat ground on both sides of it; a parked truck's box
// (10 m by 4 m, 3 m high) stands on the road. Ground lies within the fill radius of both across
// and diagonally, but along the berm it runs on for tens of metres: the berm is no hole to
// interpolate under (narrow_curves: 0.9 m berms between the road and a floor at a wall's foot had
// taken the floors' surface, mixed). The box ends 5 m from its centre, within twice the radius:
// the road goes on under it.
TEST(MapBuilder, ABermRunningOnIsNoHoleButAParkedTrucksFootprintIs) {
  Pts pts;
  const float tan38 = std::tan(38.0F * 3.14159265F / 180.0F);
  const float run = 1.2F / tan38, crest0 = 20.0F + run, crest1 = crest0 + 1.0F, back = crest1 + run;
  surface(pts, 10.0F, 32.0F, -20.0F, 20.0F, 0.1F, [&](float x, float y) {
    if (x >= 12.0F && x < 16.0F && std::abs(y) < 5.0F) return 3.0F;  // the truck's top
    if (x < 20.0F) return 0.0F;                                      // road
    if (x < crest0) return (x - 20.0F) * tan38;                      // front face
    if (x < crest1) return 1.2F;                                     // crest
    if (x < back) return 1.2F - (x - crest1) * tan38;                // back face
    return 0.0F;                                                     // the floor behind
  });
  const auto b = build(pts, {0.0, 0.0, 3.0});
  for (const double y : {-10.25, 0.25, 10.25}) {
    EXPECT_EQ(cell(b, 18.25, y).cls, core::CellClass::kGround) << "road, y = " << y;
    EXPECT_EQ(cell(b, 28.25, y).cls, core::CellClass::kGround) << "the floor behind, y = " << y;
    for (const double x : {21.25, 21.75, 22.25, 22.75}) {
      const CellInfo c = cell(b, x, y);
      EXPECT_EQ(c.cls, core::CellClass::kNonGround) << "the berm at x = " << x << ", y = " << y;
      EXPECT_EQ(c.flags & core::kCellInterpolated, 0) << "the berm at x = " << x << ", y = " << y;
    }
  }
  for (const double x : {13.25, 14.75}) {
    for (const double y : {-3.25, 0.25, 3.25}) {
      const CellInfo c = cell(b, x, y);
      EXPECT_NE(c.flags & core::kCellInterpolated, 0) << "under the truck at x = " << x << ", y = " << y;
      EXPECT_NEAR(c.ground_z, 0.0F, 0.05F) << "under the truck at x = " << x << ", y = " << y;
    }
  }
}

// A sparse far cell on a 6 % grade: its few points lie on two scan lines across it, 0.16 m
// apart, the far one 5 cm high (range noise at a grazing angle). A free plane fit tilts the cell
// by 20° about them (on intersection_ramp's seed 202 a road cell of 5 points dipped 35°, and the
// live road there read 0.1-0.37 m above it: non-ground). The fit's gradient is drawn to the
// surface slope around it, so the plane follows the grade.
TEST(MapBuilder, ASparseCellsPlaneFollowsTheGradeNotItsScanLines) {
  Pts pts;
  surface(pts, 10.0F, 40.0F, -6.0F, 6.0F, 0.1F, [](float x, float y) {
    const bool sparse = x >= 34.99F && x < 35.49F && y >= -0.01F && y < 0.49F;
    return sparse ? kNaN : 0.06F * x;
  });
  for (const float x : {35.05F, 35.21F}) {
    for (const float y : {0.05F, 0.22F, 0.39F}) pts.emplace_back(x, y, 0.06F * x + (x > 35.1F ? 0.05F : 0.0F));
  }
  const auto b = build(pts, {0.0, 0.0, 3.0});
  ASSERT_EQ(cell(b, 35.25, 0.25).cls, core::CellClass::kGround);
  const BuildConfig& c = b->config();
  const auto n = static_cast<std::int64_t>(c.tile_cells);
  const auto gx = static_cast<std::int64_t>(std::floor(35.25 / c.cell));
  bool found = false;
  for (const core::MapTile& t : b->tiles()) {
    if (t.key.tx != gx / n || t.key.ty != 0) continue;
    const auto i = static_cast<std::size_t>(gx - t.key.tx * n);
    EXPECT_NEAR(t.ground_gx[i], 0.06F, 0.05F) << "the grade along x";
    EXPECT_NEAR(t.ground_gy[i], 0.0F, 0.03F);
    EXPECT_NEAR(t.ground_z[i], 0.06F * 35.25F + 0.025F, 0.03F) << "height at the cell's centre";
    found = true;
  }
  EXPECT_TRUE(found);
}

// A bench floor far below and across the road, seen as a strip in a few scan lines 0.7 m apart,
// up to the crest of the face falling to the next bench. Its crest row's 3x3 plane takes in the
// face and tilts past the slope limit; the row behind it, half its cells without a point, is too
// sparse for the crest row to join it level (narrow_curves seeds 202 and 404: the rule below
// leaves 23 and 16 fewer truth-ground cells non-ground). Every other crest cell (the one behind it seen) is flat by its floor
// side: gentle there, the floor going on, and the face beside it steep; the rest then join it
// level. Below the crest the face is no ground.
TEST(MapBuilder, ABenchsCrestRowSeenSparselyIsGroundByItsFloorSide) {
  Pts pts;
  surface(pts, 0.0F, 12.0F, -10.0F, 10.0F, 0.1F, [](float, float) { return 0.0F; });  // road
  for (float x = 22.5F; x < 24.0F; x += 0.15F) {  // the face rising from the floor's back, 63°
    for (float y = -9.9F; y < 10.0F; y += 0.25F) pts.emplace_back(x, y, -10.0F + 2.0F * (24.0F - x));
  }
  for (const float x : {24.1F, 24.8F, 25.5F, 26.2F, 26.9F, 27.6F, 28.3F, 29.05F, 29.75F}) {
    for (float y = -9.9F; y < 10.0F; y += 0.25F) {
      // Every other cell of the scan lines but the crest's is empty (grazing dropout).
      if (x < 29.5F && x > 28.2F && static_cast<int>(std::floor(y / 0.5F)) % 2 == 0) continue;
      pts.emplace_back(x, y, -10.0F + 0.02F * std::sin(3.0F * y));
    }
  }
  for (float x = 30.0F; x < 32.0F; x += 0.15F) {  // the face down to the next bench, 63°
    for (float y = -9.9F; y < 10.0F; y += 0.25F) pts.emplace_back(x, y, -10.0F - 2.0F * (x - 30.0F));
  }
  const auto b = build(pts, {0.0, 0.0, 3.0});
  int crest = 0, rows = 0;
  for (double y = -7.75; y < 8.0; y += 0.5) {
    crest += cell(b, 29.75, y).cls == core::CellClass::kGround ? 1 : 0;
    ++rows;
    EXPECT_EQ(cell(b, 26.25, y).cls, core::CellClass::kGround) << "the floor, y = " << y;
    EXPECT_NE(cell(b, 30.75, y).cls, core::CellClass::kGround) << "the face, y = " << y;
  }
  EXPECT_EQ(crest, rows) << "crest row cells ground";
  EXPECT_GE(b->stats().cells_floor_side, 16U);
  EXPECT_GE(b->stats().cells_crest, 16U);
}

// What the floor-side rule must leave alone. A floor ending at a dumped flank of 40° (a berm's
// or a spoil slope's): the flank falls less steeply than a face, so the row above it is not flat
// by its floor side (with any drop past a step taken as a face, 15 cells of it would be). A block
// 1.5 m tall and 1.5 m deep with a 63° front face, its back never seen (a berm's top from the
// road): its top stays no ground.
TEST(MapBuilder, AFloorSideNeedsAFaceBelowAndTheFloorGoingOn) {
  Pts pts;
  surface(pts, 8.0F, 30.0F, -8.0F, 8.0F, 0.1F, [](float x, float y) {
    if (y < 0.0F) {                                // a floor ending at a 40° flank
      if (x < 22.0F) return 0.0F;
      return x < 26.0F ? -0.84F * (x - 22.0F) : -3.36F;
    }
    if (x < 20.0F) return 0.0F;                    // road
    if (x < 20.75F) return 2.0F * (x - 20.0F);     // the block's front face, 63°
    return x < 22.25F ? 1.5F : kNaN;               // its top; the back unseen
  });
  const auto b = build(pts, {0.0, 0.0, 3.0});
  EXPECT_EQ(b->stats().cells_floor_side, 0U);
  for (double x = 20.75; x < 22.3; x += 0.5) {
    EXPECT_NE(cell(b, x, 4.25).cls, core::CellClass::kGround) << "the block's top, x = " << x;
  }
  EXPECT_EQ(cell(b, 15.25, 4.25).cls, core::CellClass::kGround) << "the road";
  EXPECT_EQ(cell(b, 15.25, -4.25).cls, core::CellClass::kGround) << "the floor";
}

// The road's last row at a wall's toe, seen in one point per cell at the road's level: the wall
// beside it, seen only from 0.4 m up, tilts its 3x3 plane past the slope limit and rises within
// two cells, so no rule took it, and the live road there read non-ground. All its points lie
// within the ground band of the ground beside it: ground. Where the row also holds a point
// 0.2 m up, the wall's foot, it stays out.
TEST(MapBuilder, TheRoadsLastRowAtAToeIsGroundWhenAllItsPointsAreLevel) {
  Pts pts;
  surface(pts, 10.0F, 24.0F, -8.0F, 8.0F, 0.1F, [](float, float) { return 0.0F; });
  surface(pts, 24.5F, 26.0F, -8.0F, 8.0F, 0.1F, [](float x, float) { return 0.4F + 2.0F * (x - 24.5F); });
  for (float y = -7.75F; y < 8.0F; y += 0.5F) {
    pts.emplace_back(24.2F, y, 0.02F);
    if (y > 0.0F) pts.emplace_back(24.4F, y, 0.2F);
  }
  const auto b = build(pts, {0.0, 0.0, 3.0});
  for (const double y : {-6.25, -3.25, -1.25}) {
    EXPECT_EQ(cell(b, 20.25, y).cls, core::CellClass::kGround) << "road, y = " << y;
    const CellInfo last = cell(b, 24.25, y);
    EXPECT_EQ(last.cls, core::CellClass::kGround) << "the last row, y = " << y;
    // Its one point gives the height; its 3x3 plane takes in the wall and is no ground slope:
    // the plane is level, as a fit's prior would make it (it had taken the wall's tilt).
    EXPECT_NEAR(last.ground_gx, 0.0F, 0.01F) << "the last row, y = " << y;
    EXPECT_NEAR(last.ground_gy, 0.0F, 0.01F) << "the last row, y = " << y;
    EXPECT_NEAR(last.ground_z, 0.02F, 0.01F) << "the last row, y = " << y;
    EXPECT_NE(cell(b, 24.75, y).cls, core::CellClass::kGround) << "the wall, y = " << y;
  }
  for (const double y : {1.25, 3.25, 6.25}) {
    EXPECT_NE(cell(b, 24.25, y).cls, core::CellClass::kGround) << "the row with the wall's foot, y = " << y;
  }
  EXPECT_GE(b->stats().cells_toe, 14U);
}

// A wall runs along the road, its toe in the middle of a cell row: those cells hold the road's
// edge and the face's foot. They take a ground layer at the road's level (mixed), so the live
// scan's road edge there is judged against the ground; the face beyond stays non-ground. Not at a
// berm (45°, a dumped flank), whose foot the live scan would read as ground; not at a rock with the
// wall's face standing on the road (no terrain).
TEST(MapBuilder, AToesCellTakesAGroundLayerAtAWallButNotAtABermOrARock) {
  auto face = [](float x0, float grade) {
    return [x0, grade](float x, float) {
      if (x < x0) return 0.0F;                                   // road
      if (x < x0 + 2.0F / grade) return grade * (x - x0);        // face, 2 m tall
      return x < x0 + 2.0F / grade + 1.0F ? 2.0F : kNaN;         // crest; its far side unseen
    };
  };
  Pts pts;
  surface(pts, 10.0F, 30.0F, -15.0F, 15.0F, 0.1F, face(24.2F, 2.75F));  // 70°
  const auto b = build(pts, {0.0, 0.0, 3.0});
  for (const double y : {-10.25, -2.25, 5.25, 11.25}) {
    EXPECT_EQ(cell(b, 23.75, y).cls, core::CellClass::kGround) << "road, y = " << y;
    const CellInfo toe = cell(b, 24.25, y);
    EXPECT_EQ(toe.cls, core::CellClass::kMixed) << "the toe's cell, y = " << y;
    EXPECT_NEAR(toe.ground_z, 0.0F, 0.03F) << "its ground at the road's level, y = " << y;
    EXPECT_NEAR(toe.ground_gx, 0.0F, 0.01F) << "level (its 3x3 plane took in the face), y = " << y;
    EXPECT_EQ(cell(b, 24.75, y).cls, core::CellClass::kNonGround) << "the face, y = " << y;
  }
  EXPECT_GE(b->stats().cells_toe_layer, 50U);  // 60 cells along the wall, less its ends

  Pts berm;
  surface(berm, 10.0F, 30.0F, -15.0F, 15.0F, 0.1F, face(24.2F, 1.0F));  // 45°
  EXPECT_EQ(build(berm, {0.0, 0.0, 3.0})->stats().cells_toe_layer, 0U);

  // The wall's face as a 5 m rock on the road (seen from the front only).
  Pts rock;
  surface(rock, 10.0F, 30.0F, -15.0F, 15.0F, 0.1F, [&](float x, float y) {
    return std::abs(y) < 2.5F && x >= 24.25F && x < 26.0F ? face(24.25F, 2.75F)(x, y) : 0.0F;
  });
  EXPECT_EQ(build(rock, {0.0, 0.0, 3.0})->stats().cells_toe_layer, 0U);
}

// The survey's far end: the road ahead seen in one point per cell, a strip three cells wide
// beside a wall, 6 m beyond the ground the survey saw densely (narrow_curves seed 101: 11 such
// cells, and the live drive's road points there all read non-ground, as the map said). Too small
// for a region, no ground beside it: no rule can take it, and nothing says it is not ground.
// Unknown, so the live scan judges it as off the map. A face falling away, seen in one point per
// cell, has lower terrain beside it: non-ground still.
TEST(MapBuilder, AFewLevelPointsThatNoRuleMadeGroundLeaveTheCellUnknown) {
  Pts pts;
  surface(pts, 10.0F, 24.0F, -4.0F, 4.0F, 0.1F, [](float, float) { return 0.0F; });
  surface(pts, 10.0F, 34.0F, 4.0F, 6.0F, 0.1F, [](float, float y) { return 0.4F + 2.0F * (y - 4.0F); });
  for (float x = 30.25F; x < 32.0F; x += 0.5F) {
    for (float y = 2.75F; y < 4.0F; y += 0.5F) pts.emplace_back(x, y, 0.01F);
  }
  for (float x = 24.25F; x < 27.0F; x += 0.5F) {
    for (float y = -3.75F; y < 0.0F; y += 0.5F) pts.emplace_back(x, y, -1.2F * (x - 24.0F));
  }
  // Beside the strip: a cell seen in 4 level points (enough to decide), and one whose 2 points
  // span more than a step (structure seen): both non-ground still.
  for (const float dx : {0.1F, 0.4F}) {
    for (const float dy : {0.1F, 0.4F}) pts.emplace_back(30.0F + dx, 2.0F + dy, 0.01F);
  }
  pts.emplace_back(31.1F, 2.1F, 0.01F);
  pts.emplace_back(31.4F, 2.4F, 0.4F);
  const auto b = build(pts, {0.0, 0.0, 3.0});
  EXPECT_EQ(cell(b, 30.25, 2.25).cls, core::CellClass::kNonGround) << "4 level points";
  EXPECT_EQ(cell(b, 31.25, 2.25).cls, core::CellClass::kNonGround) << "2 points a step apart";
  for (const double x : {30.25, 31.75}) {
    for (const double y : {2.75, 3.75}) {
      EXPECT_EQ(cell(b, x, y).cls, core::CellClass::kUnknown) << "the far scrap, x = " << x << ", y = " << y;
    }
  }
  for (const double x : {24.25, 25.25}) {
    EXPECT_EQ(cell(b, x, -1.75).cls, core::CellClass::kNonGround) << "the face, x = " << x;
  }
  // The face's lowest row has nothing lower beside it: undecided as well (its foot, or the
  // ground there: a point each cannot tell).
  EXPECT_EQ(cell(b, 26.75, -1.75).cls, core::CellClass::kUnknown);
  EXPECT_EQ(b->stats().cells_undecided, 12U + 8U);
  EXPECT_EQ(cell(b, 20.25, 0.25).cls, core::CellClass::kGround);
  BuildConfig off;
  off.min_decided_points = 0;  // the rule off: the scrap reads non-ground
  const auto b0 = build(pts, {0.0, 0.0, 3.0}, off);
  EXPECT_EQ(cell(b0, 30.25, 2.75).cls, core::CellClass::kNonGround);
  EXPECT_EQ(b0->stats().cells_undecided, 0U);
}

// --score-truth judges the labels by the truth of the survey points themselves. A road, a
// berm's face, and at its top a level lip whose points the truth calls ground (a bench floor's
// edge, the floor itself beyond it unseen): the builder calls the lip non-ground, as a berm's
// crest. The score counts exactly the lip's map points and cells wrong; points of the ignore
// band (class 3, the toe) count for neither side; and the truth changes no label.
TEST(MapBuilder, TheTruthScoreJudgesEachPointAndCellByTheSurveyPointsInIt) {
  Pts pts;
  std::vector<std::uint8_t> truth;
  // First, points the builder drops (closer than min_range): a truth looked up by the position
  // among the kept points instead of the frame's point index would be off by as many.
  surface(pts, 1.0F, 3.0F, -1.0F, 1.0F, 0.1F, [](float, float) { return 0.0F; });
  const std::size_t dropped = pts.size();
  truth.assign(dropped, 0x02);
  surface(pts, 10.0F, 26.0F, -4.0F, 4.0F, 0.1F, [](float x, float) {
    if (x < 24.0F) return 0.0F;   // road
    if (x < 25.5F) return x - 24.0F;  // face, 45 degrees
    return 1.5F;                   // the lip: 0.5 m level, nothing seen beyond
  });
  std::size_t lip = 0, toe = 0;
  for (std::size_t i = dropped; i < pts.size(); ++i) {
    const Eigen::Vector3f& p = pts[i];
    if (p.x() >= 25.5F) {
      truth.push_back(0x01);
      ++lip;
    } else if (p.x() >= 23.8F && p.x() < 24.2F) {
      truth.push_back(0x03);  // the toe band
      ++toe;
    } else {
      truth.push_back(p.x() < 24.0F ? 0x81 : 0x02);
    }
  }
  ASSERT_GT(lip, 100U);
  ASSERT_GT(toe, 100U);
  const auto b = build(pts, {0.0, 0.0, 3.0}, {}, truth);
  const auto plain = build(pts, {0.0, 0.0, 3.0});
  ASSERT_NE(cell(b, 25.75, 0.25).cls, core::CellClass::kGround) << "the lip reads as a crest";
  const TruthScore& s = b->truth_score();
  // The lip's map points (voxel centroids at x >= 25.5, labelled non-ground) are the wrong ones.
  std::size_t lip_voxels = 0, toe_voxels = 0;
  for (const LabelledPoint& p : b->points()) {
    if (p.x >= 25.5F) ++lip_voxels;
    if (p.x >= 23.8F && p.x < 24.2F) ++toe_voxels;
  }
  ASSERT_GT(lip_voxels, 100U);
  EXPECT_EQ(s.points_scored - s.points_right, lip_voxels);
  EXPECT_EQ(s.points_scored + toe_voxels, b->points().size()) << "the toe band's voxels are not scored";
  // Cells: all 32 x 16 but the two rows holding the toe band's points (x 23.5 .. 24.5) are
  // scored; the lip's row (x 25.5 .. 26, 16 cells along y) is the only wrong one.
  EXPECT_EQ(s.cells_ignored, 2U * 16U);
  EXPECT_EQ(s.cells_scored, 30U * 16U);
  EXPECT_EQ(s.ground_as_nonground, 16U);
  EXPECT_EQ(s.nonground_as_ground, 0U);
  EXPECT_EQ(s.cells_right + s.ground_as_nonground, s.cells_scored);
  // Nothing else changes.
  EXPECT_EQ(plain->truth_score().points_scored, 0U);
  EXPECT_EQ(plain->truth_score().cells_scored, 0U);
  ASSERT_EQ(plain->points().size(), b->points().size());
  for (std::size_t i = 0; i < b->points().size(); ++i) {
    ASSERT_EQ(plain->points()[i].ground, b->points()[i].ground) << i;
  }
  ASSERT_EQ(plain->tiles().size(), b->tiles().size());
  for (std::size_t t = 0; t < b->tiles().size(); ++t) {
    EXPECT_EQ(core::encode_tile(plain->tiles()[t]), core::encode_tile(b->tiles()[t])) << "tile " << t;
  }
  EXPECT_EQ(s.frames_with_truth, 25U);
  EXPECT_EQ(plain->truth_score().frames_with_truth, 0U);
}

}  // namespace
}  // namespace pitseg::tools::map
