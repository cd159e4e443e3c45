#pragma once
/// @file
/// The runtime prior map: tiles loaded lazily around the vehicle into a fixed window, evicted
/// when far, O(1) cell look-ups, boundary points within a radius.

#include <cmath>
#include <cstdint>
#include <limits>
#include <memory>
#include <span>
#include <string>
#include <vector>

#include "pitseg/core/map/tile.hpp"
#include "pitseg/core/rig.hpp"

namespace pitseg::core {

inline constexpr int kMapFormatVersion = 1;

/// map.yaml: what a map folder holds.
struct MapMetadata {
  int format_version = kMapFormatVersion;
  GeoOrigin origin;               ///< ENU origin of the map frame
  float cell_size = 0.5F;         ///< metres
  std::uint32_t tile_cells = 128; ///< cells per tile side
  std::vector<TileKey> tiles;     ///< tiles present in the folder
  [[nodiscard]] double tile_size() const noexcept {
    return static_cast<double>(cell_size) * tile_cells;
  }
  /// The tile holding (x, y); saturates at the int32 range (NaN gives the lowest key).
  [[nodiscard]] TileKey tile_of(double x, double y) const noexcept {
    const double s = tile_size();
    auto index = [](double v) {
      if (!(v > -2147483648.0)) return std::numeric_limits<std::int32_t>::min();
      if (v >= 2147483647.0) return std::numeric_limits<std::int32_t>::max();
      return static_cast<std::int32_t>(v);
    };
    return {index(std::floor(x / s)), index(std::floor(y / s))};
  }
};

/// Supplies tile bytes (files in a map folder, memory in tests). Called from PriorMap::update().
class TileLoader {
 public:
  virtual ~TileLoader() = default;
  /// Fills bytes; returns "" or an error message that names the tile.
  virtual std::string load(TileKey key, std::vector<std::uint8_t>& bytes) = 0;
  /// A human name of the tile (its file), for messages.
  [[nodiscard]] virtual std::string name(TileKey key) const = 0;
};

struct PriorMapConfig {
  double load_radius = 160.0;       ///< tiles within this distance of the vehicle are loaded
  std::size_t window_tiles = 9;     ///< window side in tiles (bounds memory: window² tiles)
  std::size_t max_loads_per_update = 2;  ///< bounds the work of one update()
  /// A prefetch (update() with a budget, between frames, and load_all_near()) also loads tiles up
  /// to this much beyond load_radius, so a tile is on hand before a frame's own update() needs it
  /// (a load there is on the latency path). Tiles are evicted only half a tile beyond that, so
  /// a vehicle standing or shunting near the prefetch's edge does not load and evict one tile
  /// in turn.
  double prefetch_margin = 24.0;
};

/// A cell as the runtime sees it.
struct CellRef {
  MapTile* tile = nullptr;
  RuntimeCell* cell = nullptr;  ///< &tile->runtime[index]
  std::uint32_t index = 0;
  float cx = 0, cy = 0;  ///< cell centre, map frame
  [[nodiscard]] bool loaded() const noexcept { return tile != nullptr; }
  /// The cell's packed runtime layers. Only when loaded().
  [[nodiscard]] RuntimeCell& rt() const noexcept { return *cell; }
  [[nodiscard]] CellClass cell_class() const noexcept {
    return tile ? static_cast<CellClass>(rt().cell_class) : CellClass::kUnknown;
  }
  [[nodiscard]] std::uint8_t flags() const noexcept { return tile ? rt().flags : 0; }
  [[nodiscard]] bool has_ground() const noexcept { return tile && !std::isnan(rt().z); }
  /// Ground height of the cell's plane at (x, y). Only when has_ground().
  [[nodiscard]] float ground_at(float x, float y) const noexcept {
    const RuntimeCell& r = rt();
    return r.z + r.gx * (x - cx) + r.gy * (y - cy);
  }
};

/// Result of one update().
struct MapUpdate {
  std::size_t loaded = 0;    ///< tiles loaded this call
  std::size_t evicted = 0;
  std::size_t failed = 0;    ///< tiles that failed this call (see errors())
  std::size_t pending = 0;   ///< tiles in range still to load (over the per-update budget)
};

/// Not thread-safe. Look-ups never allocate; update() allocates only when it loads a tile.
/// The constructor throws std::invalid_argument unless tile_cells is a power of two.
class PriorMap {
  // The look-up's view of the window: tile and runtime layer per slot, nullptr where empty
  // (two dependent loads fewer per query than going through the slot and the tile's vector).
  struct Resident {
    MapTile* tile = nullptr;
    RuntimeCell* runtime = nullptr;
  };

 public:
  PriorMap(MapMetadata meta, TileLoader& loader, const PriorMapConfig& config = {});

  /// Re-centres the window on (x, y) and loads/evicts tiles. A corrupt or missing tile is
  /// recorded in errors() once and never retried; the rest of the map serves.
  MapUpdate update(double x, double y);
  /// A prefetch: the same with an explicit budget of tile loads, out to load_radius +
  /// prefetch_margin.
  MapUpdate update(double x, double y, std::size_t budget) {
    return refresh(x, y, budget, config_.load_radius + config_.prefetch_margin);
  }
  /// Loads every in-range tile at once (offline tools, start-up).
  MapUpdate load_all_near(double x, double y);

  /// The cell containing map point (x, y); tile == nullptr when not loaded / outside the map.
  /// O(1), inline. A loop over many points should take a lookup() once and query that.
  [[nodiscard]] CellRef cell(float x, float y) const noexcept { return lookup().cell(x, y); }
  /// Cell by global cell coordinates (floor(x / cell_size)).
  [[nodiscard]] CellRef cell_at_index(std::int64_t gx, std::int64_t gy) const noexcept {
    return lookup().cell_at_index(gx, gy);
  }

  /// The window's geometry by value, for a hot loop: its members stay in registers where the
  /// loop's own stores (to the cells it looks up) would make the compiler reload the map's.
  /// Valid until the next update(); cells may be written through it.
  struct Lookup {
    const Resident* resident;
    float inv_cell, cell_size;
    std::int32_t shift, mask, wx0, wy0;
    std::uint32_t n;
    // The window's corner in cells, and its side, as floats: a point's cell counted from the
    // corner is positive, so truncation is its floor (one compare per bound, no floor fix-up).
    // Only while the corner is within 2^22 cells of the origin (2,000 km at 0.5 m: every site),
    // where these floats and the cell counts are exact; beyond, the general path.
    bool near;
    std::int32_t ox, oy;
    float oxf, oyf, side;
    [[nodiscard]] [[gnu::always_inline]] CellRef cell(float x, float y) const noexcept {
      const float fx = x * inv_cell;
      const float fy = y * inv_cell;
      if (near) {
        const float ux = fx - oxf, uy = fy - oyf;
        if (!(ux >= 0.0F && uy >= 0.0F && ux < side && uy < side)) return {};  // also NaN
        const auto lx = static_cast<std::uint32_t>(ux), ly = static_cast<std::uint32_t>(uy);
        // The CellRef is filled here and in at() alike: one shared helper cost 2 % more
        // instructions a frame (callgrind), this being the per-point path.
        CellRef r;
        const Resident& t = resident[(ly >> shift) * n + (lx >> shift)];
        if (t.tile == nullptr) return r;
        r.tile = t.tile;
        r.index = ((ly & static_cast<std::uint32_t>(mask)) << shift) | (lx & static_cast<std::uint32_t>(mask));
        r.cell = t.runtime + r.index;
        r.cx = (static_cast<float>(ox + static_cast<std::int32_t>(lx)) + 0.5F) * cell_size;
        r.cy = (static_cast<float>(oy + static_cast<std::int32_t>(ly)) + 0.5F) * cell_size;
        return r;
      }
      // Far beyond any window (and NaN): out. Inside, cells fit 32 bits with room to spare.
      if (!(std::abs(fx) < 1e9F && std::abs(fy) < 1e9F)) return {};
      auto floor_int = [](float v) {
        const auto i = static_cast<std::int32_t>(v);
        return static_cast<float>(i) > v ? i - 1 : i;
      };
      return at(floor_int(fx), floor_int(fy));
    }
    /// False when no cell of the square (gx ± r, gy ± r) has ground; true when one may (a
    /// coarse test over the tiles' ground_blocks: a few look-ups instead of (2r + 1)²).
    [[nodiscard]] bool ground_possible(std::int32_t gx, std::int32_t gy, std::int32_t r) const noexcept {
      constexpr std::int32_t kLimit = std::int32_t{1} << 29;
      if (!(gx > -kLimit && gx < kLimit && gy > -kLimit && gy < kLimit && r >= 0 && r < 1024)) return true;
      const std::int32_t cells = std::int32_t{1} << shift;
      const std::int32_t b = std::min<std::int32_t>(cells, static_cast<std::int32_t>(kGroundBlockCells));
      const std::int32_t nb = cells / b;
      auto fdiv = [](std::int32_t v, std::int32_t d) { return v >= 0 ? v / d : -((-v + d - 1) / d); };
      for (std::int32_t by = fdiv(gy - r, b); by <= fdiv(gy + r, b); ++by) {
        for (std::int32_t bx = fdiv(gx - r, b); bx <= fdiv(gx + r, b); ++bx) {
          const std::int32_t cx0 = bx * b, cy0 = by * b;  // the block's first cell
          const auto ix = static_cast<std::uint32_t>((cx0 >> shift) - wx0);
          const auto iy = static_cast<std::uint32_t>((cy0 >> shift) - wy0);
          if (ix >= n || iy >= n) continue;
          const MapTile* t = resident[iy * n + ix].tile;
          if (t == nullptr) continue;
          const auto k = static_cast<std::size_t>(((cy0 & mask) / b) * nb + (cx0 & mask) / b);
          if (t->ground_blocks[k] != 0) return true;
        }
      }
      return false;
    }
    /// The same around the cell holding map point (x, y); true (a maybe) far beyond any window.
    [[nodiscard]] bool ground_possible_near(float x, float y, std::int32_t r) const noexcept {
      const float fx = std::floor(x * inv_cell), fy = std::floor(y * inv_cell);
      if (!(std::abs(fx) < 1e8F && std::abs(fy) < 1e8F)) return true;
      return ground_possible(static_cast<std::int32_t>(fx), static_cast<std::int32_t>(fy), r);
    }
    [[nodiscard]] CellRef cell_at_index(std::int64_t gx, std::int64_t gy) const noexcept {
      constexpr std::int64_t kLimit = std::int64_t{1} << 30;
      if (!(gx > -kLimit && gx < kLimit && gy > -kLimit && gy < kLimit)) return {};
      return at(static_cast<std::int32_t>(gx), static_cast<std::int32_t>(gy));
    }
    [[nodiscard]] [[gnu::always_inline]] CellRef at(std::int32_t gx, std::int32_t gy) const noexcept {
      CellRef r;
      // tile_cells is a power of two: shifts are floor divisions, also for negative cells. One
      // unsigned compare per axis checks both window bounds.
      const auto ix = static_cast<std::uint32_t>((gx >> shift) - wx0);
      const auto iy = static_cast<std::uint32_t>((gy >> shift) - wy0);
      if (ix >= n || iy >= n) return r;
      const Resident& t = resident[iy * n + ix];
      if (t.tile == nullptr) return r;
      r.tile = t.tile;
      r.index = static_cast<std::uint32_t>(((gy & mask) << shift) | (gx & mask));
      r.cell = t.runtime + r.index;
      r.cx = (static_cast<float>(gx) + 0.5F) * cell_size;
      r.cy = (static_cast<float>(gy) + 0.5F) * cell_size;
      return r;
    }
  };
  [[nodiscard]] Lookup lookup() const noexcept {
    Lookup l{resident_.data(), inv_cell_, cell_size_, static_cast<std::int32_t>(tile_shift_),
             static_cast<std::int32_t>(tile_mask_), wx0_, wy0_, static_cast<std::uint32_t>(window_n_),
             false, 0, 0, 0.0F, 0.0F, 0.0F};
    const std::int64_t ox = std::int64_t{wx0_} << tile_shift_, oy = std::int64_t{wy0_} << tile_shift_;
    const std::int64_t side = window_n_ << tile_shift_;
    constexpr std::int64_t kExact = std::int64_t{1} << 22;
    if (std::abs(ox) < kExact && std::abs(oy) < kExact && side < kExact) {
      l.near = true;
      l.ox = static_cast<std::int32_t>(ox);
      l.oy = static_cast<std::int32_t>(oy);
      l.oxf = static_cast<float>(ox);
      l.oyf = static_cast<float>(oy);
      l.side = static_cast<float>(side);
    }
    return l;
  }

  /// Appends boundary points within radius of (x, y) to out, up to out's capacity.
  /// Returns the number written. Allocates: no.
  std::size_t boundary_near(float x, float y, float radius, std::span<BoundaryPoint> out) const noexcept;

  [[nodiscard]] const MapMetadata& metadata() const noexcept { return meta_; }
  [[nodiscard]] std::size_t tiles_loaded() const noexcept { return loaded_count_; }
  [[nodiscard]] const std::vector<std::string>& errors() const noexcept { return errors_; }
  [[nodiscard]] bool has_tile(TileKey k) const noexcept;

 private:
  struct Slot {
    TileKey key;
    bool used = false;
    std::unique_ptr<MapTile> tile;
  };
  [[nodiscard]] Slot* slot(TileKey k) const noexcept;
  MapUpdate refresh(double x, double y, std::size_t budget, double load_radius);
  MapUpdate refresh_window(double x, double y, std::size_t budget, double load_radius);
  void rebuild_resident() noexcept;

  MapMetadata meta_;
  TileLoader& loader_;
  PriorMapConfig config_;
  std::vector<TileKey> present_sorted_;
  std::vector<TileKey> failed_;
  std::vector<std::string> errors_;
  struct Want {
    TileKey key;
    double d2;
  };
  std::vector<Slot> window_;  // window_tiles², indexed by (tx - wx0, ty - wy0)
  std::vector<Slot> scratch_;  // same size, reused when re-centring (no allocation)
  std::vector<Resident> resident_;  // same size, rebuilt after every refresh
  std::vector<Want> wants_;
  std::int32_t wx0_ = 0, wy0_ = 0;
  std::size_t loaded_count_ = 0;
  std::vector<std::uint8_t> bytes_;
  float cell_size_;
  float inv_cell_;
  std::int64_t tile_shift_ = 0;  // log2(tile_cells)
  std::int64_t tile_mask_ = 0;
  std::int64_t window_n_ = 1;
};

}  // namespace pitseg::core
