#pragma once
/// @file
/// The two searches of the segmenter's off-map paths (DESIGN.md "The method", points beyond the
/// map's coverage), pure and header-only so that tests can pin them down: the nearest cell that
/// holds something, by square rings about a cell; and azimuth sectors round the sensor that wrap
/// at ±180°.

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <numbers>

namespace pitseg::core {

/// The nearest cell offset (dx, dy), by Euclidean distance in cells, within square rings 1..rmax
/// about a cell, for which `has(dx, dy)` is true (the cell itself, ring 0, is not searched).
/// Returns the squared distance in cells, or 0 when no such cell lies within rmax. A ring's
/// corners lie farther than the next ring's sides, so the search goes on past the first ring
/// with a hit while a ring can still hold a nearer cell (4 cells straight out beats 3, 3
/// diagonally). `has` is called only for cells nearer than the best found so far.
template <typename Has>
[[nodiscard]] int nearest_in_rings(int rmax, Has&& has, int& best_dx, int& best_dy) {
  int best_d2 = rmax * rmax + 1;
  int found = 0;
  auto consider = [&](int dx, int dy) {
    const int d2 = dx * dx + dy * dy;
    if (d2 >= best_d2 || !has(dx, dy)) return;
    best_d2 = found = d2;
    best_dx = dx;
    best_dy = dy;
  };
  for (int r = 1; r <= rmax && r * r < best_d2; ++r) {
    for (int d = -r; d <= r; ++d) {
      consider(d, -r);
      consider(d, r);
    }
    for (int d = -r + 1; d <= r - 1; ++d) {
      consider(-r, d);
      consider(r, d);
    }
  }
  return found;
}

/// Azimuth sectors of a given width round the sensor, numbered from -180° anticlockwise. Whole
/// sectors fill the circle (the last one partial where 360° is no multiple of the width), so
/// the last and the first are neighbours across ±180°.
class AzimuthSectors {
 public:
  /// width_deg below 0.05 is taken as 0.05.
  explicit AzimuthSectors(float width_deg)
      : per_rad_(1.0F / (std::max(width_deg, 0.05F) * std::numbers::pi_v<float> / 180.0F)),
        count_(static_cast<std::size_t>(
            std::ceil(2.0F * std::numbers::pi_v<float> * per_rad_ - 1e-3F))) {}

  [[nodiscard]] std::size_t count() const noexcept { return count_; }
  /// Sectors per radian (1 / the width).
  [[nodiscard]] float per_rad() const noexcept { return per_rad_; }
  /// The sector of the direction (dx, dy) from the sensor; +180° itself falls in the last one.
  [[nodiscard]] std::size_t of(float dx, float dy) const noexcept {
    const auto k =
        static_cast<std::size_t>((std::atan2(dy, dx) + std::numbers::pi_v<float>)*per_rad_);
    return std::min(k, count_ - 1);
  }
  /// The sector `offset` away from `sector` (either way), round the circle.
  [[nodiscard]] std::size_t step(std::size_t sector, std::ptrdiff_t offset) const noexcept {
    const auto n = static_cast<std::ptrdiff_t>(count_);
    return static_cast<std::size_t>(((static_cast<std::ptrdiff_t>(sector) + offset) % n + n) % n);
  }

 private:
  float per_rad_;
  std::size_t count_;
};

}  // namespace pitseg::core
