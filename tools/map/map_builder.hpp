#pragma once
/// @file
/// Offline map building (DESIGN.md "Offline map building", paper §2.2–2.4): deskewed survey
/// frames accumulated in the site's ENU frame as voxels, transient voxels removed, every map
/// point labelled ground / non-ground, road boundaries extracted, rasters precomputed per tile.

#include <cstdint>
#include <functional>
#include <memory>
#include <span>
#include <string>
#include <vector>

#include "pitseg/core/frame.hpp"
#include "pitseg/core/map/tile.hpp"
#include "pitseg/core/pose.hpp"
#include "pitseg/core/rig.hpp"

namespace pitseg::tools::map {

struct BuildConfig {
  float cell = 0.5F;                ///< raster cell, metres
  std::uint32_t tile_cells = 128;   ///< cells per tile side (power of two)
  float voxel = 0.15F;              ///< accumulation voxel, metres
  float min_range = 8.0F;           ///< points closer are dropped: the truck itself, exhaust, dust (surfaces are seen from farther first)
  float max_range = 120.0F;         ///< points farther are too sparse/noisy to map
  // Transient removal: a voxel must be seen over some time or on several passes.
  float transient_voxel = 0.6F;     ///< the confirmation test runs on voxels this size
  float min_span_s = 1.5F;          ///< seen over at least this long (moving objects pass faster)
  std::uint16_t min_hits = 3;       ///< and in at least this many frames
  float dense_range = 20.0F;        ///< voxels seen this close must be hit in most frames...
  std::uint16_t min_hits_dense = 5; ///< ...in at least this many frames...
  float min_hit_ratio = 0.5F;       ///< ...and this share of the frames since first seen (dust)
  // Ground labelling.
  float max_ground_slope_deg = 15.0F;  ///< steeper lowest surface: berm face, wall, pile (not drivable)
  float ground_band = 0.15F;        ///< above the lowest surface within this (+ slope): ground
  float max_step = 0.30F;           ///< height step between neighbours that breaks ground regions
  float min_region_width = 1.0F;    ///< flat strips narrower than this (berm crests) are not ground
  float min_region_area = 250.0F;   ///< flat regions off the survey route need this area, m²...
  float min_foot_area = 4.0F;       ///< ...or this much at the foot of rising terrain (benches, setbacks)
  float scrap_radius = 6.0F;        ///< level scraps of far ground join accepted ground this near...
  float scrap_grade = 0.10F;        ///< ...within max_step plus this rise per metre (the steepest road grade)
  // A cell's ground plane: a least-squares fit to its ground points, with a Gaussian prior on
  // its gradient: the lowest surface's slope over the 3x3 cells around it (or over a crest row's
  // floor side, or the interpolated slope of a refilled hole; level where those are too steep
  // for ground). A sparse far cell's points often lie on one or two scan lines across it, and a
  // free fit tilts the plane at random about them. The prior weighs as much as some 17 evenly
  // spread points of a 0.5 m cell, so it makes up about half of even a dense cell's gradient:
  // over the 3x3 cells the road's slope is measured better than within one.
  float plane_point_sigma = 0.03F;     ///< height noise per point, m
  float plane_gradient_sigma = 0.05F;  ///< the prior's 1σ, rise per metre
  // Boundaries and holes.
  float boundary_rise = 0.30F;      ///< a neighbour this much higher makes a ground cell a road edge
  float fill_radius = 4.0F;         ///< ground planes are interpolated into enclosed holes this wide
  /// Fewer points than this (a plane's least), all level, not ground, nothing lower beside: the
  /// cell is written unknown (undecided()), not non-ground.
  std::uint32_t min_decided_points = 4;
};

/// Counters of one build.
struct BuildStats {
  std::uint64_t frames = 0, points_in = 0, points_used = 0;
  std::uint64_t voxels = 0, voxels_transient = 0;
  std::uint64_t cells_ground = 0, cells_nonground = 0, cells_mixed = 0, cells_interpolated = 0;
  std::uint64_t cells_boundary = 0, boundary_points = 0, tiles = 0;
  std::uint64_t ledges = 0;  ///< narrow level strips between a rise and a fall taken as ground
  std::uint64_t cells_refilled = 0;  ///< enclosed cells whose own top lies at the ground's level
  std::uint64_t cells_scraps = 0;    ///< lone level cells of far ground at the level of ground near them
  std::uint64_t cells_crest = 0;     ///< level cells before a crest, level with the ground beside them
  std::uint64_t cells_floor_side = 0; ///< ground crest rows flat by their floor side (a face falling away beside them)
  std::uint64_t cells_toe = 0;       ///< cells at a toe whose points all lie level with the ground beside them
  std::uint64_t cells_toe_layer = 0; ///< cells at a wall's toe given a ground layer under the face's foot
  std::uint64_t cells_undecided = 0; ///< cells seen in a few level points that no rule made ground: written unknown
  std::uint64_t packets_without_pose = 0, frames_without_pose = 0;
};

/// The labels scored against the truth of the survey points themselves (simulated surveys, whose
/// truth/NNNNNN.label gives each point's class): a map point (voxel) is right when its label is
/// the class most of the survey points in it carry; a cell, when its class is the class most of
/// the survey points in it carry. Unlike `pitseg map score`, which takes the truth of the highest
/// surface at the cell's centre, this judges what the survey saw: a cell straddling a face's crest
/// whose centre lies on the unseen bench floor beyond is judged by the face points seen in it.
/// - Ignore-band points (class 3) count for neither side: a voxel of 1 ground and 9 ignore-band
///   points is scored as ground. A cell holding any ignore-band point is not scored (the toe band,
///   which `pitseg map score` leaves out too).
/// - Ties are not scored, so cells without points (interpolated ground, which `map score` does
///   score) never are; nor are the points of voxels the transient test removed.
/// - Mixed cells count as non-ground, as in `pitseg map score`.
struct TruthScore {
  std::uint64_t points_scored = 0, points_right = 0;
  std::uint64_t cells_scored = 0, cells_right = 0;
  std::uint64_t ground_as_nonground = 0, nonground_as_ground = 0;
  std::uint64_t cells_undecided = 0;  ///< written unknown though their points carry a class (not scored)
  std::uint64_t cells_ignored = 0;    ///< holding ignore-band points (not scored)
  std::uint64_t frames_with_truth = 0;  ///< frames add_frame() was given truth labels for
};

/// A map point after labelling (voxel centroid), map frame.
struct LabelledPoint {
  float x, y, z;
  std::uint8_t ground;    ///< 1 ground, 2 non-ground
  std::uint8_t boundary;  ///< 1 when its cell is a boundary cell
};

/// Not thread-safe. Memory grows with the surveyed area (voxels), not with the frame count.
class MapBuilder {
 public:
  MapBuilder(const BuildConfig& config, const core::Rig& rig);
  ~MapBuilder();

  /// Deskews one survey frame with the poses and accumulates it. pass numbers the survey
  /// recording (0..7). Returns false when the frame had no usable pose. truth, when given, holds
  /// the simulator's truth label byte of each of the frame's points (same index): it feeds
  /// truth_score() and changes nothing else.
  bool add_frame(const core::FrameView& frame, const core::PoseBuffer& poses, int pass,
                 std::span<const std::uint8_t> truth = {});

  /// Labels, extracts boundaries and builds the tiles. Call once.
  void finish();

  [[nodiscard]] const std::vector<core::MapTile>& tiles() const noexcept;
  [[nodiscard]] const std::vector<LabelledPoint>& points() const noexcept;
  [[nodiscard]] const BuildStats& stats() const noexcept;
  /// After finish(): the labels against the survey points' truth (all zero without truth).
  [[nodiscard]] const TruthScore& truth_score() const noexcept;
  [[nodiscard]] const BuildConfig& config() const noexcept;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace pitseg::tools::map
