#include "pitseg/core/map/prior_map.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

namespace pitseg::core {

namespace {
bool key_less(const TileKey& a, const TileKey& b) {
  return a.tx != b.tx ? a.tx < b.tx : a.ty < b.ty;
}
}  // namespace

PriorMap::PriorMap(MapMetadata meta, TileLoader& loader, const PriorMapConfig& config)
    : meta_(std::move(meta)),
      loader_(loader),
      config_(config),
      window_(std::max<std::size_t>(config.window_tiles, 1) *
              std::max<std::size_t>(config.window_tiles, 1)),
      cell_size_(meta_.cell_size),
      inv_cell_(1.0F / meta_.cell_size) {
  if (meta_.tile_cells == 0 || (meta_.tile_cells & (meta_.tile_cells - 1)) != 0) {
    throw std::invalid_argument("map tile_cells must be a power of two, not " +
                                std::to_string(meta_.tile_cells));
  }
  while ((std::int64_t{1} << tile_shift_) < std::int64_t{meta_.tile_cells}) ++tile_shift_;
  tile_mask_ = (std::int64_t{1} << tile_shift_) - 1;
  window_n_ = static_cast<std::int64_t>(std::max<std::size_t>(config.window_tiles, 1));
  scratch_.resize(window_.size());
  resident_.resize(window_.size());
  wants_.reserve(window_.size());
  present_sorted_ = meta_.tiles;
  std::sort(present_sorted_.begin(), present_sorted_.end(), key_less);
}

bool PriorMap::has_tile(TileKey k) const noexcept {
  return std::binary_search(present_sorted_.begin(), present_sorted_.end(), k, key_less);
}

PriorMap::Slot* PriorMap::slot(TileKey k) const noexcept {
  const auto n = static_cast<std::int32_t>(config_.window_tiles);
  const std::int32_t ix = k.tx - wx0_;
  const std::int32_t iy = k.ty - wy0_;
  if (ix < 0 || iy < 0 || ix >= n || iy >= n) return nullptr;
  auto* s = const_cast<Slot*>(&window_[static_cast<std::size_t>(iy * n + ix)]);
  return s;
}

MapUpdate PriorMap::update(double x, double y) {
  return refresh(x, y, config_.max_loads_per_update, config_.load_radius);
}

MapUpdate PriorMap::load_all_near(double x, double y) {
  return refresh(x, y, window_.size(), config_.load_radius + config_.prefetch_margin);
}

MapUpdate PriorMap::refresh(double x, double y, std::size_t budget, double load_radius) {
  const MapUpdate u = refresh_window(x, y, budget, load_radius);
  rebuild_resident();
  return u;
}

void PriorMap::rebuild_resident() noexcept {
  for (std::size_t i = 0; i < window_.size(); ++i) {
    const Slot& sl = window_[i];
    resident_[i] = sl.used ? Resident{sl.tile.get(), sl.tile->runtime.data()} : Resident{};
  }
}

MapUpdate PriorMap::refresh_window(double x, double y, std::size_t budget, double load_radius) {
  MapUpdate u;
  // Tile keys are 32-bit: a position this far out (or not a number) is off every map, and the
  // window arithmetic below stays far from overflow.
  constexpr double kMaxTileIndex = 1 << 30;
  if (!(std::abs(x) < kMaxTileIndex * meta_.tile_size() &&
        std::abs(y) < kMaxTileIndex * meta_.tile_size())) {
    for (Slot& sl : window_) {
      if (!sl.used) continue;
      sl = Slot{};
      ++u.evicted;
      --loaded_count_;
    }
    return u;
  }
  const auto n = static_cast<std::int32_t>(config_.window_tiles);
  const TileKey centre = meta_.tile_of(x, y);
  const std::int32_t nx0 = centre.tx - n / 2;
  const std::int32_t ny0 = centre.ty - n / 2;
  if (nx0 != wx0_ || ny0 != wy0_) {
    // Re-centre: move tiles that stay in the window, evict the rest.
    std::vector<Slot>& moved = scratch_;
    for (Slot& sl : moved) sl = Slot{};
    for (Slot& s : window_) {
      if (!s.used) continue;
      const std::int32_t ix = s.key.tx - nx0;
      const std::int32_t iy = s.key.ty - ny0;
      if (ix >= 0 && iy >= 0 && ix < n && iy < n) {
        moved[static_cast<std::size_t>(iy * n + ix)] = std::move(s);
      } else {
        ++u.evicted;
        --loaded_count_;
      }
    }
    window_.swap(moved);
    wx0_ = nx0;
    wy0_ = ny0;
  }
  const double s = meta_.tile_size();
  const double keep = config_.load_radius + config_.prefetch_margin + 0.5 * s;  // then evicted
  // Nearest tiles first, so a tight budget loads what matters.
  std::vector<Want>& wants = wants_;
  wants.clear();
  for (std::int32_t iy = 0; iy < n; ++iy) {
    for (std::int32_t ix = 0; ix < n; ++ix) {
      const TileKey k{wx0_ + ix, wy0_ + iy};
      Slot& sl = window_[static_cast<std::size_t>(iy * n + ix)];
      // Distance from (x, y) to the tile's rectangle.
      const double dx = std::max({k.tx * s - x, 0.0, x - (k.tx + 1) * s});
      const double dy = std::max({k.ty * s - y, 0.0, y - (k.ty + 1) * s});
      const double d2 = dx * dx + dy * dy;
      const bool in_range = d2 <= load_radius * load_radius;
      if (sl.used && d2 > keep * keep) {
        sl = Slot{};
        ++u.evicted;
        --loaded_count_;
        continue;
      }
      if (!sl.used && in_range && has_tile(k) &&
          std::find(failed_.begin(), failed_.end(), k) == failed_.end()) {
        wants.push_back({k, d2});
      }
    }
  }
  std::sort(wants.begin(), wants.end(), [](const Want& a, const Want& b) { return a.d2 < b.d2; });
  for (const Want& w : wants) {
    if (u.loaded + u.failed >= budget) {
      ++u.pending;
      continue;
    }
    auto tile = std::make_unique<MapTile>();
    std::string err = loader_.load(w.key, bytes_);
    if (err.empty()) err = decode_tile(bytes_, *tile);
    if (err.empty() && !(tile->key == w.key)) err = "tile header names another tile";
    if (err.empty() && (tile->cells != meta_.tile_cells || tile->cell_size != meta_.cell_size)) {
      err = "tile geometry does not match map.yaml";
    }
    if (!err.empty()) {
      failed_.push_back(w.key);
      errors_.push_back(loader_.name(w.key) + ": " + err);
      ++u.failed;
      continue;
    }
    Slot* sl = slot(w.key);
    sl->key = w.key;
    sl->used = true;
    sl->tile = std::move(tile);
    ++loaded_count_;
    ++u.loaded;
  }
  return u;
}

std::size_t PriorMap::boundary_near(float x, float y, float radius,
                                    std::span<BoundaryPoint> out) const noexcept {
  std::size_t n = 0;
  const float r2 = radius * radius;
  const double s = meta_.tile_size();
  const auto px = static_cast<double>(x), py = static_cast<double>(y);
  for (const Slot& sl : window_) {
    if (!sl.used) continue;
    const double dx = std::max({sl.key.tx * s - px, 0.0, px - (sl.key.tx + 1) * s});
    const double dy = std::max({sl.key.ty * s - py, 0.0, py - (sl.key.ty + 1) * s});
    if (dx * dx + dy * dy > static_cast<double>(r2)) continue;
    for (const BoundaryPoint& b : sl.tile->boundary) {
      const float ex = b.x - x;
      const float ey = b.y - y;
      if (!(ex * ex + ey * ey <= r2)) continue;  // also drops NaN points of a corrupt tile
      if (n == out.size()) return n;
      out[n++] = b;
    }
  }
  return n;
}

}  // namespace pitseg::core
