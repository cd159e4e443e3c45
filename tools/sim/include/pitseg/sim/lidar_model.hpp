#pragma once
/// @file
/// What the RS-M1 reports for a ray: detection (reflectivity- and incidence-dependent maximum
/// range, random dropout), range noise growing with range, 5 mm quantisation and the
/// 0.2..200 m window, intensity from material and incidence, and spurious dust returns.

#include <cstdint>

#include "pitseg/sim/random.hpp"
#include "pitseg/sim/scenario.hpp"
#include "pitseg/sim/world.hpp"

namespace pitseg::sim {

/// One channel of one firing as written on the wire, with its truth.
struct Measurement {
  std::uint16_t range_raw = 0;  ///< 0 = no return; else 40..40000 (5 mm steps)
  std::uint8_t intensity = 0;
  std::uint8_t label = 0;       ///< truth label byte (class | 0x80 drivable); 0 when no return
  Semantic semantic = Semantic::kNone;  ///< what the ray hit (kept for no-returns too)
};

class LidarModel {
 public:
  explicit LidarModel(const LidarSpec& spec);
  /// hit: the surface the ray meets (nullptr: nothing within range). ray_dir: unit, map frame.
  /// Draws a fixed number of variates from rng whatever the outcome. Allocates: no.
  [[nodiscard]] Measurement measure(const WorldHit* hit, const double ray_dir[3], Rng& rng) const noexcept;
  /// Distance of a dust return before the surface, or a negative value when there is none.
  [[nodiscard]] double dust_distance(double surface_t, Rng& rng) const noexcept;
  /// The raw range window the decoder accepts.
  [[nodiscard]] static bool raw_valid(std::uint16_t raw) noexcept { return raw >= 40 && raw <= 40000; }
  [[nodiscard]] const LidarSpec& spec() const noexcept { return spec_; }

 private:
  LidarSpec spec_;
};

}  // namespace pitseg::sim
