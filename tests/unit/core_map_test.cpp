// Map tiles: round trip and corruption; the runtime map: lazy loading, eviction, bounded memory,
// named errors, O(1) cells, boundary points.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>

#include "pitseg/core/map/prior_map.hpp"
#include "pitseg/core/map/tile.hpp"
#include "support/synthetic_world.hpp"

namespace pitseg::core {
namespace {

MapTile sample_tile() {
  MapTile t;
  t.reset({3, -2}, 16, 0.5F);
  for (std::size_t i = 0; i < t.size(); ++i) {
    t.ground_z[i] = 0.01F * static_cast<float>(i);
    t.ground_gx[i] = 0.03F;
    t.ground_var[i] = 1e-4F;
    t.count[i] = static_cast<std::uint16_t>(i % 7);
    t.cell_class[i] = static_cast<std::uint8_t>(i % 4);
    t.flags[i] = (i % 5 == 0) ? kCellBoundary : 0;
  }
  t.boundary.push_back({1.0F, 2.0F, 3.0F});
  t.boundary.push_back({-4.0F, 5.5F, 0.25F});
  return t;
}

TEST(MapTile, RoundTripKeepsEveryLayer) {
  const MapTile t = sample_tile();
  const auto bytes = encode_tile(t);
  MapTile back;
  ASSERT_EQ(decode_tile(bytes, back), "");
  EXPECT_EQ(back.key, t.key);
  EXPECT_EQ(back.cells, 16U);
  EXPECT_FLOAT_EQ(back.cell_size, 0.5F);
  EXPECT_EQ(back.ground_z, t.ground_z);
  EXPECT_EQ(back.ground_gx, t.ground_gx);
  EXPECT_EQ(back.count, t.count);
  EXPECT_EQ(back.cell_class, t.cell_class);
  EXPECT_EQ(back.flags, t.flags);
  ASSERT_EQ(back.boundary.size(), 2U);
  EXPECT_FLOAT_EQ(back.boundary[1].y, 5.5F);
  ASSERT_EQ(back.runtime.size(), back.size());
  for (std::size_t i = 0; i < back.size(); ++i) {  // the packed runtime layer mirrors the layers
    EXPECT_EQ(back.runtime[i].gx, t.ground_gx[i]);
    EXPECT_EQ(back.runtime[i].cell_class, t.cell_class[i]);
  }
}

TEST(MapTile, CorruptionIsAClearError) {
  const auto good = encode_tile(sample_tile());
  MapTile out;
  auto bytes = good;
  bytes[kTileHeaderSize + 100] ^= 0xFF;
  EXPECT_NE(decode_tile(bytes, out).find("CRC"), std::string::npos);
  bytes = good;
  bytes.resize(bytes.size() - 10);
  EXPECT_NE(decode_tile(bytes, out).find("truncated"), std::string::npos);
  bytes = good;
  bytes[4] = 9;  // version
  EXPECT_NE(decode_tile(bytes, out).find("version 9"), std::string::npos);
  bytes = good;
  bytes[0] = 'X';
  EXPECT_NE(decode_tile(bytes, out).find("magic"), std::string::npos);
  EXPECT_NE(decode_tile(std::span<const std::uint8_t>(good.data(), 10), out).find("truncated"),
            std::string::npos);
  bytes = good;
  bytes[16] = 0;  // cells = 0 (header inconsistent)
  bytes[17] = 0;
  EXPECT_FALSE(decode_tile(bytes, out).empty());
}

TEST(PriorMap, LoadsNearTilesEvictsFarOnesAndStaysBounded) {
  test::Road road;
  test::MemoryTiles store;
  // A 2 km long road: 63 tiles of 32 m; the window must never hold more than 5x5.
  const MapMetadata meta = test::build_map(road, store, 0, 2000, -16, 15.9, 0.5F, 64);
  PriorMapConfig cfg;
  cfg.window_tiles = 5;
  cfg.load_radius = 60.0;
  cfg.max_loads_per_update = 100;
  PriorMap map(meta, store, cfg);
  std::size_t max_loaded = 0;
  for (double x = 0; x < 2000; x += 10) {
    (void)map.update(x, 0.0);
    max_loaded = std::max(max_loaded, map.tiles_loaded());
    const CellRef c = map.cell(static_cast<float>(x), 0.2F);
    ASSERT_TRUE(c.loaded()) << x;
    ASSERT_TRUE(c.has_ground());
    EXPECT_NEAR(c.ground_at(static_cast<float>(x), 0.2F), road.road_z(x, 0.2), 1e-3);
  }
  EXPECT_LE(max_loaded, 25U);
  EXPECT_TRUE(map.errors().empty());
  // Far away: nothing loaded there.
  EXPECT_FALSE(map.cell(0.0F, 0.0F).loaded());
}

TEST(PriorMap, PrefetchBetweenFramesKeepsTileLoadsOffTheFrames) {
  // As pitsegd drives it: each frame's own update(), then a small prefetch after publishing.
  // Driving 2 km at 30 km/h (0.83 m a frame), no frame loads a tile itself (that load would be
  // on the latency path), and no tile is loaded twice (the prefetch's margin and the eviction's
  // hysteresis keep them from undoing each other).
  test::Road road;
  test::MemoryTiles store;
  const MapMetadata meta = test::build_map(road, store, 0, 2000, -16, 15.9, 0.5F, 64);
  PriorMapConfig cfg;
  cfg.window_tiles = 9;
  cfg.load_radius = 100.0;
  PriorMap map(meta, store, cfg);
  (void)map.load_all_near(0.0, 0.0);  // start-up
  std::size_t frame_loads = 0, loads = map.tiles_loaded(), evictions = 0;
  for (double x = 0; x < 1900; x += 0.83) {
    const MapUpdate f = map.update(x, 0.0);
    frame_loads += f.loaded;
    evictions += f.evicted;
    const MapUpdate p = map.update(x, 0.0, 2);
    loads += p.loaded + f.loaded;
    evictions += p.evicted;
    ASSERT_TRUE(map.cell(static_cast<float>(x + 90.0), 0.2F).loaded()) << x;
  }
  EXPECT_EQ(frame_loads, 0U);
  EXPECT_EQ(loads, meta.tiles.size());  // every tile of the road once
  EXPECT_EQ(evictions + map.tiles_loaded(), loads);
}

TEST(PriorMap, GroundPossibleNeverMissesGroundInTheSquare) {
  // The coarse block test before the off-map neighbourhood search: "false" must be exact (no
  // cell of the square has ground), checked by brute force around and beyond a mapped road.
  test::Road road;
  test::MemoryTiles store;
  const MapMetadata meta = test::build_map(road, store, 0, 200, -16, 15.9, 0.5F, 64);
  PriorMapConfig cfg;
  cfg.max_loads_per_update = 100;
  PriorMap map(meta, store, cfg);
  (void)map.update(100.0, 0.0);
  const PriorMap::Lookup at = map.lookup();
  std::size_t skipped = 0, checked = 0;
  for (std::int32_t gy = -80; gy <= 80; gy += 3) {
    for (std::int32_t gx = -60; gx <= 480; gx += 7) {
      for (const std::int32_t r : {1, 4, 9}) {
        bool any = false;
        for (std::int32_t dy = -r; dy <= r && !any; ++dy) {
          for (std::int32_t dx = -r; dx <= r && !any; ++dx) any = at.at(gx + dx, gy + dy).has_ground();
        }
        const bool possible = at.ground_possible(gx, gy, r);
        ++checked;
        if (!possible) {
          ++skipped;
          ASSERT_FALSE(any) << gx << "," << gy << " r " << r;
        }
        if (any) {
          ASSERT_TRUE(possible) << gx << "," << gy << " r " << r;
        }
      }
    }
  }
  EXPECT_GT(skipped, checked / 4);  // it does skip: most of this area is off the road
}

TEST(PriorMap, CorruptTileIsNamedAndTheRestServes) {
  test::Road road;
  test::MemoryTiles store;
  const MapMetadata meta = test::build_map(road, store, 0, 100, -16, 15.9, 0.5F, 64);
  store.bytes[{1, 0}][kTileHeaderSize + 7] ^= 0x55;
  store.bytes.erase({2, -1});
  PriorMapConfig cfg;
  cfg.max_loads_per_update = 100;
  PriorMap map(meta, store, cfg);
  (void)map.update(40.0, 0.0);
  ASSERT_EQ(map.errors().size(), 2U);
  std::string all = map.errors()[0] + map.errors()[1];
  EXPECT_NE(all.find("mem:1,0: tile CRC mismatch"), std::string::npos) << all;
  EXPECT_NE(all.find("mem:2,-1: missing tile"), std::string::npos) << all;
  EXPECT_TRUE(map.cell(10.0F, 0.0F).loaded());    // tile (0, 0)
  EXPECT_FALSE(map.cell(40.0F, 1.0F).loaded());   // the corrupt tile (1, 0)
  // Failed tiles are not retried every frame.
  (void)map.update(40.0, 0.0);
  EXPECT_EQ(map.errors().size(), 2U);
}

TEST(PriorMap, LoadBudgetSpreadsWorkOverFrames) {
  test::Road road;
  test::MemoryTiles store;
  const MapMetadata meta = test::build_map(road, store, 0, 200, -16, 15.9, 0.5F, 64);
  PriorMapConfig cfg;
  cfg.max_loads_per_update = 1;
  PriorMap map(meta, store, cfg);
  const MapUpdate u = map.update(50.0, 1.0);
  EXPECT_EQ(u.loaded, 1U);
  EXPECT_GT(u.pending, 0U);
  EXPECT_TRUE(map.cell(50.0F, 1.0F).loaded());  // the nearest tile comes first
}

TEST(PriorMap, BoundaryPointsWithinRadius) {
  test::Road road;
  test::MemoryTiles store;
  const MapMetadata meta = test::build_map(road, store, 0, 200, -16, 15.9, 0.5F, 64);
  PriorMapConfig cfg;
  cfg.max_loads_per_update = 100;
  PriorMap map(meta, store, cfg);
  (void)map.update(100.0, 0.0);
  std::vector<BoundaryPoint> out(10000);
  const std::size_t n = map.boundary_near(100.0F, 0.0F, 30.0F, out);
  EXPECT_GT(n, 100U);
  for (std::size_t i = 0; i < n; ++i) {
    EXPECT_LE(std::hypot(out[i].x - 100.0F, out[i].y), 30.0F);
    EXPECT_NEAR(std::abs(out[i].y), road.half_width - 0.25, 0.3);
  }
  // The caller's capacity bounds the output.
  std::vector<BoundaryPoint> small(5);
  EXPECT_EQ(map.boundary_near(100.0F, 0.0F, 30.0F, small), 5U);
}

TEST(PriorMap, NegativeCoordinatesMapToTheRightCells) {
  test::Road road;
  test::MemoryTiles store;
  const MapMetadata meta = test::build_map(road, store, -100, 0, -16, 15.9, 0.5F, 64);
  PriorMapConfig cfg;
  cfg.max_loads_per_update = 100;
  PriorMap map(meta, store, cfg);
  (void)map.update(-50.0, 0.0);
  const CellRef c = map.cell(-0.1F, -0.1F);
  ASSERT_TRUE(c.loaded());
  EXPECT_FLOAT_EQ(c.cx, -0.25F);
  EXPECT_FLOAT_EQ(c.cy, -0.25F);
}

// Found by fuzz_map_tile: a tile without boundary points (memcpy into an empty layer), a corrupt
// tile's NaN boundary point passing the radius test, positions beyond the int32 tile keys.
TEST(PriorMap, SurvivesEmptyLayersNanBoundaryAndFarPositions) {
  MapTile t = sample_tile();
  t.key = {0, 0};
  t.boundary.clear();
  MapTile back;
  ASSERT_EQ(decode_tile(encode_tile(t), back), "");
  EXPECT_TRUE(back.boundary.empty());

  const float nan = std::numeric_limits<float>::quiet_NaN();
  t.boundary = {{nan, 1.0F, 0.0F}, {1.0F, nan, 0.0F}, {1.0F, 1.0F, 0.0F}};
  test::MemoryTiles store;
  store.bytes[{0, 0}] = encode_tile(t);
  MapMetadata meta;
  meta.cell_size = 0.5F;
  meta.tile_cells = 16;
  meta.tiles = {{0, 0}};
  PriorMap map(meta, store);
  EXPECT_EQ(map.load_all_near(4.0, 4.0).loaded, 1U);
  std::vector<BoundaryPoint> out(8);
  ASSERT_EQ(map.boundary_near(0.0F, 0.0F, 5.0F, out), 1U);
  EXPECT_EQ(out[0].x, 1.0F);

  EXPECT_EQ(meta.tile_of(1e300, -1e300).tx, std::numeric_limits<std::int32_t>::max());
  EXPECT_EQ(meta.tile_of(1e300, -1e300).ty, std::numeric_limits<std::int32_t>::min());
  const MapUpdate far = map.update(1e15, 0.0);  // off every map: the window empties
  EXPECT_EQ(far.evicted, 1U);
  EXPECT_EQ(map.tiles_loaded(), 0U);
  EXPECT_EQ(map.update(std::nan(""), 0.0).loaded, 0U);
  EXPECT_EQ(map.load_all_near(4.0, 4.0).loaded, 1U);  // and back
}

}  // namespace
}  // namespace pitseg::core
