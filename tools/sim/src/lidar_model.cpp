#include "pitseg/sim/lidar_model.hpp"

#include <algorithm>
#include <cmath>

#include "pitseg/core/labels.hpp"

namespace pitseg::sim {

namespace {
constexpr double kRangeLsb = 0.005;
constexpr double kRetroReflectivity = 3.0;  // effective, for the detection range only
}  // namespace

LidarModel::LidarModel(const LidarSpec& spec) : spec_(spec) {}

double LidarModel::dust_distance(double surface_t, Rng& rng) const noexcept {
  if (spec_.dust_density <= 0.0) return -1.0;
  const double u = rng.uniform();
  const double t = -std::log(1.0 - u) / spec_.dust_density;
  if (t < 0.5 || t > spec_.dust_max_range_m || t >= surface_t) return -1.0;
  // Thin dust is often too weak to trigger a return.
  return rng.uniform() < 0.6 ? t : -1.0;
}

Measurement LidarModel::measure(const WorldHit* hit, const double ray_dir[3], Rng& rng) const noexcept {
  Measurement m;
  // Draw the same number of variates whatever happens, so one ray's outcome never shifts the
  // random stream of the next channel.
  const double u_detect = rng.uniform();
  const double n_range = rng.normal();
  const double n_int = rng.normal();
  if (hit == nullptr) return m;
  m.semantic = hit->semantic;
  const double cos_inc =
      std::abs(hit->nx * ray_dir[0] + hit->ny * ray_dir[1] + hit->nz * ray_dir[2]);
  const double rho = hit->retro ? kRetroReflectivity : static_cast<double>(hit->reflectivity);
  const double signal = rho * cos_inc;
  if (signal <= 0.0) return m;
  // Radar-equation style: the 10 % target range scales with the square root of the signal.
  const double r_max =
      std::min(spec_.max_range_m, spec_.max_range_10pct_m * std::sqrt(signal / 0.1));
  const double p = (1.0 - spec_.dropout) / (1.0 + std::exp((hit->t - r_max) / (0.05 * r_max)));
  if (u_detect >= p) return m;
  const double sigma = spec_.range_sigma_m + spec_.range_sigma_per_100m * hit->t / 100.0;
  const double r = hit->t + sigma * n_range;
  const long raw = std::lround(r / kRangeLsb);
  if (r < spec_.min_range_m || r > spec_.max_range_m || raw < 40 || raw > 40000) return m;
  m.range_raw = static_cast<std::uint16_t>(raw);
  double intensity = 0.0;
  if (hit->retro) {
    intensity = 150.0 + 100.0 * cos_inc + 5.0 * n_int;
    intensity = std::clamp(intensity, 101.0, 255.0);
  } else {
    intensity = 100.0 * static_cast<double>(hit->reflectivity) * (0.55 + 0.45 * cos_inc) + 1.5 * n_int;
    intensity = std::clamp(intensity, 1.0, 100.0);
  }
  m.intensity = static_cast<std::uint8_t>(std::lround(intensity));
  m.label = core::make_label(static_cast<core::LabelClass>(hit->cls), hit->drivable);
  return m;
}

}  // namespace pitseg::sim
