#include "common/obstacles.hpp"

#include <algorithm>
#include <cmath>
#include <string_view>

namespace pitseg::tools {

std::array<bool, core::kMaxSemanticIds> obstacle_classes(const std::vector<std::string>& class_names) {
  static constexpr std::array<std::string_view, 7> kNames{"truck",   "shovel", "light_vehicle", "cone",
                                                          "barrier", "rock",   "person"};
  std::array<bool, core::kMaxSemanticIds> is{};
  bool named = false;
  for (std::size_t id = 0; id < class_names.size() && id < is.size(); ++id) {
    if (class_names[id].empty()) continue;
    named = true;
    is[id] = std::find(kNames.begin(), kNames.end(), class_names[id]) != kNames.end();
  }
  if (!named) {
    for (std::size_t id = 8; id <= 14; ++id) is[id] = true;  // DESIGN.md's ids
  }
  return is;
}

std::uint32_t ObstacleScorer::find(std::uint32_t v) noexcept {
  while (parent_[v] != v) {
    parent_[v] = parent_[parent_[v]];  // path halving
    v = parent_[v];
  }
  return v;
}

namespace {
// A voxel's key: its class and three 16-bit signed cell coordinates (±9.8 km at 0.3 m).
std::uint64_t pack(std::uint16_t sem, std::int32_t ix, std::int32_t iy, std::int32_t iz) {
  auto u16 = [](std::int32_t v) { return static_cast<std::uint64_t>(static_cast<std::uint16_t>(static_cast<std::int16_t>(v))); };
  return (static_cast<std::uint64_t>(sem) << 48U) | (u16(ix) << 32U) | (u16(iy) << 16U) | u16(iz);
}
}  // namespace

void ObstacleScorer::score(std::uint64_t frame, const core::FrameView& points,
                           std::span<const std::uint8_t> truth, std::span<const std::uint8_t> pred,
                           std::span<const std::uint16_t> sem, ObstacleTally& out) {
  out.scored = true;
  out.options = options_;
  const std::size_t n = std::min({points.size(), truth.size(), pred.size(), sem.size()});
  const float inv = 1.0F / options_.link_m;
  // Within the 16-bit cells with room for the neighbours (9.6 km at 0.3 m); a point beyond is no
  // obstacle seen.
  const float reach = 32000.0F * options_.link_m;
  idx_.clear();
  voxel_of_.clear();
  voxels_.clear();
  keys_.clear();
  parent_.clear();
  for (std::size_t i = 0; i < n; ++i) {
    if ((truth[i] & 0x03U) != 2 || sem[i] >= options_.is_obstacle.size() || !options_.is_obstacle[sem[i]]) continue;
    const float x = points.x[i], y = points.y[i], z = points.z[i];
    if (!(std::abs(x) < reach && std::abs(y) < reach && std::abs(z) < reach)) continue;  // also NaN
    const std::uint64_t key = pack(sem[i], static_cast<std::int32_t>(std::floor(x * inv)),
                                   static_cast<std::int32_t>(std::floor(y * inv)),
                                   static_cast<std::int32_t>(std::floor(z * inv)));
    const auto [it, added] = voxels_.try_emplace(key, static_cast<std::uint32_t>(keys_.size()));
    if (added) {
      keys_.push_back(key);
      parent_.push_back(it->second);
    }
    idx_.push_back(static_cast<std::uint32_t>(i));
    voxel_of_.push_back(it->second);
  }
  // Join touching voxels of one class: each voxel looks at the 13 neighbours "before" it.
  for (std::uint32_t v = 0; v < keys_.size(); ++v) {
    const std::uint64_t key = keys_[v];
    const auto s = static_cast<std::uint16_t>(key >> 48U);
    const auto ix = static_cast<std::int16_t>((key >> 32U) & 0xFFFFU);
    const auto iy = static_cast<std::int16_t>((key >> 16U) & 0xFFFFU);
    const auto iz = static_cast<std::int16_t>(key & 0xFFFFU);
    for (int dz = -1; dz <= 1; ++dz) {
      for (int dy = -1; dy <= 1; ++dy) {
        for (int dx = -1; dx <= 1; ++dx) {
          if (dz > 0 || (dz == 0 && (dy > 0 || (dy == 0 && dx >= 0)))) continue;
          const auto it = voxels_.find(pack(s, ix + dx, iy + dy, iz + dz));
          if (it == voxels_.end()) continue;
          const std::uint32_t a = find(v), b = find(it->second);
          if (a != b) parent_[std::max(a, b)] = std::min(a, b);
        }
      }
    }
  }
  groups_.assign(keys_.size(), Group{});
  const auto [ux, uy, uz] = options_.up;
  for (std::size_t k = 0; k < idx_.size(); ++k) {
    const std::uint32_t i = idx_[k];
    Group& g = groups_[find(voxel_of_[k])];
    const float x = points.x[i], y = points.y[i], z = points.z[i];
    const float h = ux * x + uy * y + uz * z;
    const float r = std::sqrt(x * x + y * y + z * z);
    if (g.points == 0) {
      g.lo = g.hi = h;
      g.range = r;
      g.semantic = sem[i];
    }
    g.lo = std::min(g.lo, h);
    g.hi = std::max(g.hi, h);
    g.range = std::min(g.range, r);
    g.sx += static_cast<double>(x);
    g.sy += static_cast<double>(y);
    g.sz += static_cast<double>(z);
    ++g.points;
    if ((pred[i] & 0x03U) != 1) ++g.nonground;
  }
  for (const Group& g : groups_) {
    if (g.points == 0 || g.points < options_.min_points) continue;  // 0: a voxel joined to another
    ObstacleClassTally& t = out.by_class[g.semantic];
    const bool held = 2 * std::uint64_t{g.nonground} > g.points;
    const float height = g.hi - g.lo;
    if (height < options_.min_height_m) {
      ++t.low;
      if (held) ++t.low_held;
      continue;
    }
    ++t.judged;
    t.points += g.points;
    t.nonground += g.nonground;
    if (held) {
      ++t.held;
      continue;
    }
    const double np = g.points;
    out.misses.push_back({frame, g.semantic, g.points, static_cast<float>(g.nonground / np), height, g.range,
                          static_cast<float>(g.sx / np), static_cast<float>(g.sy / np), static_cast<float>(g.sz / np)});
  }
}

}  // namespace pitseg::tools
