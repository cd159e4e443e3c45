#pragma once
/// @file
/// Region of interest from the map's road-boundary semantics (paper §2.2): boundary points near
/// the vehicle → 1 m raster storing their positions → flood fill from the vehicle's cell →
/// contour traced into an ordered polygon → offset in or out → live points marked inside.

#include <Eigen/Core>
#include <cstdint>
#include <span>
#include <vector>

#include "pitseg/core/map/tile.hpp"

namespace pitseg::core {

struct RoiConfig {
  float cell = 1.0F;            ///< raster step, metres (paper: 1 m)
  float ahead = 50.0F;          ///< window ahead of the vehicle, metres
  float behind = 10.0F;         ///< window behind
  float side = 50.0F;           ///< window to each side
  float boundary_radius = 60.0F;  ///< map boundary points searched within this radius
  float offset = 0.0F;          ///< grow (+) or shrink (−) the ROI, metres
  /// Closing of the boundary raster before the fill, metres: cells this close to a boundary
  /// block the fill, so a gap in a berm line up to about 2 × close_radius (at least
  /// 2 × close_radius − cell, however the gap falls on the raster) does not let the fill out;
  /// the region then grows back by the same distance to the berm toe. The price: a road
  /// narrower than about 2 × close_radius + 1.5 cells may break up into pockets on the raster
  /// when it runs at an angle to the heading (its free strip is too thin to stay 4-connected),
  /// and the ROI stops a few metres past the vehicle. 0 disables it.
  float close_radius = 2.5F;
  /// Land the map has never seen blocks the fill (extract()'s coverage), except within this
  /// distance of a vehicle that stands on such land itself, metres: where a survey started. Its
  /// forward-looking lidar saw the road from some 12 m ahead of the rear axle, in a wedge that
  /// widens from a point, and nothing under or behind the truck, so the map there begins 15-20 m
  /// ahead of the vehicle.
  float blind_radius = 25.0F;
  float registration_shrink = 1.5F;  ///< registration uses the ROI shrunk by this (paper: 1.5 m)
  std::size_t max_boundary_points = 40'000;  ///< bound on the points rasterised per frame
  std::size_t max_polygon_vertices = 4'000;  ///< bound on the traced outline
};

/// What the map knows, for the fill: whether the map has seen the ground at a map position.
class RoiCoverage {
 public:
  virtual ~RoiCoverage() = default;
  [[nodiscard]] virtual bool known(float mx, float my) const noexcept = 0;
};

/// Outcome of one extraction.
struct RoiStats {
  std::uint32_t boundary_points = 0;  ///< map boundary points used
  std::uint32_t boundary_cells = 0;
  std::uint32_t region_cells = 0;     ///< cells of the region: the fill and what grew back
  std::uint32_t polygon_vertices = 0;
  bool leaked = false;   ///< the region reached the window edge (open road, gap in the berm)
  /// The region reached the window's left or right edge: on a road running along the heading,
  /// a berm gap wider than the closing or no berm on that side (the road running out ahead or
  /// behind leaks only through those edges).
  bool leaked_sideways = false;
  std::uint32_t unmapped_cells = 0;   ///< cells blocked as land the map has never seen
  bool seeded = false;   ///< a seed cell was found (false: the vehicle sits on boundary cells)
  /// No free cell near the vehicle once closed (a road narrower than about 2 × close_radius):
  /// filled without the closing, as if close_radius were 0, so a berm gap can leak.
  bool closing_skipped = false;
  [[nodiscard]] float area_m2(float cell) const noexcept { return static_cast<float>(region_cells) * cell * cell; }
};

/// Not thread-safe (scratch state). Allocates in the constructor only.
class RoiExtractor {
 public:
  explicit RoiExtractor(const RoiConfig& config = {});

  /// Builds the ROI around the vehicle at map (vx, vy) heading yaw (radians, ENU, x = east).
  /// With `coverage`, cells in land the map has never seen (and whose four neighbours it has not
  /// seen either) block the fill: the region stops where the map does.
  RoiStats extract(std::span<const BoundaryPoint> boundary, double vx, double vy, double yaw,
                   const RoiCoverage* coverage = nullptr) noexcept;

  /// Point (map frame) inside the ROI grown/shrunk by `offset` metres (config().offset by default).
  [[nodiscard]] bool inside(float mx, float my) const noexcept { return inside(mx, my, config_.offset); }
  [[nodiscard]] bool inside(float mx, float my, float offset) const noexcept {
    float lx = 0, ly = 0;
    const std::int32_t c = cell_of(mx, my, lx, ly);
    return c >= 0 && exact(static_cast<std::size_t>(c), lx, ly, offset);
  }
  /// inside(mx, my) through a per-cell table extract() builds: a cell wholly inside or outside
  /// answers from the table; only cells the offset line crosses measure the distance. The same
  /// answer as inside(), at the cost of one look-up for most points (the per-point test of the
  /// background pass).
  [[nodiscard]] bool in_roi(float mx, float my) const noexcept {
    return lookup(table_label_, mx, my, config_.offset);
  }
  /// Inside the ROI shrunk by registration_shrink (paper §2.3's 1.5 m); tabled like in_roi().
  [[nodiscard]] bool inside_for_registration(float mx, float my) const noexcept {
    return lookup(table_registration_, mx, my, -config_.registration_shrink);
  }

  /// The ordered outline of the flood-filled region (offset 0), vehicle heading frame
  /// (x forward, y left, metres), counter-clockwise; vertices next to boundary cells sit on the
  /// stored boundary positions.
  [[nodiscard]] std::span<const Eigen::Vector2f> polygon() const noexcept {
    return {polygon_.data(), polygon_size_};
  }
  [[nodiscard]] const RoiConfig& config() const noexcept { return config_; }
  [[nodiscard]] const RoiStats& stats() const noexcept { return stats_; }

 private:
  void to_local(float mx, float my, float& lx, float& ly) const noexcept;
  void trace_outline() noexcept;
  void build_table(std::vector<std::uint8_t>& table, float offset) const noexcept;

  // Raster cell of a map point (-1: outside the window, or NaN); its heading-frame position.
  [[nodiscard]] std::int32_t cell_of(float mx, float my, float& lx, float& ly) const noexcept {
    const float dx = mx - fvx_, dy = my - fvy_;
    lx = fc_ * dx + fs_ * dy;
    ly = -fs_ * dx + fc_ * dy;
    const float gx = (lx - x0_) * inv_cell_;
    const float gy = (ly - y0_) * inv_cell_;
    if (!(gx >= 0.0F && gy >= 0.0F)) return -1;  // also NaN
    const auto ix = static_cast<int>(gx);
    const auto iy = static_cast<int>(gy);
    if (ix >= nx_ || iy >= ny_) return -1;
    return iy * nx_ + ix;
  }
  // The ROI test of a point in cell c at heading-frame (lx, ly), grown/shrunk by offset.
  [[nodiscard]] bool exact(std::size_t c, float lx, float ly, float offset) const noexcept {
    const std::uint8_t st = state_[c] & 0x0F;
    const std::int32_t nb = nearest_[c];
    if (st == 2) {  // region
      if (offset >= 0.0F || nb < 0) return true;
      const float ex = lx - bsum_x_[static_cast<std::size_t>(nb)];
      const float ey = ly - bsum_y_[static_cast<std::size_t>(nb)];
      return ex * ex + ey * ey >= offset * offset;
    }
    if (offset <= 0.0F || nb < 0) return false;
    if ((state_[static_cast<std::size_t>(nb)] & 0x10) == 0) return false;  // touches the region
    const float ex = lx - bsum_x_[static_cast<std::size_t>(nb)];
    const float ey = ly - bsum_y_[static_cast<std::size_t>(nb)];
    return ex * ex + ey * ey <= offset * offset;
  }
  [[nodiscard]] bool lookup(const std::vector<std::uint8_t>& table, float mx, float my,
                            float offset) const noexcept {
    float lx = 0, ly = 0;
    const std::int32_t c = cell_of(mx, my, lx, ly);
    if (c < 0) return false;
    const std::uint8_t v = table[static_cast<std::size_t>(c)];
    return v == kTableMixed ? exact(static_cast<std::size_t>(c), lx, ly, offset) : v != 0;
  }
  static constexpr std::uint8_t kTableMixed = 2;  // table entries: 0 out, 1 in, 2 measure

  RoiConfig config_;
  int nx_ = 0, ny_ = 0;          // raster size (x forward, y left)
  float x0_ = 0, y0_ = 0;        // local coordinates of cell (0, 0)'s corner
  double vx_ = 0, vy_ = 0, c_ = 1, s_ = 0;  // pose of the heading frame
  float fvx_ = 0, fvy_ = 0, fc_ = 1, fs_ = 0, inv_cell_ = 1;  // the same, for the per-point test
  std::vector<std::uint8_t> state_;    // 0 free, 1 boundary, 2 region, 3 closed (blocked free), 4 unmapped
  std::vector<float> bsum_x_, bsum_y_; // boundary position sums per cell (local frame)
  std::vector<std::uint16_t> bcount_;
  std::vector<std::int32_t> nearest_;  // per cell: nearest boundary cell index (-1 none)
  std::vector<std::int32_t> queue_;
  std::vector<std::int32_t> grow_from_;
  std::vector<std::uint8_t> table_label_, table_registration_;  // per cell, see in_roi()  // per grown-back cell: the filled cell it grew from
  std::vector<Eigen::Vector2f> polygon_;
  std::size_t polygon_size_ = 0;
  RoiStats stats_;
};

}  // namespace pitseg::core
