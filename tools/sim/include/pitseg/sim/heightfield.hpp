#pragma once
/// @file
/// A 2.5-D terrain: heights at grid nodes (bilinear inside cells), a semantic id and truth flags
/// per node, and a max-height mip pyramid for fast ray casting. Immutable after build_mips();
/// const methods are thread-safe.

#include <cstddef>
#include <cstdint>
#include <vector>

#include "pitseg/sim/semantics.hpp"

namespace pitseg::sim {

/// Per-node truth flags.
inline constexpr std::uint8_t kFlagClassMask = 0x03;  ///< 1 ground, 2 non-ground, 3 ignore
inline constexpr std::uint8_t kFlagDrivable = 0x80;   ///< inside the true drivable road

struct TerrainHit {
  double t = 0.0;                  ///< ray parameter (metres along a unit direction)
  double nx = 0.0, ny = 0.0, nz = 1.0;  ///< surface normal, unit
  std::size_t node = 0;            ///< nearest node: semantic / flag lookup
};

class Heightfield {
 public:
  /// cells_x x cells_y cells of size cell metres; node (0, 0) at (x0, y0).
  Heightfield(double x0, double y0, double cell, std::size_t cells_x, std::size_t cells_y);

  [[nodiscard]] double x0() const noexcept { return x0_; }
  [[nodiscard]] double y0() const noexcept { return y0_; }
  [[nodiscard]] double cell() const noexcept { return cell_; }
  [[nodiscard]] std::size_t nodes_x() const noexcept { return nx_ + 1; }
  [[nodiscard]] std::size_t nodes_y() const noexcept { return ny_ + 1; }
  [[nodiscard]] std::size_t node_count() const noexcept { return h_.size(); }
  [[nodiscard]] std::size_t index(std::size_t i, std::size_t j) const noexcept {
    return j * (nx_ + 1) + i;
  }
  [[nodiscard]] double node_x(std::size_t i) const noexcept { return x0_ + cell_ * static_cast<double>(i); }
  [[nodiscard]] double node_y(std::size_t j) const noexcept { return y0_ + cell_ * static_cast<double>(j); }

  [[nodiscard]] std::vector<float>& heights() noexcept { return h_; }
  [[nodiscard]] const std::vector<float>& heights() const noexcept { return h_; }
  [[nodiscard]] std::vector<std::uint8_t>& semantics() noexcept { return sem_; }
  [[nodiscard]] const std::vector<std::uint8_t>& semantics() const noexcept { return sem_; }
  [[nodiscard]] std::vector<std::uint8_t>& flags() noexcept { return flags_; }
  [[nodiscard]] const std::vector<std::uint8_t>& flags() const noexcept { return flags_; }

  /// Builds the max-height pyramid; call after the heights are final.
  void build_mips();

  [[nodiscard]] bool contains(double x, double y) const noexcept;
  /// Bilinear height (clamped to the grid).
  [[nodiscard]] double height(double x, double y) const noexcept;
  /// Index of the node nearest to (x, y) (clamped).
  [[nodiscard]] std::size_t nearest_node(double x, double y) const noexcept;
  [[nodiscard]] Semantic semantic_at(double x, double y) const noexcept {
    return static_cast<Semantic>(sem_[nearest_node(x, y)]);
  }
  [[nodiscard]] std::uint8_t flags_at(double x, double y) const noexcept {
    return flags_[nearest_node(x, y)];
  }

  /// First intersection of o + t d (d unit) with the surface for t in [tmin, tmax].
  /// Allocates: no.
  bool cast(const double o[3], const double d[3], double tmin, double tmax,
            TerrainHit& hit) const noexcept;

  /// Highest node height.
  [[nodiscard]] double max_height() const noexcept { return max_h_; }

 private:
  bool cell_hit(std::size_t i, std::size_t j, const double og[3], const double dg[3], double ta,
                double tb, TerrainHit& hit) const noexcept;
  [[nodiscard]] float mip(int level, std::size_t i, std::size_t j) const noexcept {
    return mips_[static_cast<std::size_t>(level)][j * mip_w_[static_cast<std::size_t>(level)] + i];
  }

  double x0_, y0_, cell_;
  std::size_t nx_, ny_;  // cells
  std::vector<float> h_;
  std::vector<std::uint8_t> sem_;
  std::vector<std::uint8_t> flags_;
  // mips_[L] for L >= 1: max height over 2^L x 2^L cells (level 0 unused).
  std::vector<std::vector<float>> mips_;
  std::vector<std::size_t> mip_w_, mip_h_;
  int top_ = 1;
  double max_h_ = 0.0;
};

}  // namespace pitseg::sim
