#pragma once
/// @file
/// Deterministic random numbers and smooth noise for the simulator. Everything is a pure
/// function of (seed, index): results never depend on thread count or evaluation order.

#include <cmath>
#include <cstdint>
#include <numbers>

namespace pitseg::sim {

/// SplitMix64 finaliser: a good 64-bit mix of x.
[[nodiscard]] constexpr std::uint64_t mix64(std::uint64_t x) noexcept {
  x += 0x9E3779B97F4A7C15ULL;
  x = (x ^ (x >> 30)) * 0xBF58476D1CE4E5B9ULL;
  x = (x ^ (x >> 27)) * 0x94D049BB133111EBULL;
  return x ^ (x >> 31);
}

/// Hash of a seed and up to three indices (streams, frames, firings ...).
[[nodiscard]] constexpr std::uint64_t hash_seed(std::uint64_t seed, std::uint64_t a,
                                                std::uint64_t b = 0, std::uint64_t c = 0) noexcept {
  return mix64(mix64(mix64(seed ^ mix64(a)) ^ b) ^ mix64(c + 0x632BE59BD9B4E019ULL));
}

/// Maps 64 random bits to [0, 1).
[[nodiscard]] constexpr double to_unit(std::uint64_t bits) noexcept {
  return static_cast<double>(bits >> 11) * 0x1.0p-53;
}

/// A small counter-based generator (SplitMix64 stream). Not thread-safe; cheap to create.
class Rng {
 public:
  explicit constexpr Rng(std::uint64_t seed) noexcept : state_(mix64(seed)) {}
  constexpr std::uint64_t next() noexcept {
    state_ += 0x9E3779B97F4A7C15ULL;
    std::uint64_t z = state_;
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ULL;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBULL;
    return z ^ (z >> 31);
  }
  /// Uniform in [0, 1).
  double uniform() noexcept { return to_unit(next()); }
  /// Uniform in [lo, hi).
  double uniform(double lo, double hi) noexcept { return lo + (hi - lo) * uniform(); }
  /// Uniform integer in [0, n).
  std::uint64_t below(std::uint64_t n) noexcept { return n == 0 ? 0 : next() % n; }
  /// Standard normal (Box-Muller, one value per call: keeps streams simple to reason about).
  double normal() noexcept {
    const double u1 = 1.0 - uniform();  // (0, 1]
    const double u2 = uniform();
    return std::sqrt(-2.0 * std::log(u1)) * std::cos(2.0 * std::numbers::pi * u2);
  }
  /// Normal with mean m and standard deviation s.
  double normal(double m, double s) noexcept { return m + s * normal(); }

 private:
  std::uint64_t state_;
};

/// Lattice value in [-1, 1] for integer coordinates.
[[nodiscard]] inline double lattice(std::uint64_t seed, std::int64_t i) noexcept {
  return to_unit(mix64(seed ^ static_cast<std::uint64_t>(i) * 0xD6E8FEB86659FD93ULL)) * 2.0 - 1.0;
}
[[nodiscard]] inline double lattice(std::uint64_t seed, std::int64_t i, std::int64_t j) noexcept {
  const std::uint64_t h = mix64(seed ^ (static_cast<std::uint64_t>(i) * 0xD6E8FEB86659FD93ULL) ^
                                (static_cast<std::uint64_t>(j) * 0xA0761D6478BD642FULL));
  return to_unit(h) * 2.0 - 1.0;
}

/// Quintic fade for value noise (C2 continuous).
[[nodiscard]] constexpr double fade(double t) noexcept {
  return t * t * t * (t * (t * 6.0 - 15.0) + 10.0);
}

/// Smooth 1-D value noise in [-1, 1], features about one unit apart.
[[nodiscard]] inline double value_noise(std::uint64_t seed, double x) noexcept {
  const double fx = std::floor(x);
  const auto i = static_cast<std::int64_t>(fx);
  const double t = fade(x - fx);
  const double a = lattice(seed, i);
  const double b = lattice(seed, i + 1);
  return a + (b - a) * t;
}

/// Smooth 2-D value noise in [-1, 1], features about one unit apart.
[[nodiscard]] inline double value_noise(std::uint64_t seed, double x, double y) noexcept {
  const double fx = std::floor(x);
  const double fy = std::floor(y);
  const auto i = static_cast<std::int64_t>(fx);
  const auto j = static_cast<std::int64_t>(fy);
  const double u = fade(x - fx);
  const double v = fade(y - fy);
  const double a = lattice(seed, i, j);
  const double b = lattice(seed, i + 1, j);
  const double c = lattice(seed, i, j + 1);
  const double d = lattice(seed, i + 1, j + 1);
  return (a + (b - a) * u) * (1.0 - v) + (c + (d - c) * u) * v;
}

/// Multi-octave 1-D noise, normalised to about [-1, 1]; wavelength of the first octave in units
/// of x.
[[nodiscard]] inline double fbm(std::uint64_t seed, double x, double wavelength, int octaves,
                                double gain = 0.5) noexcept {
  double sum = 0.0;
  double norm = 0.0;
  double amp = 1.0;
  double f = 1.0 / wavelength;
  for (int o = 0; o < octaves; ++o) {
    sum += amp * value_noise(seed + static_cast<std::uint64_t>(o) * 7919U, x * f);
    norm += amp;
    amp *= gain;
    f *= 2.0;
  }
  return sum / norm;
}

/// Multi-octave 2-D noise, normalised to about [-1, 1].
[[nodiscard]] inline double fbm(std::uint64_t seed, double x, double y, double wavelength,
                                int octaves, double gain = 0.5) noexcept {
  double sum = 0.0;
  double norm = 0.0;
  double amp = 1.0;
  double f = 1.0 / wavelength;
  for (int o = 0; o < octaves; ++o) {
    // A per-octave offset keeps lattice points of different octaves from lining up.
    const double off = 17.31 * o;
    sum += amp * value_noise(seed + static_cast<std::uint64_t>(o) * 7919U, x * f + off, y * f - off);
    norm += amp;
    amp *= gain;
    f *= 2.0;
  }
  return sum / norm;
}

/// 0 below e0, 1 above e1, smooth in between.
[[nodiscard]] constexpr double smoothstep(double e0, double e1, double x) noexcept {
  const double t = e1 == e0 ? (x >= e1 ? 1.0 : 0.0) : (x - e0) / (e1 - e0);
  const double c = t < 0.0 ? 0.0 : (t > 1.0 ? 1.0 : t);
  return c * c * (3.0 - 2.0 * c);
}

}  // namespace pitseg::sim
