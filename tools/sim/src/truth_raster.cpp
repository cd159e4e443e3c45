#include "pitseg/sim/truth_raster.hpp"

#include <cmath>
#include <cstring>
#include <fstream>
#include <limits>
#include <stdexcept>

namespace pitseg::sim {

TruthRaster::TruthRaster(double origin_x, double origin_y, double cell, std::size_t width,
                         std::size_t height)
    : x0_(origin_x),
      y0_(origin_y),
      cell_(cell),
      w_(width),
      h_(height),
      label_(width * height, 0),
      sem_(width * height, 0),
      z_(width * height, std::numeric_limits<float>::quiet_NaN()) {}

bool TruthRaster::cell_of(double x, double y, std::size_t& i, std::size_t& j) const noexcept {
  const double gx = (x - x0_) / cell_;
  const double gy = (y - y0_) / cell_;
  if (!(gx >= 0.0) || !(gy >= 0.0)) return false;
  i = static_cast<std::size_t>(gx);
  j = static_cast<std::size_t>(gy);
  return i < w_ && j < h_;
}

std::uint8_t TruthRaster::label_at(double x, double y) const noexcept {
  std::size_t i = 0;
  std::size_t j = 0;
  return cell_of(x, y, i, j) ? label(i, j) : std::uint8_t{0};
}

void TruthRaster::write(const std::string& path) const {
  std::ofstream f(path, std::ios::binary);
  if (!f) throw std::runtime_error(path + ": cannot create truth raster");
  TruthRasterHeader h{};
  std::memcpy(h.magic, kTruthRasterMagic, sizeof h.magic);
  h.version = kTruthRasterVersion;
  h.width = static_cast<std::uint32_t>(w_);
  h.height = static_cast<std::uint32_t>(h_);
  h.origin_x = x0_;
  h.origin_y = y0_;
  h.cell_m = cell_;
  f.write(reinterpret_cast<const char*>(&h), sizeof h);
  f.write(reinterpret_cast<const char*>(label_.data()), static_cast<std::streamsize>(label_.size()));
  f.write(reinterpret_cast<const char*>(sem_.data()), static_cast<std::streamsize>(sem_.size() * 2));
  f.write(reinterpret_cast<const char*>(z_.data()), static_cast<std::streamsize>(z_.size() * 4));
  if (!f) throw std::runtime_error(path + ": write failed");
}

TruthRaster TruthRaster::read(const std::string& path) {
  std::ifstream f(path, std::ios::binary);
  if (!f) throw std::runtime_error(path + ": cannot open truth raster");
  TruthRasterHeader h{};
  f.read(reinterpret_cast<char*>(&h), sizeof h);
  if (!f || std::memcmp(h.magic, kTruthRasterMagic, sizeof h.magic) != 0) {
    throw std::runtime_error(path + ": not a truth raster (bad magic)");
  }
  if (h.version != kTruthRasterVersion) throw std::runtime_error(path + ": unsupported version");
  if (h.width == 0 || h.height == 0 || std::size_t{h.width} * h.height > (std::size_t{1} << 32) ||
      !(h.cell_m > 0.0)) {
    throw std::runtime_error(path + ": implausible raster size");
  }
  TruthRaster r(h.origin_x, h.origin_y, h.cell_m, h.width, h.height);
  f.read(reinterpret_cast<char*>(r.label_.data()), static_cast<std::streamsize>(r.label_.size()));
  f.read(reinterpret_cast<char*>(r.sem_.data()), static_cast<std::streamsize>(r.sem_.size() * 2));
  f.read(reinterpret_cast<char*>(r.z_.data()), static_cast<std::streamsize>(r.z_.size() * 4));
  if (!f) throw std::runtime_error(path + ": truncated truth raster");
  return r;
}

}  // namespace pitseg::sim
