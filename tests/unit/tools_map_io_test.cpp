// pitseg map info / map view on a hand-made map folder: every cell class is counted and drawn,
// and a cell the survey saw too thinly for a class (undecided) is told apart from land never seen.

#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>

#include "common/birdseye.hpp"
#include "map/map_io.hpp"
#include "pitseg/config/map_files.hpp"
#include "pitseg/core/map/tile.hpp"
#include "support/temp_dir.hpp"

namespace pitseg::tools::map {
namespace {

constexpr std::uint32_t kCells = 64;
constexpr float kCell = 0.5F;

// One 64 x 64 tile at the origin: a ground, a non-ground, a mixed and an undecided cell in a
// row; the rest never seen.
config::MapFolderInfo write_sample(const std::string& folder) {
  core::MapTile t;
  t.reset({0, 0}, kCells, kCell);
  auto set = [&](std::uint32_t cx, std::uint32_t cy, core::CellClass c, std::uint16_t count, float z) {
    const std::size_t i = std::size_t{cy} * kCells + cx;
    t.cell_class[i] = static_cast<std::uint8_t>(c);
    t.count[i] = count;
    t.z_min[i] = z;
    t.z_max[i] = z + 0.05F;
    if (c == core::CellClass::kGround || c == core::CellClass::kMixed) {
      t.ground_z[i] = z;
      t.ground_count[i] = count;
    }
  };
  set(40, 20, core::CellClass::kGround, 30, 1.0F);
  set(44, 20, core::CellClass::kNonGround, 12, 2.0F);
  set(48, 20, core::CellClass::kMixed, 20, 1.0F);
  set(52, 20, core::CellClass::kUnknown, 2, 5.0F);  // seen in two points, left unknown; the highest
  config::write_tile(folder, t);
  config::MapFolderInfo info;
  info.meta.origin = {-23.36, 119.73, 600.0};
  info.meta.cell_size = kCell;
  info.meta.tile_cells = kCells;
  info.meta.tiles = {t.key};
  config::save_map_info(folder, info);
  return info;
}

TEST(MapInfo, CountsUndecidedCellsApartFromKnownAndUnseen) {
  test::TempDir dir("map_io_info");
  const config::MapFolderInfo info = write_sample(dir.path().string());
  const MapSummary s = summarise_map(dir.path().string(), info);
  EXPECT_TRUE(s.errors.empty());
  EXPECT_EQ(s.tiles, 1U);
  EXPECT_EQ(s.cells_known, 3U);
  EXPECT_EQ(s.cells_ground, 1U);
  EXPECT_EQ(s.cells_nonground, 1U);
  EXPECT_EQ(s.cells_mixed, 1U);
  EXPECT_EQ(s.cells_undecided, 1U);  // the 4,091 cells never seen are in no count
  EXPECT_DOUBLE_EQ(s.min_z, 1.0);
  EXPECT_NEAR(s.max_z, 5.05, 1e-6);  // the undecided cell's points count in the map's extent
}

TEST(MapView, DrawsUndecidedCellsInTheirOwnColourAndLeavesUnseenLandDark) {
  test::TempDir dir("map_io_view");
  const config::MapFolderInfo info = write_sample(dir.path().string());
  const auto png = dir.path() / "map.png";
  constexpr int kPpc = 4;
  render_map_png(dir.path().string(), info, png.string(), kPpc);
  const RgbImage img = read_png(png);
  ASSERT_EQ(img.width, static_cast<int>(kCells) * kPpc);
  ASSERT_EQ(img.height, static_cast<int>(kCells) * kPpc);
  // Cell (cx, cy)'s centre pixel, north up.
  auto at = [&](int cx, int cy) { return img.at(cx * kPpc + kPpc / 2, (static_cast<int>(kCells) - 1 - cy) * kPpc + kPpc / 2); };
  const Rgb ground = at(40, 20), nonground = at(44, 20), undecided = at(52, 20), unseen = at(56, 20);
  EXPECT_GT(ground.g, ground.r + 40);
  EXPECT_GT(nonground.r, nonground.g + 40);
  EXPECT_GT(undecided.r, undecided.g + 40);  // magenta: red and blue over green
  EXPECT_GT(undecided.b, undecided.g + 40);
  EXPECT_NE(undecided, nonground);
  EXPECT_EQ(unseen, (Rgb{40, 40, 40}));  // the background
}

}  // namespace
}  // namespace pitseg::tools::map
