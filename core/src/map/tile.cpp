#include "pitseg/core/map/tile.hpp"

#include <zlib.h>

#include <algorithm>
#include <bit>
#include <cmath>
#include <cstring>
#include <limits>

namespace pitseg::core {

static_assert(std::endian::native == std::endian::little,
              "map tiles are little-endian; add byte swapping for this platform");

void MapTile::reset(TileKey k, std::uint32_t n, float cell) {
  key = k;
  cells = n;
  cell_size = cell;
  const std::size_t m = size();
  const float nan = std::numeric_limits<float>::quiet_NaN();
  ground_z.assign(m, nan);
  ground_gx.assign(m, 0.0F);
  ground_gy.assign(m, 0.0F);
  ground_var.assign(m, 0.0F);
  ground_count.assign(m, 0);
  count.assign(m, 0);
  z_min.assign(m, nan);
  z_max.assign(m, nan);
  cell_class.assign(m, static_cast<std::uint8_t>(CellClass::kUnknown));
  flags.assign(m, 0);
  mean.assign(3 * m, nan);
  cov.assign(6 * m, nan);
  boundary.clear();
  runtime.clear();
}

void MapTile::pack_runtime() {
  const std::size_t n = size();
  runtime.assign(n, RuntimeCell{});
  for (std::size_t i = 0; i < n; ++i) {
    RuntimeCell& r = runtime[i];
    r.z = ground_z[i];
    r.gx = ground_gx[i];
    r.gy = ground_gy[i];
    r.var = ground_var[i];
    r.cell_class = cell_class[i];
    r.flags = flags[i];
  }
  const std::uint32_t b = block_cells();
  const std::uint32_t nb = b == 0 ? 0 : (cells + b - 1) / b;  // a map's tiles: a power of two
  ground_blocks.assign(std::size_t{nb} * nb, 0);
  for (std::uint32_t y = 0; y < cells; ++y) {
    for (std::uint32_t x = 0; x < cells; ++x) {
      if (!std::isnan(ground_z[std::size_t{y} * cells + x])) ground_blocks[std::size_t{y / b} * nb + x / b] = 1;
    }
  }
}

std::uint32_t MapTile::block_cells() const noexcept { return std::min(cells, kGroundBlockCells); }

namespace {

template <typename T>
void put(std::vector<std::uint8_t>& out, const std::vector<T>& v) {
  const auto* p = reinterpret_cast<const std::uint8_t*>(v.data());
  out.insert(out.end(), p, p + v.size() * sizeof(T));
}

template <typename T>
void put_scalar(std::uint8_t* at, T v) {
  std::memcpy(at, &v, sizeof v);
}

template <typename T>
T get_scalar(const std::uint8_t* at) {
  T v;
  std::memcpy(&v, at, sizeof v);
  return v;
}

template <typename T>
bool take(std::span<const std::uint8_t>& in, std::vector<T>& v, std::size_t n) {
  const std::size_t bytes = n * sizeof(T);
  if (in.size() < bytes) return false;
  v.resize(n);
  if (bytes != 0) std::memcpy(v.data(), in.data(), bytes);  // data() may be null when empty
  in = in.subspan(bytes);
  return true;
}

std::size_t payload_size(std::size_t cells, std::size_t boundary) {
  return cells * (4 * 4 + 2 * 2 + 2 * 4 + 2 + 9 * 4) + boundary * sizeof(BoundaryPoint);
}

std::uint32_t tile_crc(std::span<const std::uint8_t> bytes) {
  // zlib's CRC-32 (the same polynomial and result as boost::crc_32_type, which the format was
  // written with) at ~9x the speed: it was most of a tile's load time.
  uLong crc = ::crc32(0L, Z_NULL, 0);
  std::size_t off = 0;
  while (off < bytes.size()) {
    const auto chunk = static_cast<uInt>(std::min<std::size_t>(bytes.size() - off, 1U << 30));
    crc = ::crc32(crc, bytes.data() + off, chunk);
    off += chunk;
  }
  return static_cast<std::uint32_t>(crc);
}

}  // namespace

std::vector<std::uint8_t> encode_tile(const MapTile& t) {
  std::vector<std::uint8_t> out(kTileHeaderSize, 0);
  out.reserve(kTileHeaderSize + payload_size(t.size(), t.boundary.size()));
  put(out, t.ground_z);
  put(out, t.ground_gx);
  put(out, t.ground_gy);
  put(out, t.ground_var);
  put(out, t.ground_count);
  put(out, t.count);
  put(out, t.z_min);
  put(out, t.z_max);
  put(out, t.cell_class);
  put(out, t.flags);
  put(out, t.mean);
  put(out, t.cov);
  put(out, t.boundary);
  const std::uint64_t payload = out.size() - kTileHeaderSize;
  std::uint8_t* h = out.data();
  put_scalar(h + 0, kTileMagic);
  put_scalar(h + 4, kTileFormatVersion);
  put_scalar(h + 8, t.key.tx);
  put_scalar(h + 12, t.key.ty);
  put_scalar(h + 16, t.cells);
  put_scalar(h + 20, t.cell_size);
  put_scalar(h + 24, static_cast<std::uint32_t>(t.boundary.size()));
  put_scalar(h + 32, payload);
  put_scalar(h + 40, tile_crc(std::span<const std::uint8_t>(out).subspan(kTileHeaderSize)));
  return out;
}

std::string decode_tile(std::span<const std::uint8_t> bytes, MapTile& t) {
  if (bytes.size() < kTileHeaderSize) return "truncated tile (no complete header)";
  const std::uint8_t* h = bytes.data();
  if (get_scalar<std::uint32_t>(h) != kTileMagic) return "not a pitseg map tile (wrong magic)";
  const auto version = get_scalar<std::uint32_t>(h + 4);
  if (version != kTileFormatVersion) {
    return "unsupported tile format version " + std::to_string(version) + " (this build reads " +
           std::to_string(kTileFormatVersion) + ")";
  }
  const auto cells = get_scalar<std::uint32_t>(h + 16);
  const auto cell_size = get_scalar<float>(h + 20);
  const auto nb = get_scalar<std::uint32_t>(h + 24);
  const auto payload = get_scalar<std::uint64_t>(h + 32);
  if (cells == 0 || cells > 4096 || !(cell_size > 0.0F) || !std::isfinite(cell_size)) {
    return "inconsistent tile header (cells " + std::to_string(cells) + ")";
  }
  const std::size_t n = std::size_t{cells} * cells;
  if (nb > 10'000'000 || payload != payload_size(n, nb)) return "inconsistent tile header sizes";
  if (bytes.size() < kTileHeaderSize + payload) return "truncated tile (payload cut short)";
  std::span<const std::uint8_t> in = bytes.subspan(kTileHeaderSize, payload);
  if (tile_crc(in) != get_scalar<std::uint32_t>(h + 40)) return "tile CRC mismatch (corrupt)";
  t.key = {get_scalar<std::int32_t>(h + 8), get_scalar<std::int32_t>(h + 12)};
  t.cells = cells;
  t.cell_size = cell_size;
  const bool ok = take(in, t.ground_z, n) && take(in, t.ground_gx, n) && take(in, t.ground_gy, n) &&
                  take(in, t.ground_var, n) && take(in, t.ground_count, n) && take(in, t.count, n) &&
                  take(in, t.z_min, n) && take(in, t.z_max, n) && take(in, t.cell_class, n) &&
                  take(in, t.flags, n) && take(in, t.mean, 3 * n) && take(in, t.cov, 6 * n) &&
                  take(in, t.boundary, nb);
  if (!ok) return "truncated tile payload";
  for (std::uint8_t c : t.cell_class) {
    if (c > static_cast<std::uint8_t>(CellClass::kMixed)) return "invalid cell class in tile";
  }
  t.pack_runtime();
  return "";
}

}  // namespace pitseg::core
