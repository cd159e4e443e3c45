#pragma once
/// @file
/// Writing a built map folder, summarising one, and rendering it top-down.

#include <string>
#include <vector>

#include "map/map_builder.hpp"
#include "pitseg/config/map_files.hpp"

namespace pitseg::tools::map {

/// Writes map.yaml, tiles/*.bin and tiles/*.pcd (labelled points: label 1 ground, 2 non-ground,
/// +4 on boundary cells). Throws naming the file on failure.
void write_map(const std::string& folder, const MapBuilder& builder, config::MapFolderInfo info);

/// Counts over every tile of a map folder (tiles that fail to load are listed in errors).
struct MapSummary {
  std::size_t tiles = 0, cells_known = 0, cells_ground = 0, cells_nonground = 0, cells_mixed = 0;
  std::size_t cells_boundary = 0, cells_interpolated = 0, boundary_points = 0;
  /// Cells class unknown that hold points: the survey saw them, too thinly for a class
  /// (pitseg map build's "undecided"). Not among cells_known.
  std::size_t cells_undecided = 0;
  double min_x = 0, min_y = 0, max_x = 0, max_y = 0, min_z = 0, max_z = 0;
  std::vector<std::string> errors;
};
[[nodiscard]] MapSummary summarise_map(const std::string& folder, const config::MapFolderInfo& info);

/// Renders the map top-down: shaded height, class tint, boundary cells highlighted; undecided
/// cells (seen, class unknown) in their own colour, land never seen left dark.
/// pixels_per_cell >= 1. Throws naming the file on failure.
void render_map_png(const std::string& folder, const config::MapFolderInfo& info,
                    const std::string& png, int pixels_per_cell = 2);

}  // namespace pitseg::tools::map
