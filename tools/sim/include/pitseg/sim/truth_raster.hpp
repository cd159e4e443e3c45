#pragma once
/// @file
/// The survey's top-down ground-truth raster (truth/topdown.raster, docs/simulator.md): per
/// cell the label byte (class | 0x80 drivable) of the highest surface, its semantic id and its
/// height. Lets a map's cells be scored against the truth. Little-endian; the header layout is
/// fixed by the static_asserts below.

#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

#include "pitseg/sim/semantics.hpp"

namespace pitseg::sim {

inline constexpr char kTruthRasterMagic[8] = {'P', 'S', 'G', 'T', 'R', 'U', 'T', 'H'};
inline constexpr std::uint32_t kTruthRasterVersion = 1;

/// File header (64 bytes), followed by width*height label bytes, width*height uint16 semantic
/// ids and width*height float32 heights, each row-major with row 0 at the south (min y).
struct TruthRasterHeader {
  char magic[8];
  std::uint32_t version;
  std::uint32_t width;
  std::uint32_t height;
  std::uint32_t reserved0;
  double origin_x;  ///< ENU x of the west edge of column 0, metres
  double origin_y;  ///< ENU y of the south edge of row 0, metres
  double cell_m;
  std::uint8_t reserved1[16];
};
static_assert(sizeof(TruthRasterHeader) == 64);
static_assert(offsetof(TruthRasterHeader, width) == 12);
static_assert(offsetof(TruthRasterHeader, origin_x) == 24);
static_assert(offsetof(TruthRasterHeader, cell_m) == 40);

class TruthRaster {
 public:
  TruthRaster() = default;
  TruthRaster(double origin_x, double origin_y, double cell, std::size_t width, std::size_t height);

  [[nodiscard]] std::size_t width() const noexcept { return w_; }
  [[nodiscard]] std::size_t height() const noexcept { return h_; }
  [[nodiscard]] double origin_x() const noexcept { return x0_; }
  [[nodiscard]] double origin_y() const noexcept { return y0_; }
  [[nodiscard]] double cell() const noexcept { return cell_; }
  /// Cell containing (x, y); false when outside.
  [[nodiscard]] bool cell_of(double x, double y, std::size_t& i, std::size_t& j) const noexcept;
  [[nodiscard]] std::uint8_t& label(std::size_t i, std::size_t j) noexcept { return label_[j * w_ + i]; }
  [[nodiscard]] std::uint8_t label(std::size_t i, std::size_t j) const noexcept { return label_[j * w_ + i]; }
  [[nodiscard]] std::uint16_t& semantic(std::size_t i, std::size_t j) noexcept { return sem_[j * w_ + i]; }
  [[nodiscard]] std::uint16_t semantic(std::size_t i, std::size_t j) const noexcept { return sem_[j * w_ + i]; }
  [[nodiscard]] float& z(std::size_t i, std::size_t j) noexcept { return z_[j * w_ + i]; }
  [[nodiscard]] float z(std::size_t i, std::size_t j) const noexcept { return z_[j * w_ + i]; }
  /// Label byte at (x, y): class 1 ground / 2 non-ground / 3 ignore, | 0x80 drivable; 0 when
  /// outside the raster or nothing there.
  [[nodiscard]] std::uint8_t label_at(double x, double y) const noexcept;

  /// Throws std::runtime_error naming the file on failure.
  void write(const std::string& path) const;
  [[nodiscard]] static TruthRaster read(const std::string& path);

 private:
  double x0_ = 0.0, y0_ = 0.0, cell_ = 1.0;
  std::size_t w_ = 0, h_ = 0;
  std::vector<std::uint8_t> label_;
  std::vector<std::uint16_t> sem_;
  std::vector<float> z_;
};

}  // namespace pitseg::sim
