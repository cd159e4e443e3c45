#pragma once
/// @file
/// A map folder on disk (docs/formats.md "Map folder"): map.yaml + tiles/tile_<tx>_<ty>.bin
/// (+ .pcd views). Errors name the file (and for map.yaml the line and field).

#include <map>
#include <string>
#include <vector>

#include "pitseg/core/map/prior_map.hpp"
#include "pitseg/core/map/tile.hpp"

namespace pitseg::config {

/// Everything map.yaml holds.
struct MapFolderInfo {
  core::MapMetadata meta;
  std::vector<std::string> inputs;            ///< recordings the map was built from
  std::map<std::string, std::string> build;   ///< tool version, date, counts, settings
};

/// Reads <folder>/map.yaml. Throws std::runtime_error("<file>:<line>: <field>: <problem>").
[[nodiscard]] MapFolderInfo load_map_info(const std::string& folder);
/// Same, from the text of a map.yaml (file is used in messages).
[[nodiscard]] MapFolderInfo parse_map_info(const std::string& yaml_text, const std::string& file);
/// Writes <folder>/map.yaml (creates the folder).
void save_map_info(const std::string& folder, const MapFolderInfo& info);

[[nodiscard]] std::string tile_path(const std::string& folder, core::TileKey key);
/// Writes one tile file; throws naming the file.
void write_tile(const std::string& folder, const core::MapTile& tile);

/// Loads tiles from <folder>/tiles/.
class FileTileLoader final : public core::TileLoader {
 public:
  explicit FileTileLoader(std::string folder) : folder_(std::move(folder)) {}
  std::string load(core::TileKey key, std::vector<std::uint8_t>& bytes) override;
  [[nodiscard]] std::string name(core::TileKey key) const override;

 private:
  std::string folder_;
};

}  // namespace pitseg::config
