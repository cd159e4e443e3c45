#pragma once
/// @file
/// One square tile of the prior map: per-cell raster layers so the runtime does table look-ups.
/// The on-disk encoding (docs/formats.md "Map tile") is defined here, once.

#include <cstdint>
#include <span>
#include <string>
#include <vector>

namespace pitseg::core {

/// What the map knows about a cell.
enum class CellClass : std::uint8_t {
  kUnknown = 0,    ///< never observed, or seen in too few level points to decide (count > 0)
  kGround = 1,     ///< only ground
  kNonGround = 2,  ///< only non-ground (berm, wall, pile, parked object)
  kMixed = 3,      ///< ground with non-ground above it (berm toe, overhang)
};

/// Per-cell flags.
enum CellFlag : std::uint8_t {
  kCellBoundary = 0x01,      ///< drivable ground next to a berm/wall/drop: the road edge
  kCellInterpolated = 0x02,  ///< ground model filled in from neighbours (hole, under an object)
  kCellDrop = 0x04,          ///< boundary toward a drop-off (ground falls away)
};

/// Integer tile coordinates: tile (tx, ty) covers east [tx·S, (tx+1)·S), north [ty·S, (ty+1)·S).
struct TileKey {
  std::int32_t tx = 0;
  std::int32_t ty = 0;
  friend bool operator==(const TileKey&, const TileKey&) = default;
};

/// A boundary point in map coordinates (metres, ENU).
struct BoundaryPoint {
  float x = 0, y = 0, z = 0;
};

/// What the runtime reads for every live point, packed per cell: one cache line holds two cells,
/// where the separate layers cost a line each (the per-point look-up is random access over
/// megabytes of tiles). Not stored; built from the layers by decode_tile().
struct RuntimeCell {
  float z = 0;       ///< ground_z (NaN: no ground model); moved by the online update
  float gx = 0, gy = 0;
  float var = 0;     ///< ground_var; moved by the online update
  std::uint32_t update_stamp = 0;    ///< frame number of the cell's last online update
  std::uint32_t obstacle_stamp = 0;  ///< frame number in which a clearly non-ground point fell in it
  std::uint8_t cell_class = 0;
  std::uint8_t flags = 0;
  /// 1: in frame obstacle_stamp a point well above the threshold (an obstacle's body) fell in it.
  std::uint8_t obstacle_strong = 0;
  std::uint8_t pad = 0;
  /// Frame-local: 1 + the index of the last ground-labelled point in the cell (0: none), the head
  /// of the segmenter's per-cell list; the segmenter sets it back to 0 before the frame ends.
  std::uint32_t ground_head = 0;
};
static_assert(sizeof(RuntimeCell) == 32);

/// Side of a ground_blocks block in cells (tiles smaller than this are one block).
inline constexpr std::uint32_t kGroundBlockCells = 8;

/// Raster layers of one tile, cells in row-major order (index = cy * cells + cx, cy north).
/// All layers have cells*cells entries.
struct MapTile {
  TileKey key;
  std::uint32_t cells = 0;   ///< cells per side
  float cell_size = 0.0F;    ///< metres
  // Ground model: z(x, y) = ground_z + ground_gx·(x - cx) + ground_gy·(y - cy) at cell centre c.
  std::vector<float> ground_z;     ///< NaN where no ground model
  std::vector<float> ground_gx;    ///< slope dz/dx
  std::vector<float> ground_gy;    ///< slope dz/dy
  std::vector<float> ground_var;   ///< residual variance of ground heights about the plane, m²
  std::vector<std::uint16_t> ground_count;
  std::vector<std::uint16_t> count;  ///< all map points in the cell
  std::vector<float> z_min, z_max;   ///< all map points; NaN when empty
  std::vector<std::uint8_t> cell_class;  ///< CellClass
  std::vector<std::uint8_t> flags;       ///< CellFlag bits
  /// 3D distribution of the cell's map points (for distribution-to-distribution registration):
  /// mean (3) and covariance upper triangle xx, xy, xz, yy, yz, zz (6). NaN when count < 4.
  std::vector<float> mean;  ///< 3 per cell
  std::vector<float> cov;   ///< 6 per cell
  std::vector<BoundaryPoint> boundary;
  /// Runtime only (not stored): the layers the per-point look-up reads, packed (RuntimeCell).
  std::vector<RuntimeCell> runtime;
  /// Runtime only: per block of kGroundBlockCells² cells, 1 when a cell in it has ground, so a
  /// search for ground near a point off the map skips what holds none (row-major blocks).
  std::vector<std::uint8_t> ground_blocks;
  [[nodiscard]] std::uint32_t block_cells() const noexcept;

  /// Allocates every stored layer for n x n cells, filled with "unknown" (no runtime layer).
  void reset(TileKey k, std::uint32_t n, float cell);
  /// (Re)builds the runtime layer from the stored layers.
  void pack_runtime();
  [[nodiscard]] std::size_t size() const noexcept { return std::size_t{cells} * cells; }
};

inline constexpr std::uint32_t kTileMagic = 0x544D5350;  // "PSMT" little-endian
inline constexpr std::uint32_t kTileFormatVersion = 1;
inline constexpr std::size_t kTileHeaderSize = 48;

/// Serialises a tile (little-endian, CRC-32 over the payload).
[[nodiscard]] std::vector<std::uint8_t> encode_tile(const MapTile& tile);

/// Parses a tile. Returns "" on success, else a message (truncated, wrong magic, unsupported
/// version, CRC mismatch, inconsistent sizes). Pure; allocates the layers.
[[nodiscard]] std::string decode_tile(std::span<const std::uint8_t> bytes, MapTile& out);

}  // namespace pitseg::core
