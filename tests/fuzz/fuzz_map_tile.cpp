// Map tiles: decode_tile on raw bytes, and a PriorMap over tiles served from memory (raw, or with
// a well-formed header and CRC around fuzzed layers), queried at fuzzed positions. A tile either
// decodes to consistent layers or is refused with a message; look-ups stay inside the layers.
//
// Input: one geometry byte (tile cells 4..32, cell size, window), then tiles as
// [kind byte][u16 length][bytes] until a record with kind 0xFF, then queries of
// [op byte][x i32][y i32] in centimetres (op bit 7: x/y as raw float bits instead).

#include <algorithm>
#include <array>
#include <cmath>
#include <cstring>
#include <map>
#include <string>
#include <type_traits>
#include <utility>
#include <vector>

#include "fuzz/fuzz_input.hpp"
#include "pitseg/core/map/prior_map.hpp"
#include "pitseg/core/map/tile.hpp"

namespace {

using namespace pitseg;

class MemoryTiles final : public core::TileLoader {
 public:
  std::map<std::pair<std::int32_t, std::int32_t>, std::vector<std::uint8_t>> tiles;
  std::string load(core::TileKey k, std::vector<std::uint8_t>& bytes) override {
    const auto it = tiles.find({k.tx, k.ty});
    if (it == tiles.end()) return "missing tile";
    bytes = it->second;
    return "";
  }
  [[nodiscard]] std::string name(core::TileKey k) const override {
    return "mem:" + std::to_string(k.tx) + "," + std::to_string(k.ty);
  }
};

void check_layers(const core::MapTile& t) {
  const std::size_t n = t.size();
  PITSEG_FUZZ_CHECK(n > 0);
  PITSEG_FUZZ_CHECK(t.ground_z.size() == n && t.ground_gx.size() == n && t.ground_gy.size() == n);
  PITSEG_FUZZ_CHECK(t.ground_var.size() == n && t.ground_count.size() == n && t.count.size() == n);
  PITSEG_FUZZ_CHECK(t.z_min.size() == n && t.z_max.size() == n && t.cell_class.size() == n);
  PITSEG_FUZZ_CHECK(t.flags.size() == n && t.mean.size() == 3 * n && t.cov.size() == 6 * n);
  PITSEG_FUZZ_CHECK(t.runtime.size() == n);
  for (const std::uint8_t c : t.cell_class) PITSEG_FUZZ_CHECK(c <= 3);
}

// A header that decode_tile accepts around whatever layer bytes the fuzzer gave (CRC included),
// so the layers themselves reach the map. Boundary points take what is left after the rasters.
std::vector<std::uint8_t> wrap(core::TileKey key, std::uint32_t cells, float cell_size,
                               std::span<const std::uint8_t> layers) {
  const std::size_t n = std::size_t{cells} * cells;
  const std::size_t raster = n * (4 * 4 + 2 * 2 + 2 * 4 + 2 + 9 * 4);
  std::vector<std::uint8_t> body(layers.begin(), layers.end());
  body.resize(std::max(body.size(), raster), 0);
  const std::size_t nb = (body.size() - raster) / sizeof(core::BoundaryPoint);
  body.resize(raster + nb * sizeof(core::BoundaryPoint));
  // The layers as the bytes hold them; encode_tile() then writes the header and the CRC.
  core::MapTile raw;
  raw.key = key;
  raw.cells = cells;
  raw.cell_size = cell_size;
  std::span<const std::uint8_t> in(body);
  auto take = [&in](auto& v, std::size_t count) {
    using T = typename std::remove_reference_t<decltype(v)>::value_type;
    v.resize(count);
    if (count != 0) std::memcpy(v.data(), in.data(), count * sizeof(T));
    in = in.subspan(count * sizeof(T));
  };
  take(raw.ground_z, n);
  take(raw.ground_gx, n);
  take(raw.ground_gy, n);
  take(raw.ground_var, n);
  take(raw.ground_count, n);
  take(raw.count, n);
  take(raw.z_min, n);
  take(raw.z_max, n);
  take(raw.cell_class, n);
  for (auto& c : raw.cell_class) c = static_cast<std::uint8_t>(c & 3U);  // else refused early
  take(raw.flags, n);
  take(raw.mean, 3 * n);
  take(raw.cov, 6 * n);
  take(raw.boundary, nb);
  return core::encode_tile(raw);
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  fuzz::FuzzInput in(data, size);
  const std::uint8_t geo = in.u8();
  core::MapMetadata meta;
  meta.tile_cells = 4U << (geo & 3U);
  constexpr std::array<float, 4> kCells{0.5F, 1.0F, 0.25F, 2.0F};
  meta.cell_size = kCells[(geo >> 2) & 3U];
  core::PriorMapConfig config;
  config.window_tiles = 1U + ((geo >> 4) & 3U);
  config.load_radius = meta.tile_size() * static_cast<double>(1U + (geo >> 6));
  config.max_loads_per_update = 2;

  MemoryTiles store;
  for (int k = 0; k < 8 && !in.empty(); ++k) {
    const std::uint8_t kind = in.u8();
    if (kind == 0xFF) break;
    const auto bytes = in.record();
    const core::TileKey key{static_cast<std::int8_t>(kind & 0x07) - 4,
                            static_cast<std::int8_t>((kind >> 3) & 0x07) - 4};
    core::MapTile decoded;
    const std::string err = core::decode_tile(bytes, decoded);
    if (err.empty()) check_layers(decoded);
    std::vector<std::uint8_t> tile;
    if ((kind & 0x40) != 0) {
      tile = wrap(key, meta.tile_cells, meta.cell_size, bytes);
      core::MapTile t;
      PITSEG_FUZZ_CHECK(core::decode_tile(tile, t).empty());
      check_layers(t);
    } else {
      tile.assign(bytes.begin(), bytes.end());
    }
    store.tiles[{key.tx, key.ty}] = std::move(tile);
    meta.tiles.push_back(key);
  }

  core::PriorMap map(meta, store, config);
  std::array<core::BoundaryPoint, 64> near{};
  while (!in.empty()) {
    const std::uint8_t op = in.u8();
    const std::uint32_t a = in.u32(), b = in.u32();
    const auto ia = static_cast<std::int32_t>(a), ib = static_cast<std::int32_t>(b);
    float x = static_cast<float>(ia) * 0.01F, y = static_cast<float>(ib) * 0.01F;
    if ((op & 0x80) != 0) {
      std::memcpy(&x, &a, sizeof x);
      std::memcpy(&y, &b, sizeof y);
    }
    switch (op & 3U) {
      case 0: {
        if (!std::isfinite(x) || !std::isfinite(y)) break;
        const core::MapUpdate u = map.update(static_cast<double>(x), static_cast<double>(y));
        PITSEG_FUZZ_CHECK(u.loaded + u.failed <= config.max_loads_per_update);
        PITSEG_FUZZ_CHECK(map.tiles_loaded() <= config.window_tiles * config.window_tiles);
        break;
      }
      case 1: {
        const core::CellRef c = map.cell(x, y);
        if (c.loaded()) {
          PITSEG_FUZZ_CHECK(c.index < c.tile->size());
          (void)c.cell_class();
          (void)c.flags();
          if (c.has_ground()) (void)c.ground_at(x, y);
        }
        break;
      }
      case 2: {
        const float radius = static_cast<float>(op >> 2) * 4.0F;
        const std::size_t n = map.boundary_near(x, y, radius, near);
        PITSEG_FUZZ_CHECK(n <= near.size());
        for (std::size_t i = 0; i < n; ++i) {
          const float dx = near[i].x - x, dy = near[i].y - y;
          PITSEG_FUZZ_CHECK(dx * dx + dy * dy <= radius * radius);
        }
        break;
      }
      default: {
        const core::CellRef c = map.cell_at_index(ia, ib);
        if (c.loaded()) PITSEG_FUZZ_CHECK(c.index < c.tile->size());
        // The coarse ground-block test never denies ground that is there.
        const core::PriorMap::Lookup at = map.lookup();
        const auto r = static_cast<std::int32_t>(op >> 2);
        const bool possible = at.ground_possible(ia, ib, r);
        if (c.has_ground()) PITSEG_FUZZ_CHECK(possible);
        break;
      }
    }
  }
  for (const std::string& e : map.errors()) PITSEG_FUZZ_CHECK(e.rfind("mem:", 0) == 0);
  return 0;
}
