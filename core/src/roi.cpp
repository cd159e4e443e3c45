#include "pitseg/core/roi.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

namespace pitseg::core {

namespace {
constexpr std::uint8_t kFree = 0;
constexpr std::uint8_t kBoundary = 1;
constexpr std::uint8_t kRegion = 2;
constexpr std::uint8_t kClosed = 3;            // free cell the closing blocks for the fill
constexpr std::uint8_t kUnmapped = 4;          // free cell in land the map has never seen: blocks the fill
constexpr std::uint8_t kUnknownCentre = 0x40;  // the map knows nothing at the cell's centre (while marking)
constexpr std::uint8_t kTouchesRegion = 0x10;  // boundary cell with a region neighbour
constexpr std::uint8_t kSeen = 0x20;           // visited by the seed search (cleared after it)
}  // namespace

RoiExtractor::RoiExtractor(const RoiConfig& config) : config_(config) {
  nx_ = std::max(1, static_cast<int>(std::ceil((config.ahead + config.behind) / config.cell)));
  ny_ = std::max(1, static_cast<int>(std::ceil(2.0F * config.side / config.cell)));
  x0_ = -config.behind;
  y0_ = -config.side;
  const auto n = static_cast<std::size_t>(nx_ * ny_);
  state_.resize(n);
  bsum_x_.resize(n);
  bsum_y_.resize(n);
  bcount_.resize(n);
  nearest_.resize(n);
  queue_.resize(n);
  grow_from_.resize(n);
  table_label_.resize(n);
  table_registration_.resize(n);
  polygon_.resize(config.max_polygon_vertices);
}

// Per cell: is every point of it inside at this offset (1), none (0), or does the offset's circle
// about the cell's boundary position cross it (kTableMixed: exact() decides per point)? exact()
// compares a point's distance to one fixed position per cell, so the nearest and farthest points
// of the cell's square bound it; a millimetre of margin keeps float rounding on the exact side.
void RoiExtractor::build_table(std::vector<std::uint8_t>& table, float offset) const noexcept {
  constexpr float kMargin = 1e-3F;
  const float cell = config_.cell;
  for (int iy = 0; iy < ny_; ++iy) {
    for (int ix = 0; ix < nx_; ++ix) {
      const auto c = static_cast<std::size_t>(iy * nx_ + ix);
      const std::uint8_t st = state_[c] & 0x0F;
      const std::int32_t nb = nearest_[c];
      std::uint8_t v = 0;
      if (st == kRegion) {
        v = 1;
        if (offset < 0.0F && nb >= 0) v = kTableMixed;
      } else if (offset > 0.0F && nb >= 0 && (state_[static_cast<std::size_t>(nb)] & kTouchesRegion) != 0) {
        v = kTableMixed;
      }
      if (v == kTableMixed) {
        const float bx = bsum_x_[static_cast<std::size_t>(nb)];
        const float by = bsum_y_[static_cast<std::size_t>(nb)];
        const float x0 = x0_ + static_cast<float>(ix) * cell, x1 = x0 + cell;
        const float y0 = y0_ + static_cast<float>(iy) * cell, y1 = y0 + cell;
        const float nx = std::max({x0 - bx, 0.0F, bx - x1}), ny = std::max({y0 - by, 0.0F, by - y1});
        const float fx = std::max(std::abs(x0 - bx), std::abs(x1 - bx));
        const float fy = std::max(std::abs(y0 - by), std::abs(y1 - by));
        const float dmin = std::sqrt(nx * nx + ny * ny), dmax = std::sqrt(fx * fx + fy * fy);
        const float r = std::abs(offset);
        if (offset < 0.0F) {  // in where the distance is at least r
          if (dmin >= r + kMargin) v = 1;
          else if (dmax < r - kMargin) v = 0;
        } else {  // in where the distance is at most r
          if (dmax <= r - kMargin) v = 1;
          else if (dmin > r + kMargin) v = 0;
        }
      }
      table[c] = v;
    }
  }
}

void RoiExtractor::to_local(float mx, float my, float& lx, float& ly) const noexcept {
  const double dx = static_cast<double>(mx) - vx_;
  const double dy = static_cast<double>(my) - vy_;
  lx = static_cast<float>(c_ * dx + s_ * dy);
  ly = static_cast<float>(-s_ * dx + c_ * dy);
}

RoiStats RoiExtractor::extract(std::span<const BoundaryPoint> boundary, double vx, double vy,
                               double yaw, const RoiCoverage* coverage) noexcept {
  stats_ = RoiStats{};
  vx_ = vx;
  vy_ = vy;
  c_ = std::cos(yaw);
  s_ = std::sin(yaw);
  fvx_ = static_cast<float>(vx);
  fvy_ = static_cast<float>(vy);
  fc_ = static_cast<float>(c_);
  fs_ = static_cast<float>(s_);
  inv_cell_ = 1.0F / config_.cell;
  std::fill(state_.begin(), state_.end(), kFree);
  std::fill(bsum_x_.begin(), bsum_x_.end(), 0.0F);
  std::fill(bsum_y_.begin(), bsum_y_.end(), 0.0F);
  std::fill(bcount_.begin(), bcount_.end(), std::uint16_t{0});
  std::fill(nearest_.begin(), nearest_.end(), -1);
  polygon_size_ = 0;

  const float inv = 1.0F / config_.cell;
  const float r2 = config_.boundary_radius * config_.boundary_radius;
  const std::size_t limit = std::min(boundary.size(), config_.max_boundary_points);
  for (std::size_t i = 0; i < limit; ++i) {
    float lx = 0, ly = 0;
    to_local(boundary[i].x, boundary[i].y, lx, ly);
    if (lx * lx + ly * ly > r2) continue;
    const int ix = static_cast<int>(std::floor((lx - x0_) * inv));
    const int iy = static_cast<int>(std::floor((ly - y0_) * inv));
    if (ix < 0 || iy < 0 || ix >= nx_ || iy >= ny_) continue;
    const auto c = static_cast<std::size_t>(iy * nx_ + ix);
    if (state_[c] != kBoundary) ++stats_.boundary_cells;
    state_[c] = kBoundary;
    bsum_x_[c] += lx;
    bsum_y_[c] += ly;
    if (bcount_[c] < 65535) ++bcount_[c];
    ++stats_.boundary_points;
  }
  for (std::size_t c = 0; c < state_.size(); ++c) {
    if (bcount_[c] > 0) {
      bsum_x_[c] /= bcount_[c];  // now the mean boundary position of the cell
      bsum_y_[c] /= bcount_[c];
      nearest_[c] = static_cast<std::int32_t>(c);
    }
  }

  const float close = std::max(0.0F, config_.close_radius);

  // Land the map has never seen blocks the fill. Past the survey's end the boundary lines stop,
  // and the fill would run out round the berms' ends and back over the benches behind them. A
  // cell blocks when the map knows nothing at its centre nor at its four neighbours' centres, so
  // a hole in the map up to two cells long (a puddle that returned nothing) does not cut the
  // road. Boundary cells count as unknown there: past the map's end they seal the berm lines'
  // ends. A missing or unreadable tile is unknown land too.
  // A vehicle standing on land the map never saw is where a survey started: there the land
  // within blind_radius of it does not block (RoiConfig::blind_radius). Anywhere else it does: a
  // vehicle nearing the map's end would otherwise open the way round the berms' ends.
  if (coverage != nullptr) {
    // Whether the map knows the heading-frame position (lx, ly).
    auto known = [&](float lx, float ly) {
      const auto dx = static_cast<double>(lx), dy = static_cast<double>(ly);
      return coverage->known(static_cast<float>(vx + c_ * dx - s_ * dy), static_cast<float>(vy + s_ * dx + c_ * dy));
    };
    // On unmapped land: nothing known at the vehicle nor a cell away from it either side.
    const float cell = config_.cell;
    const bool on_unmapped = !known(0.0F, 0.0F) && !known(cell, 0.0F) && !known(-cell, 0.0F) &&
                             !known(0.0F, cell) && !known(0.0F, -cell);
    const float blind2 = on_unmapped ? config_.blind_radius * config_.blind_radius : -1.0F;
    for (int y = 0; y < ny_; ++y) {
      for (int x = 0; x < nx_; ++x) {
        const auto c = static_cast<std::size_t>(y * nx_ + x);
        const float fx = x0_ + (static_cast<float>(x) + 0.5F) * cell;
        const float fy = y0_ + (static_cast<float>(y) + 0.5F) * cell;
        if (state_[c] != kFree || fx * fx + fy * fy <= blind2) continue;
        if (!known(fx, fy)) state_[c] |= kUnknownCentre;
      }
    }
    auto unknown = [&](int x, int y) {  // outside the window counts as unknown
      return x < 0 || y < 0 || x >= nx_ || y >= ny_ ||
             (state_[static_cast<std::size_t>(y * nx_ + x)] & (kUnknownCentre | 0x0F)) != kFree;
    };
    for (int y = 0; y < ny_; ++y) {
      for (int x = 0; x < nx_; ++x) {
        const auto c = static_cast<std::size_t>(y * nx_ + x);
        if ((state_[c] & kUnknownCentre) == 0) continue;
        if (unknown(x + 1, y) && unknown(x - 1, y) && unknown(x, y + 1) && unknown(x, y - 1)) {
          state_[c] |= kUnmapped;  // kept apart from kFree by the flag until the flags are cleared
        }
      }
    }
    for (std::uint8_t& st : state_) {
      if ((st & kUnknownCentre) == 0) continue;
      st = (st & 0x0F) == kUnmapped ? kUnmapped : kFree;
      stats_.unmapped_cells += st == kUnmapped ? 1U : 0U;
    }
  }

  // Nearest boundary cell for every cell: two raster passes propagating candidates (8SSEDT-like).
  // Before the fill: the closing reads it. Each cell keeps its centre and its best distance while
  // its four candidates are tried, returning the distance once settled.
  auto settle = [&](int x, int y, const int (&from)[4][2]) {
    const auto c = static_cast<std::size_t>(y * nx_ + x);
    const float cx = x0_ + (static_cast<float>(x) + 0.5F) * config_.cell;
    const float cy = y0_ + (static_cast<float>(y) + 0.5F) * config_.cell;
    auto dist2 = [&](std::int32_t b) {
      const float ex = cx - bsum_x_[static_cast<std::size_t>(b)];
      const float ey = cy - bsum_y_[static_cast<std::size_t>(b)];
      return ex * ex + ey * ey;
    };
    std::int32_t best = nearest_[c];
    float best2 = best >= 0 ? dist2(best) : std::numeric_limits<float>::infinity();
    for (const auto& o : from) {
      const int px = x + o[0], py = y + o[1];
      if (px < 0 || py < 0 || px >= nx_ || py >= ny_) continue;
      const std::int32_t cand = nearest_[static_cast<std::size_t>(py * nx_ + px)];
      if (cand < 0 || cand == best) continue;
      const float d2 = dist2(cand);
      if (d2 < best2) {
        best = cand;
        best2 = d2;
      }
    }
    nearest_[c] = best;
    return best2;
  };
  // Closing, first half: a free cell within close_radius of a boundary position blocks the fill,
  // so a berm line with a gap up to about twice that is a wall to it.
  const float close2 = close * close;
  bool closing = close > 0.0F && stats_.boundary_cells > 0;
  if (stats_.boundary_cells > 0) {
    static constexpr int kForward[4][2] = {{-1, 0}, {-1, -1}, {0, -1}, {1, -1}};
    static constexpr int kBackward[4][2] = {{1, 0}, {1, 1}, {0, 1}, {-1, 1}};
    for (int y = 0; y < ny_; ++y) {
      for (int x = 0; x < nx_; ++x) (void)settle(x, y, kForward);
    }
    for (int y = ny_ - 1; y >= 0; --y) {
      for (int x = nx_ - 1; x >= 0; --x) {
        // Final here: the backward pass settles a cell once, after all its inputs.
        const float d2 = settle(x, y, kBackward);
        const auto k = static_cast<std::size_t>(y * nx_ + x);
        if (closing && state_[k] == kFree && d2 <= close2) state_[k] = kClosed;
      }
    }
  }

  const int sx = static_cast<int>(std::floor((0.0F - x0_) * inv));
  const int sy = static_cast<int>(std::floor((0.0F - y0_) * inv));
  const int reach = 3 + static_cast<int>(std::ceil(close * inv));  // cells from the vehicle's
  // Seed: the nearest free cell, searched outward from the vehicle without crossing a boundary
  // line, so that a vehicle next to a berm, whose cells the closing blocks, seeds on its own side
  // of it. The vehicle sits on the corner of four cells: the search starts from those that are
  // not boundary cells (a boundary line passing the vehicle leaves these on its side), or from
  // the boundary cells when all four are, walking off them but never back onto one.
  int seed = -1;
  int blocked = -1;  // nearest closed cell, the seed when no free cell is near
  // visit(x, y, index) for each 4-neighbour of cell c inside the window.
  auto each_neighbour = [&](int c, auto&& visit) {
    const int x = c % nx_, y = c / nx_;
    const int nbr[4][2] = {{x + 1, y}, {x - 1, y}, {x, y + 1}, {x, y - 1}};
    for (const auto& n : nbr) {
      if (n[0] < 0 || n[1] < 0 || n[0] >= nx_ || n[1] >= ny_) continue;
      visit(n[0], n[1], static_cast<std::size_t>(n[1] * nx_ + n[0]));
    }
  };
  // Both per-cell tables of in_roi() and inside_for_registration(), then the stats.
  auto finish = [&] {
    build_table(table_label_, config_.offset);
    build_table(table_registration_, -config_.registration_shrink);
    return stats_;
  };
  std::size_t head = 0, tail = 0;
  for (const bool on_boundary : {false, true}) {
    const int around[4][2] = {{sx, sy}, {sx - 1, sy}, {sx, sy - 1}, {sx - 1, sy - 1}};
    for (const auto& a : around) {
      if (a[0] < 0 || a[1] < 0 || a[0] >= nx_ || a[1] >= ny_) continue;
      const auto k = static_cast<std::size_t>(a[1] * nx_ + a[0]);
      if ((state_[k] == kBoundary) != on_boundary) continue;
      state_[k] |= kSeen;
      queue_[tail++] = static_cast<std::int32_t>(k);
    }
    if (tail > 0) break;
  }
  while (head < tail) {
    const int c = queue_[head++];
    const std::uint8_t st = state_[static_cast<std::size_t>(c)] & 0x0F;
    if (st == kFree) {
      seed = c;
      break;
    }
    if (st == kClosed && blocked < 0) blocked = c;
    each_neighbour(c, [&](int nx, int ny, std::size_t k) {
      if (std::abs(nx - sx) > reach || std::abs(ny - sy) > reach) return;
      if ((state_[k] & kSeen) != 0) return;
      if ((state_[k] & 0x0F) == kBoundary && st != kBoundary) return;
      state_[k] |= kSeen;
      queue_[tail++] = static_cast<std::int32_t>(k);
    });
  }
  for (std::size_t i = 0; i < tail; ++i) {
    state_[static_cast<std::size_t>(queue_[i])] &= static_cast<std::uint8_t>(~kSeen);
  }
  if (seed < 0 && blocked >= 0) {
    // The road here is narrower than the closing leaves room for: fill without it.
    seed = blocked;
    closing = false;
    stats_.closing_skipped = true;
  }
  if (seed < 0) return finish();
  stats_.seeded = true;

  // 4-connected flood fill: a diagonal gap between boundary cells does not leak. A closed cell
  // next to the fill is put aside (from the back of the queue: the two never hold more cells
  // than the raster) to grow back into once the fill is done.
  auto reached = [&](int c) {
    const int x = c % nx_, y = c / nx_;
    if (x == 0 || x == nx_ - 1) stats_.leaked = true;
    if (y == 0 || y == ny_ - 1) stats_.leaked = stats_.leaked_sideways = true;
    ++stats_.region_cells;
  };
  head = 0;
  tail = 0;
  std::size_t back = queue_.size();
  queue_[tail++] = seed;
  state_[static_cast<std::size_t>(seed)] = kRegion;
  while (head < tail) {
    const int c = queue_[head++];
    reached(c);
    each_neighbour(c, [&](int, int, std::size_t k) {
      if (state_[k] == kBoundary) {
        state_[k] |= kTouchesRegion;
      } else if (state_[k] == kFree || (state_[k] == kClosed && !closing)) {
        state_[k] = kRegion;
        queue_[tail++] = static_cast<std::int32_t>(k);
      } else if (state_[k] == kClosed) {
        state_[k] = kRegion;
        grow_from_[k] = c;
        queue_[--back] = static_cast<std::int32_t>(k);
      }
    });
  }

  // Closing, second half: grow the region back through closed cells to within close_radius
  // (+ half a cell: cell centres) of the filled cell each grows from, so it reaches the berm toe
  // again, while through a closed gap it bulges out by a cell at most rather than leaking.
  if (closing) {
    const float grow = close + 0.5F * config_.cell;
    const float grow2 = grow * grow;
    // The put-aside cells after the filled ones; tail <= back, so copying forward is safe.
    std::copy(queue_.begin() + static_cast<std::ptrdiff_t>(back), queue_.end(),
              queue_.begin() + static_cast<std::ptrdiff_t>(tail));
    tail += queue_.size() - back;
    while (head < tail) {
      const int c = queue_[head++];
      reached(c);
      const int from = grow_from_[static_cast<std::size_t>(c)];
      const int fx = from % nx_, fy = from / nx_;
      each_neighbour(c, [&](int nx, int ny, std::size_t k) {
        if (state_[k] == kBoundary) {
          state_[k] |= kTouchesRegion;
        } else if (state_[k] == kClosed) {
          const auto ex = static_cast<float>(nx - fx) * config_.cell;
          const auto ey = static_cast<float>(ny - fy) * config_.cell;
          if (ex * ex + ey * ey > grow2) return;  // another grown cell may still reach it
          state_[k] = kRegion;
          grow_from_[k] = from;
          queue_[tail++] = static_cast<std::int32_t>(k);
        }
      });
    }
  }
  trace_outline();
  return finish();
}

void RoiExtractor::trace_outline() noexcept {
  // Moore-neighbour tracing of the region's outer outline on the cell grid.
  auto region = [&](int x, int y) {
    return x >= 0 && y >= 0 && x < nx_ && y < ny_ &&
           (state_[static_cast<std::size_t>(y * nx_ + x)] & 0x0F) == kRegion;
  };
  int start = -1;
  for (int c = 0; c < nx_ * ny_ && start < 0; ++c) {
    if ((state_[static_cast<std::size_t>(c)] & 0x0F) == kRegion) start = c;
  }
  if (start < 0) return;
  // 8 directions, counter-clockwise starting east.
  static constexpr int kDx[8] = {1, 1, 0, -1, -1, -1, 0, 1};
  static constexpr int kDy[8] = {0, 1, 1, 1, 0, -1, -1, -1};
  const int sx = start % nx_, sy = start / nx_;
  int x = sx, y = sy;
  int dir = 6;  // we entered the first cell moving "down" (scan order): backtrack from there
  const std::size_t cap = polygon_.size();
  auto emit = [&](int cx, int cy) {
    if (polygon_size_ >= cap) return;
    float px = x0_ + (static_cast<float>(cx) + 0.5F) * config_.cell;
    float py = y0_ + (static_cast<float>(cy) + 0.5F) * config_.cell;
    // Snap to the stored boundary position when a 4-neighbour is a boundary cell.
    const int nbr[4][2] = {{cx + 1, cy}, {cx - 1, cy}, {cx, cy + 1}, {cx, cy - 1}};
    for (const auto& n : nbr) {
      if (n[0] < 0 || n[1] < 0 || n[0] >= nx_ || n[1] >= ny_) continue;
      const auto k = static_cast<std::size_t>(n[1] * nx_ + n[0]);
      if ((state_[k] & 0x0F) == kBoundary) {
        px = bsum_x_[k];
        py = bsum_y_[k];
        break;
      }
    }
    polygon_[polygon_size_++] = {px, py};
  };
  emit(x, y);
  const std::size_t max_steps = static_cast<std::size_t>(nx_) * static_cast<std::size_t>(ny_) * 4;
  for (std::size_t step = 0; step < max_steps; ++step) {
    int found = -1;
    for (int k = 0; k < 8; ++k) {
      const int d = (dir + 6 + k) % 8;  // start left of the backtrack direction
      if (region(x + kDx[d], y + kDy[d])) {
        found = d;
        break;
      }
    }
    if (found < 0) break;  // a single isolated cell
    x += kDx[found];
    y += kDy[found];
    dir = found;
    if (x == sx && y == sy) break;
    emit(x, y);
  }
  // Drop collinear cells so the polygon holds corners only.
  std::size_t w = 0;
  for (std::size_t i = 0; i < polygon_size_; ++i) {
    const Eigen::Vector2f& p = polygon_[i];
    const Eigen::Vector2f& a = polygon_[(i + polygon_size_ - 1) % polygon_size_];
    const Eigen::Vector2f& b = polygon_[(i + 1) % polygon_size_];
    const float cross = (p.x() - a.x()) * (b.y() - p.y()) - (p.y() - a.y()) * (b.x() - p.x());
    if (polygon_size_ <= 3 || std::abs(cross) > 1e-4F) polygon_[w++] = p;
  }
  polygon_size_ = w;
  // Counter-clockwise orientation (shoelace sign).
  float area = 0.0F;
  for (std::size_t i = 0; i < polygon_size_; ++i) {
    const auto& p = polygon_[i];
    const auto& q = polygon_[(i + 1) % polygon_size_];
    area += p.x() * q.y() - q.x() * p.y();
  }
  if (area < 0.0F) std::reverse(polygon_.begin(), polygon_.begin() + static_cast<std::ptrdiff_t>(polygon_size_));
  stats_.polygon_vertices = static_cast<std::uint32_t>(polygon_size_);
}

}  // namespace pitseg::core
