#include "pitseg/sim/scan_pattern.hpp"

#include <cmath>
#include <numbers>

#include "pitseg/drivers/rsm1/wire.hpp"

namespace pitseg::sim {

namespace {
constexpr double kDeg = std::numbers::pi / 180.0;

std::uint16_t to_raw(double deg) {
  return static_cast<std::uint16_t>(std::lround(deg / drivers::rsm1::kAngleLsbDeg) +
                                    drivers::rsm1::kAngleZero);
}
double from_raw(std::uint16_t raw) {
  return (static_cast<double>(raw) - drivers::rsm1::kAngleZero) * drivers::rsm1::kAngleLsbDeg;
}
}  // namespace

void ScanPattern::grid_position(std::size_t firing, std::size_t& row, std::size_t& column) noexcept {
  row = firing / kColumns;
  const std::size_t q = firing % kColumns;
  column = (row % 2 == 0) ? q : kColumns - 1 - q;  // zigzag
}

std::int64_t ScanPattern::packet_offset_us(std::size_t psn) noexcept {
  return static_cast<std::int64_t>(std::llround(static_cast<double>(psn - 1) *
                                                static_cast<double>(kFrameUs) / kPackets));
}

std::uint8_t ScanPattern::block_offset_us(std::size_t block) noexcept {
  const double packet_us = static_cast<double>(kFrameUs) / kPackets;
  return static_cast<std::uint8_t>(std::lround(static_cast<double>(block) * packet_us / kBlocks));
}

ScanPattern::ScanPattern(const LidarSpec& spec)
    : az_(kFirings * kChannels), el_(kFirings * kChannels), dir_(kFirings * kChannels) {
  const double half_w = spec.zone_width_deg / 2.0;
  const double half_h = spec.zone_height_deg / 2.0;
  const double beta = spec.mems_nonlinearity;
  for (std::size_t k = 0; k < kFirings; ++k) {
    std::size_t row = 0;
    std::size_t col = 0;
    grid_position(k, row, col);
    // u = +1 at the left edge (positive azimuth), -1 at the right.
    const double u = 1.0 - 2.0 * static_cast<double>(col) / static_cast<double>(kColumns - 1);
    // A resonant MEMS mirror sampled evenly in time: denser at the ends of its swing.
    const double ua = beta > 1e-6 ? std::sin(beta * u) / std::sin(beta) : u;
    const double local_az = half_w * ua;
    const double local_el = half_h - 2.0 * half_h * static_cast<double>(row) / static_cast<double>(kRows - 1);
    for (std::size_t c = 0; c < kChannels; ++c) {
      const double az = spec.zone_azimuth_deg[c] + local_az;
      const double el = spec.zone_elevation_deg[c] + local_el + spec.scan_curvature_deg * ua * ua;
      const std::uint16_t ar = to_raw(az);
      const std::uint16_t er = to_raw(el);
      const std::size_t i = k * kChannels + c;
      az_[i] = ar;
      el_[i] = er;
      const double a = from_raw(ar) * kDeg;
      const double e = from_raw(er) * kDeg;
      dir_[i] = {std::cos(e) * std::cos(a), std::cos(e) * std::sin(a), std::sin(e)};
    }
  }
}

}  // namespace pitseg::sim
