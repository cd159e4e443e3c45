// map.yaml: a map folder's metadata parses, and every bad field is an error naming the file,
// the line and the field (cases found by fuzz_map_yaml included).
#include <gtest/gtest.h>

#include <string>

#include "pitseg/config/map_files.hpp"

namespace pitseg::config {
namespace {

const std::string kGood =
    "format: pitseg-map\nformat_version: 1\norigin:\n  latitude_deg: -23.36\n  longitude_deg: 119.73\n"
    "  height_m: 600\ncell_size_m: 0.5\ntile_cells: 128\ntiles:\n  - [0, 0]\n  - [-1, 2]\n"
    "inputs: [a.pcap]\nbuild: {tool: pitseg}\n";

TEST(MapYaml, Parses) {
  const MapFolderInfo info = parse_map_info(kGood, "map.yaml");
  EXPECT_DOUBLE_EQ(info.meta.origin.longitude_deg, 119.73);
  EXPECT_EQ(info.meta.tile_cells, 128U);
  ASSERT_EQ(info.meta.tiles.size(), 2U);
  EXPECT_EQ(info.meta.tiles[1].ty, 2);
  ASSERT_EQ(info.inputs.size(), 1U);
  EXPECT_EQ(info.build.at("tool"), "pitseg");
}

void expect_error(const std::string& from, const std::string& to, const std::string& needle) {
  std::string yaml = kGood;
  const auto at = yaml.find(from);
  ASSERT_NE(at, std::string::npos) << from;
  yaml.replace(at, from.size(), to);
  try {
    (void)parse_map_info(yaml, "site/map.yaml");
    FAIL() << "no error for " << to;
  } catch (const std::runtime_error& e) {
    const std::string what = e.what();
    EXPECT_EQ(what.rfind("site/map.yaml:", 0), 0U) << what;
    EXPECT_NE(what.find(needle), std::string::npos) << what;
  }
}

TEST(MapYaml, ErrorsNameFileLineAndField) {
  expect_error("longitude_deg: 119.73", "longitude_deg: 199", ":5: origin.longitude_deg: outside");
  expect_error("latitude_deg: -23.36", "latitude_deg: .nan", "origin.latitude_deg");
  expect_error("height_m: 600", "height_m: .inf", "origin.height_m: not finite");
  expect_error("tile_cells: 128", "tile_cells: 100", "tile_cells: not a power of two");
  expect_error("- [-1, 2]", "- [, 2]", "tiles: expected [tx, ty] of 32-bit integers");
  expect_error("- [-1, 2]", "- [-1, 4294967296]", "tiles: expected [tx, ty] of 32-bit");
  expect_error("inputs: [a.pcap]", "inputs: [{a: 1}]", "inputs: expected a list of names");
  expect_error("build: {tool: pitseg}", "build: {tool: [1]}", "build: expected a mapping");
  expect_error("cell_size_m: 0.5", "cell_size_m: 0", "cell_size_m");
}

}  // namespace
}  // namespace pitseg::config
