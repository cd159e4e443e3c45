#pragma once
/// @file
/// A map against the simulator's truth: cell classes against the top-down truth raster, boundary
/// points against the true road edges (issue "the prior map": >= 99.5 % of cells right; boundary
/// error median and p95).

#include <string>
#include <vector>

#include "pitseg/config/map_files.hpp"

namespace pitseg::tools::map {

struct MapScore {
  std::size_t cells_scored = 0;       ///< map cells with a truth class of ground or non-ground
  std::size_t cells_right = 0;
  std::size_t ground_as_nonground = 0;  ///< truth ground, map non-ground / mixed
  std::size_t nonground_as_ground = 0;  ///< truth non-ground, map ground
  std::size_t cells_ignored = 0;      ///< truth ignore band or nothing there
  /// Cells the survey saw that the map left unknown (too few level points to decide), by truth
  /// class; not in cells_scored. Counted as wrong they would give accuracy_with_undecided().
  std::size_t undecided_ground = 0, undecided_nonground = 0;
  std::size_t boundary_points = 0;    ///< map boundary points within `near` of a true road edge
  std::size_t boundary_far = 0;       ///< map boundary points farther (walls, drops, bench edges)
  double boundary_median = 0.0, boundary_p95 = 0.0;  ///< metres
  /// Share of the true edge samples seen (a map boundary point within 6 m) with one within 1 m.
  double edge_covered = 0.0;
  /// The other way round: from each seen true edge sample to the nearest map boundary point
  /// (metres). Gaps in the line at the road's edge count here, up to the 6 m that makes a sample
  /// seen (a longer gap's middle is unseen, as for edge_covered); a second line behind a berm
  /// counts only where it is the nearest.
  double edge_median = 0.0, edge_p95 = 0.0;
  [[nodiscard]] double accuracy() const noexcept {
    return cells_scored == 0 ? 0.0 : static_cast<double>(cells_right) / static_cast<double>(cells_scored);
  }
  [[nodiscard]] double accuracy_with_undecided() const noexcept {
    const std::size_t n = cells_scored + undecided_ground + undecided_nonground;
    return n == 0 ? 0.0 : static_cast<double>(cells_right) / static_cast<double>(n);
  }
};

/// truth_dir is the survey's truth/ folder (topdown.raster, road_boundary.csv). Only the area the
/// survey drive actually saw counts (cells the map knows). Throws naming missing files.
/// png: when not empty, a top-down picture of the cell errors (north up, 2 px per cell).
/// csv: when not empty, one row per scored cell: where it is, what the truth says (class,
/// semantic, height, local slope of the truth heights, distance to the nearest true road edge)
/// and what the map says (class, flags, point counts, ground height, point height range), to
/// find where the wrong cells are. Columns are named in the header row.
[[nodiscard]] MapScore score_map(const std::string& map_folder, const config::MapFolderInfo& info,
                                 const std::string& truth_dir, double near = 3.0, const std::string& png = "",
                                 const std::string& csv = "");

}  // namespace pitseg::tools::map
