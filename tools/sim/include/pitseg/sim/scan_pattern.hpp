#pragma once
/// @file
/// The RS-M1 scan pattern (spec §2.6): 5 zones side by side, each 126 rows x 125 columns scanned
/// top to bottom in a zigzag; one firing (5 channels, one per zone) per block. Firing
/// k = (psn - 1) * 25 + block; channel c = zone. Angles are quantised to the wire's 0.01°, so
/// the simulated ray is exactly the direction a decoder reconstructs.

#include <array>
#include <cstddef>
#include <cstdint>
#include <vector>

#include "pitseg/sim/scenario.hpp"

namespace pitseg::sim {

class ScanPattern {
 public:
  static constexpr std::size_t kRows = 126;
  static constexpr std::size_t kColumns = 125;
  static constexpr std::size_t kFirings = kRows * kColumns;  ///< 15,750 per frame
  static constexpr std::size_t kChannels = 5;
  static constexpr std::size_t kPackets = 630;
  static constexpr std::size_t kBlocks = 25;
  static constexpr std::int64_t kFrameUs = 100'000;

  explicit ScanPattern(const LidarSpec& spec);

  [[nodiscard]] std::uint16_t azimuth_raw(std::size_t firing, std::size_t ch) const noexcept {
    return az_[firing * kChannels + ch];
  }
  [[nodiscard]] std::uint16_t elevation_raw(std::size_t firing, std::size_t ch) const noexcept {
    return el_[firing * kChannels + ch];
  }
  /// Unit direction in the sensor frame (x out of the window, y left, z up).
  [[nodiscard]] const std::array<double, 3>& direction(std::size_t firing, std::size_t ch) const noexcept {
    return dir_[firing * kChannels + ch];
  }
  /// Row (0 = top) and column (0 = leftmost) of a firing within its zone.
  static void grid_position(std::size_t firing, std::size_t& row, std::size_t& column) noexcept;

  /// µs from the frame start to packet psn (1-based).
  [[nodiscard]] static std::int64_t packet_offset_us(std::size_t psn) noexcept;
  /// µs from the packet time to block b (the wire's u8 block offset).
  [[nodiscard]] static std::uint8_t block_offset_us(std::size_t block) noexcept;

 private:
  std::vector<std::uint16_t> az_, el_;
  std::vector<std::array<double, 3>> dir_;
};

}  // namespace pitseg::sim
