#include "map/map_builder.hpp"

#include <Eigen/Dense>
#include <algorithm>
#include <limits>
#include <map>
#include <cmath>
#include <numbers>
#include <optional>
#include <unordered_map>
#include <unordered_set>
#include <utility>

#include "pitseg/core/deskew.hpp"

namespace pitseg::tools::map {

namespace {

constexpr std::uint8_t kGround = 1;
constexpr std::uint8_t kNonGround = 2;

// A crest's faces are looked for this many cells either side of it (at 0.5 m cells 1.5 m along
// the grid's axes, 2.1 m along its diagonals). A face of 33-40 degrees falls by a step within two
// cells; a crest cell more than about a metre from both faces is missed, but such a wide top
// fails regions()' width test anyway.
constexpr int kRidgeCells = 3;
// A face falls away steeper than this (rise over run; 1 = 45°): steeper than a berm's dumped flank
// or a rough floor's swell, as a bench's face or a cut is.
constexpr double kFaceGrade = 1.0;
// A cell at a toe takes a ground layer (toe_layers()) from this many points within the ground
// band of its lowest, when the face rising beside it belongs to non-ground structure whose
// extent reaches this far (m): a wall along the road, not a rock or a parked machine.
constexpr std::size_t kToeMinPoints = 3;
constexpr float kToeStructureExtent = 20.0F;

std::int64_t floor_div(double v, double step) { return static_cast<std::int64_t>(std::floor(v / step)); }

std::uint64_t voxel_key(std::int64_t x, std::int64_t y, std::int64_t z) {
  constexpr std::uint64_t kMask = (1ULL << 21) - 1;
  return ((static_cast<std::uint64_t>(x) & kMask) << 42) |
         ((static_cast<std::uint64_t>(y) & kMask) << 21) | (static_cast<std::uint64_t>(z) & kMask);
}

std::int64_t cell_key(std::int64_t gx, std::int64_t gy) {
  return static_cast<std::int64_t>((static_cast<std::uint64_t>(gx) << 32) ^
                                   (static_cast<std::uint64_t>(gy) & 0xFFFFFFFFULL));
}

struct Voxel {
  double sx = 0, sy = 0, sz = 0;
  std::uint32_t n = 0;
  double t_first = 0, t_last = 0;
  float min_range = std::numeric_limits<float>::max();  // nearest the sensor ever saw it, m
  std::uint64_t first_frame = 0;
  // Hits while the voxel was within dense_range of the sensor (first/last such frame, count).
  std::uint64_t near_first = 0, near_last = 0, near_counted = ~0ULL;
  std::uint16_t near_frames = 0;
  // Survey points of each truth class, saturating (--score-truth only; in near_frames' padding).
  std::uint16_t truth_ground = 0, truth_nonground = 0, truth_ignore = 0;
  std::uint64_t last_frame = ~0ULL;
  std::uint16_t frames = 0;
  std::uint8_t passes = 0;
};

struct Point {
  float x, y, z;
  std::uint8_t label = 0;
  std::uint16_t truth_ground = 0, truth_nonground = 0, truth_ignore = 0;
};

struct Cell {
  std::int64_t gx = 0, gy = 0;
  std::vector<std::uint32_t> pts;
  float zlow = 0;
  float zhigh = 0;
  float zstruct = std::numeric_limits<float>::quiet_NaN();  // 75th percentile of non-ground heights
  float gxs = 0, gys = 0;  // slope of the lowest surface
  float slope_deg = 0;
  bool flat = false;
  bool slope_measured = false;  // the 3x3 plane had enough cells (else the slope is taken as 0)
  bool level_top = false;  // the cell's own points lie on a gentle plane (a ledge too narrow for the 3x3)
  bool ridge = false;      // a crest: its lowest surface falls away on two opposite sides (never flat)
  bool ground_slope = false;  // gxs, gys are a ground slope: the 3x3 plane or the floor side's was flat, or fill_holes() interpolated it
  bool floor_side = false;    // flat by its floor side (slopes()): a crest row whose 3x3 plane took in the face
  bool ledge = false;      // ground of a ledge (ledges()): no road edge, no way onto it from the road
  bool toe_layer = false;  // a toe's cell given a ground layer (toe_layers()): no road edge of its own
  bool trajectory = false;
  int region = -1;
  bool ground_region = false;
  // Outputs.
  float gz = std::numeric_limits<float>::quiet_NaN(), ggx = 0, ggy = 0, gvar = 0;
  std::uint16_t ground_count = 0;
  std::uint8_t cls = 0, flags = 0;
};

}  // namespace

struct MapBuilder::Impl {
  BuildConfig config;
  core::Rig rig;
  std::unordered_map<std::uint64_t, Voxel> voxels;
  std::unordered_map<std::uint64_t, Voxel> coarse;  // transient test at a coarser scale
  std::unordered_set<std::int64_t> trajectory;
  std::vector<std::uint32_t> valid;
  std::vector<float> mx, my, mz;
  std::vector<Point> points;
  std::vector<Cell> cells;
  std::unordered_map<std::int64_t, std::uint32_t> cell_index;
  std::vector<core::MapTile> tiles;
  std::vector<LabelledPoint> out_points;
  BuildStats stats;
  bool finished = false;

  Cell* cell_at(std::int64_t gx, std::int64_t gy) {
    auto it = cell_index.find(cell_key(gx, gy));
    return it == cell_index.end() ? nullptr : &cells[it->second];
  }

  /// The connected component of `start`: cells within `radius` (each axis) of a member that
  /// `joins(member, cell, dx, dy)` accepts and whose `id_of(index)` is still -1; each gets `id`.
  /// Fills members (start first); stack is scratch.
  template <class IdOf, class Joins>
  void grow(std::uint32_t start, int id, int radius, IdOf id_of, Joins joins, std::vector<std::uint32_t>& stack,
            std::vector<std::uint32_t>& members) {
    members.clear();
    stack.assign(1, start);
    id_of(start) = id;
    while (!stack.empty()) {
      const std::uint32_t k = stack.back();
      stack.pop_back();
      members.push_back(k);
      const Cell& cl = cells[k];
      for (int dy = -radius; dy <= radius; ++dy) {
        for (int dx = -radius; dx <= radius; ++dx) {
          auto it = cell_index.find(cell_key(cl.gx + dx, cl.gy + dy));
          if (it == cell_index.end() || id_of(it->second) >= 0 || !joins(cl, cells[it->second], dx, dy)) continue;
          id_of(it->second) = id;
          stack.push_back(it->second);
        }
      }
    }
  }

  void filter_voxels();
  void make_cells();
  void slopes();
  std::optional<Eigen::Vector2d> floor_side_slope(const Cell& cl, double tan_max);
  void regions();
  void ledges();
  void extend_ground();
  void toe_layers();
  void label_points();
  void cell_layers();
  void layer(Cell& cl, float zbase);
  void boundaries();
  void fill_holes();
  void undecided();
  // Whether terrain within two cells of cl lies higher (first) or lower (second) by more than
  // max_step: a toe or a rise beside it, a crest or a face below it.
  std::pair<bool, bool> rise_fall_near(const Cell& cl) {
    bool up = false, down = false;
    for (int dy = -2; dy <= 2; ++dy) {
      for (int dx = -2; dx <= 2; ++dx) {
        const Cell* nb = cell_at(cl.gx + dx, cl.gy + dy);
        if (nb == nullptr) continue;
        up = up || nb->zlow > cl.zlow + config.max_step;
        down = down || nb->zlow < cl.zlow - config.max_step;
      }
    }
    return {up, down};
  }
  void make_tiles();
  void score_truth();
  TruthScore truth;
};

MapBuilder::MapBuilder(const BuildConfig& config, const core::Rig& rig)
    : impl_(std::make_unique<Impl>()) {
  impl_->config = config;
  impl_->rig = rig;
  impl_->mx.resize(core::kMaxPointsPerFrame);
  impl_->my.resize(core::kMaxPointsPerFrame);
  impl_->mz.resize(core::kMaxPointsPerFrame);
}

MapBuilder::~MapBuilder() = default;

const std::vector<core::MapTile>& MapBuilder::tiles() const noexcept { return impl_->tiles; }
const std::vector<LabelledPoint>& MapBuilder::points() const noexcept { return impl_->out_points; }
const BuildStats& MapBuilder::stats() const noexcept { return impl_->stats; }
const TruthScore& MapBuilder::truth_score() const noexcept { return impl_->truth; }
const BuildConfig& MapBuilder::config() const noexcept { return impl_->config; }

bool MapBuilder::add_frame(const core::FrameView& f, const core::PoseBuffer& poses, int pass,
                           std::span<const std::uint8_t> truth) {
  Impl& s = *impl_;
  ++s.stats.frames;
  if (!truth.empty()) ++s.truth.frames_with_truth;
  const std::int64_t t_ref = (f.meta != nullptr ? f.meta->stamp_utc_us : 0) + 50'000;
  const core::PoseQuery q = poses.at(t_ref);
  if (!q.ok()) {
    ++s.stats.frames_without_pose;
    return false;
  }
  s.valid.clear();
  for (std::size_t i = 0; i < f.size(); ++i) {
    if (f.valid[i] == 0) continue;
    ++s.stats.points_in;
    const float r2 = f.x[i] * f.x[i] + f.y[i] * f.y[i] + f.z[i] * f.z[i];
    if (r2 < s.config.min_range * s.config.min_range || r2 > s.config.max_range * s.config.max_range) continue;
    s.valid.push_back(static_cast<std::uint32_t>(i));
  }
  s.stats.packets_without_pose += core::deskew_to_map(f, s.valid, poses, q.pose, s.rig.vehicle_from_lidar,
                                                      true, s.mx, s.my, s.mz);
  const double t = static_cast<double>(t_ref) * 1e-6;
  const double v = s.config.voxel;
  for (std::uint32_t i : s.valid) {
    Voxel& vx = s.voxels[voxel_key(floor_div(s.mx[i], v), floor_div(s.my[i], v), floor_div(s.mz[i], v))];
    if (vx.n == 0) {
      vx.t_first = t;
      vx.first_frame = s.stats.frames;
    }
    const float range = std::sqrt(f.x[i] * f.x[i] + f.y[i] * f.y[i] + f.z[i] * f.z[i]);
    vx.min_range = std::min(vx.min_range, range);
    if (range < s.config.dense_range && vx.near_counted != s.stats.frames) {
      if (vx.near_frames == 0) vx.near_first = s.stats.frames;
      vx.near_last = s.stats.frames;
      vx.near_counted = s.stats.frames;
      if (vx.near_frames < 65535) ++vx.near_frames;
    }
    vx.sx += s.mx[i];
    vx.sy += s.my[i];
    vx.sz += s.mz[i];
    ++vx.n;
    vx.t_last = t;
    if (vx.last_frame != s.stats.frames) {
      vx.last_frame = s.stats.frames;
      if (vx.frames < 65535) ++vx.frames;
    }
    vx.passes |= static_cast<std::uint8_t>(1U << (pass & 7));
    if (i < truth.size()) {
      const unsigned tc = truth[i] & 0x03U;
      std::uint16_t* count = tc == 1 ? &vx.truth_ground : tc == 2 ? &vx.truth_nonground
                             : tc == 3 ? &vx.truth_ignore : nullptr;
      if (count != nullptr && *count < std::numeric_limits<std::uint16_t>::max()) ++*count;
    }
    const double cv = s.config.transient_voxel;
    Voxel& cx = s.coarse[voxel_key(floor_div(s.mx[i], cv), floor_div(s.my[i], cv), floor_div(s.mz[i], cv))];
    if (cx.n == 0) cx.t_first = t;
    ++cx.n;
    cx.t_last = t;
    if (cx.last_frame != s.stats.frames) {
      cx.last_frame = s.stats.frames;
      if (cx.frames < 65535) ++cx.frames;
    }
    cx.passes |= static_cast<std::uint8_t>(1U << (pass & 7));
    ++s.stats.points_used;
  }
  // The ground under the vehicle is certainly drivable: remember the footprint.
  const double c = s.config.cell;
  const Eigen::Vector3d p = q.pose.translation();
  for (int dy = -3; dy <= 3; ++dy) {
    for (int dx = -3; dx <= 3; ++dx) {
      s.trajectory.insert(cell_key(floor_div(p.x(), c) + dx, floor_div(p.y(), c) + dy));
    }
  }
  return true;
}

void MapBuilder::Impl::filter_voxels() {
  stats.voxels = voxels.size();
  points.reserve(voxels.size());
  // Sparse far ground hits a fine voxel once; its coarse voxel is hit over many frames. A moving
  // object occupies a coarse voxel only while it passes, so confirmation is tested there.
  const double cv = config.transient_voxel;
  for (const auto& [key, v] : voxels) {
    const double n = v.n;
    const double x = v.sx / n, y = v.sy / n, z = v.sz / n;
    const auto it = coarse.find(voxel_key(floor_div(x, cv), floor_div(y, cv), floor_div(z, cv)));
    const Voxel* c = it == coarse.end() ? &v : &it->second;
    bool confirmed = c->frames >= config.min_hits &&
                     (c->t_last - c->t_first >= double{config.min_span_s} || (c->passes & (c->passes - 1)) != 0);
    // Close to the sensor a real surface is hit in almost every frame that sees it; airborne dust
    // and spurious returns hit a voxel now and then.
    if (confirmed && v.near_frames > 0) {
      const double elapsed = static_cast<double>(v.near_last - v.near_first + 1);
      confirmed = v.frames >= config.min_hits_dense &&
                  static_cast<double>(v.near_frames) >= config.min_hit_ratio * elapsed;
    }
    if (!confirmed) {
      ++stats.voxels_transient;
      continue;
    }
    points.push_back({static_cast<float>(x), static_cast<float>(y), static_cast<float>(z), 0, v.truth_ground,
                      v.truth_nonground, v.truth_ignore});
  }
  coarse.clear();
  // Deterministic order regardless of the hash map's iteration order.
  std::sort(points.begin(), points.end(), [](const Point& a, const Point& b) {
    return a.x != b.x ? a.x < b.x : (a.y != b.y ? a.y < b.y : a.z < b.z);
  });
  voxels.clear();
}

void MapBuilder::Impl::make_cells() {
  const double c = config.cell;
  for (std::uint32_t i = 0; i < points.size(); ++i) {
    const std::int64_t gx = floor_div(points[i].x, c), gy = floor_div(points[i].y, c);
    const std::int64_t key = cell_key(gx, gy);
    auto [it, added] = cell_index.try_emplace(key, static_cast<std::uint32_t>(cells.size()));
    if (added) {
      cells.emplace_back();
      cells.back().gx = gx;
      cells.back().gy = gy;
      cells.back().trajectory = trajectory.count(key) != 0;
    }
    cells[it->second].pts.push_back(i);
  }
  for (Cell& cl : cells) {
    float zl = std::numeric_limits<float>::max(), zh = -zl;
    for (std::uint32_t i : cl.pts) {
      zl = std::min(zl, points[i].z);
      zh = std::max(zh, points[i].z);
    }
    cl.zlow = zl;
    cl.zhigh = zh;
  }
}

// The gradient of a crest row's floor side, or none (slopes() says when a cell has one).
std::optional<Eigen::Vector2d> MapBuilder::Impl::floor_side_slope(const Cell& cl, double tan_max) {
  const double c = config.cell;
  static constexpr int kSides[4][2] = {{1, 0}, {-1, 0}, {0, 1}, {0, -1}};
  for (const auto& side : kSides) {
    Eigen::Matrix3d sa = Eigen::Matrix3d::Zero();
    Eigen::Vector3d sb = Eigen::Vector3d::Zero();
    int sn = 0;
    bool side_steps = true;
    bool drop = false;  // the other side falls away as a face does
    for (int dy = -1; dy <= 1 && side_steps; ++dy) {
      for (int dx = -1; dx <= 1; ++dx) {
        const Cell* nb = cell_at(cl.gx + dx, cl.gy + dy);
        if (nb == nullptr) continue;
        const double dist = c * std::hypot(dx, dy);
        if (dx * side[0] + dy * side[1] < 0) {  // the other side may only fall away
          if (nb->zlow > cl.zlow + config.max_step) {
            side_steps = false;
            break;
          }
          drop = drop || nb->zlow < cl.zlow - config.max_step - dist * kFaceGrade;
          continue;
        }
        if (std::abs(nb->zlow - cl.zlow) > config.max_step + dist * tan_max) {
          side_steps = false;
          break;
        }
        const Eigen::Vector3d row(1.0, dx * c, dy * c);
        sa += row * row.transpose();
        sb += row * double{nb->zlow};
        ++sn;
      }
    }
    if (!side_steps) continue;
    for (int t = -1; t <= 1 && !drop; ++t) {  // two cells out on the other side
      const int fx = -2 * side[0] + t * side[1], fy = -2 * side[1] + t * side[0];
      const Cell* far = cell_at(cl.gx + fx, cl.gy + fy);
      drop = far != nullptr && far->zlow < cl.zlow - config.max_step - c * std::hypot(fx, fy) * kFaceGrade;
    }
    if (!drop || sn < 4 || std::abs(sa.determinant()) <= 1e-9) continue;
    // The floor goes on: two or three cells out on this side (as far as a ridge's faces are
    // looked for) one cell at least is seen, and every one seen lies at the cell's level (a
    // berm's crest row, its back face unseen, has nothing there).
    bool goes_on = false;
    for (int k = 2; k <= kRidgeCells; ++k) {
      const Cell* nb = cell_at(cl.gx + side[0] * k, cl.gy + side[1] * k);
      if (nb == nullptr) continue;
      if (std::abs(nb->zlow - cl.zlow) > config.max_step + c * k * tan_max) {
        goes_on = false;
        break;
      }
      goes_on = true;
    }
    if (!goes_on) continue;
    const Eigen::Vector3d p = sa.ldlt().solve(sb);
    if (std::hypot(p[1], p[2]) < tan_max) return Eigen::Vector2d(p[1], p[2]);
  }
  return std::nullopt;
}

void MapBuilder::Impl::slopes() {
  const double c = config.cell;
  const double tan_max = std::tan(config.max_ground_slope_deg * std::numbers::pi / 180.0);
  for (Cell& cl : cells) {
    // Plane through the lowest surfaces of the 3x3 neighbourhood.
    Eigen::Matrix3d a = Eigen::Matrix3d::Zero();
    Eigen::Vector3d b = Eigen::Vector3d::Zero();
    int n = 0;
    for (int dy = -1; dy <= 1; ++dy) {
      for (int dx = -1; dx <= 1; ++dx) {
        const Cell* nb = cell_at(cl.gx + dx, cl.gy + dy);
        if (nb == nullptr) continue;
        const Eigen::Vector3d row(1.0, dx * c, dy * c);
        a += row * row.transpose();
        b += row * double{nb->zlow};
        ++n;
      }
    }
    if (n >= 4 && std::abs(a.determinant()) > 1e-9) {
      const Eigen::Vector3d p = a.ldlt().solve(b);
      cl.gxs = static_cast<float>(p[1]);
      cl.gys = static_cast<float>(p[2]);
      cl.slope_measured = true;
    }
    cl.slope_deg = static_cast<float>(std::atan(std::hypot(cl.gxs, cl.gys)) * 180.0 / std::numbers::pi);
    // A cell is flat when its lowest surface is gentle and so is each step to its neighbours.
    bool steps_ok = true;
    for (int dy = -1; dy <= 1 && steps_ok; ++dy) {
      for (int dx = -1; dx <= 1; ++dx) {
        const Cell* nb = cell_at(cl.gx + dx, cl.gy + dy);
        if (nb == nullptr || nb == &cl) continue;
        const double dist = c * std::hypot(dx, dy);
        if (std::abs(nb->zlow - cl.zlow) > config.max_step + dist * tan_max) {
          steps_ok = false;
          break;
        }
      }
    }
    // A crest: the lowest surface falls away by more than a step on two opposite sides within
    // kRidgeCells (a berm's front and back faces). Its 3x3 plane spans the ridge and is level
    // across it, so it passed as flat: where the berm sinks low enough for the ground's region to
    // reach its crest, the region grew along the crest, the crest became ground at its own height
    // and the faces beside it were filled in (narrow_curves seed 404, switchback_dust seed 303).
    // Never flat. A road's crown falls by centimetres; a bench's crest row falls on one side only.
    auto falls_toward = [&](int dx, int dy) {
      for (int k = 1; k <= kRidgeCells; ++k) {
        const Cell* nb = cell_at(cl.gx + dx * k, cl.gy + dy * k);
        if (nb != nullptr && nb->zlow < cl.zlow - config.max_step) return true;
      }
      return false;
    };
    static constexpr int kAxes[4][2] = {{1, 0}, {0, 1}, {1, 1}, {1, -1}};
    for (const auto& ax : kAxes) {
      if (falls_toward(ax[0], ax[1]) && falls_toward(-ax[0], -ax[1])) {
        cl.ridge = true;
        break;
      }
    }
    cl.flat = cl.slope_deg < config.max_ground_slope_deg && steps_ok && !cl.ridge;
    // A bench's crest row: its 3x3 plane takes in the face falling away beside it and tilts past
    // the limit although the cell lies on the floor. Where the floor behind it is seen sparsely
    // (far scan lines, half their cells empty), extend_ground()'s crest join finds too few level
    // ground cells beside it (narrow_curves seeds 202 and 404). Such a cell is flat by its floor
    // side when
    // - the cell and its neighbours on one side of an axis make a gentle plane with gentle steps,
    // - the floor goes on beyond them (the cells seen two and three out on that side are level),
    // - none of the neighbours on the other side rises by a step, and one of them, or of the
    //   cells two out there, lies lower by more than a step plus kFaceGrade times its distance
    //   (58° past the step one cell out, 52° two out).
    // A rough floor's swell or a berm's dumped flank falls less steeply (switchback_dust's bench
    // floors, truth non-ground at 15-23°, stay as they were); across a face's slope no side is
    // gentle; a toe rises on the other side.
    if (!cl.flat && !cl.ridge) {
      if (const auto g = floor_side_slope(cl, tan_max)) {
        cl.gxs = static_cast<float>(g->x());
        cl.gys = static_cast<float>(g->y());
        cl.slope_deg = static_cast<float>(std::atan(g->norm()) * 180.0 / std::numbers::pi);
        cl.flat = true;
        cl.floor_side = true;
      }
    }
    cl.ground_slope = cl.flat;
    // The cell's own points: a plane through them all, gentle, and no taller than a step.
    if (cl.pts.size() >= 4 && cl.zhigh - cl.zlow < config.max_step) {
      const double cx = (static_cast<double>(cl.gx) + 0.5) * c, cy = (static_cast<double>(cl.gy) + 0.5) * c;
      Eigen::Matrix3d m = Eigen::Matrix3d::Zero();
      Eigen::Vector3d v = Eigen::Vector3d::Zero();
      for (std::uint32_t i : cl.pts) {
        const Eigen::Vector3d row(1.0, points[i].x - cx, points[i].y - cy);
        m += row * row.transpose();
        v += row * double{points[i].z};
      }
      // The points must spread over the cell both ways (not one row along a contour line).
      const double spread = 0.01 * static_cast<double>(cl.pts.size());  // (0.1 m)² each way
      if (m(1, 1) > spread && m(2, 2) > spread && std::abs(m.determinant()) > 1e-12) {
        const Eigen::Vector3d p = m.ldlt().solve(v);
        cl.level_top = std::atan(std::hypot(p[1], p[2])) * 180.0 / std::numbers::pi < config.max_ground_slope_deg;
      }
    }
  }
}

void MapBuilder::Impl::regions() {
  // Connected flat regions (neighbours up to three cells away, so sparse far ground stays
  // connected; the step allowed grows with the distance). A region is ground when it is wide
  // somewhere — some cell has no non-flat cell within half the minimum width (berm crests
  // fail this) — and it carries the survey route, or is large, or lies at the foot of rising
  // terrain (a bench, a setback) and not on top of what is around it.
  const auto r = static_cast<int>(std::ceil(0.5F * config.min_region_width / config.cell));
  const double tan_max = std::tan(config.max_ground_slope_deg * std::numbers::pi / 180.0);
  std::vector<std::uint32_t> stack;
  std::vector<std::uint32_t> members;
  std::vector<std::vector<std::uint32_t>> isolated;  // small wide patches with no lower terrain beside them
  int next = 0;
  for (std::uint32_t start = 0; start < cells.size(); ++start) {
    if (!cells[start].flat || cells[start].region >= 0) continue;
    const int id = next++;
    grow(
        start, id, 3, [&](std::uint32_t k) -> int& { return cells[k].region; },
        [&](const Cell& cl, const Cell& nb, int dx, int dy) {
          const double dist = config.cell * std::hypot(dx, dy);
          return nb.flat && std::abs(nb.zlow - cl.zlow) <= config.max_step + 0.5 * dist * tan_max;
        },
        stack, members);
    bool route = false, wide = false, rises = false;
    std::size_t on_top = 0;  // members with lower terrain beside them
    for (std::uint32_t k : members) {
      const Cell& cl = cells[k];
      route = route || cl.trajectory;
      // Terrain beside the region climbs (a berm, a wall): the region is a bench or setback at the
      // foot of it. An object's top only has lower ground around it.
      bool falls = false;
      for (int dy = -2; dy <= 2; ++dy) {
        for (int dx = -2; dx <= 2; ++dx) {
          const Cell* nb = cell_at(cl.gx + dx, cl.gy + dy);
          if (nb == nullptr || nb->region == id) continue;
          // A crest beside is the top of what the region lies on, not terrain rising over it: a
          // region on a berm's corner, its crest cells now no members, would otherwise pass as a
          // foot (intersection_ramp seed 303). A floor at a berm's foot has its face rising too.
          rises = rises || (!nb->ridge && nb->zlow > cl.zlow + config.max_step);
          falls = falls || nb->zlow < cl.zlow - config.max_step;
        }
      }
      on_top += falls ? 1 : 0;
      if (wide) continue;
      bool clear = true;
      for (int dy = -r; dy <= r && clear; ++dy) {
        for (int dx = -r; dx <= r; ++dx) {
          if (dx * dx + dy * dy > r * r) continue;
          const Cell* nb = cell_at(cl.gx + dx, cl.gy + dy);
          if (nb != nullptr && nb->region != id) {
            clear = false;
            break;
          }
        }
      }
      wide = clear;
    }
    const double area = static_cast<double>(members.size()) * config.cell * config.cell;
    // At the foot of rising terrain, most of the region lies lower than all beside it. A region
    // with lower terrain beside half its cells or more is a top: a berm's crest, whose cells
    // beyond the crest the road never sees, so the width test passes it. (With the far face
    // never seen, the row next to it has nothing lower beside it: half of a two-row top.)
    const bool foot = rises && area >= config.min_foot_area && 2 * on_top < members.size();
    const bool ground = wide && (route || area >= config.min_region_area || foot);
    for (std::uint32_t k : members) cells[k].ground_region = ground;
    if (!ground && wide && on_top == 0 && !rises) isolated.emplace_back(members.begin(), members.end());
  }
  // A small wide flat patch with no lower and no higher terrain beside it stands on nothing and
  // at the foot of nothing: it is the lowest surface there, only seen in pieces (far pit floor
  // between occlusions). Object tops, berm crests and bench edges have lower terrain next to
  // them. Its flatness must have been measured (a 3x3 plane, not a lone cell whose slope is taken
  // as 0: a sparse cell on a berm face looks like that). A patch within reach of accepted ground
  // (the connection radius above) that did not join it is a step off that ground, not more of it.
  for (const std::vector<std::uint32_t>& patch : isolated) {
    bool near_ground = false, measured = false;
    for (std::uint32_t k : patch) measured = measured || cells[k].slope_measured;
    if (!measured) continue;
    for (std::uint32_t k : patch) {
      const Cell& cl = cells[k];
      for (int dy = -3; dy <= 3 && !near_ground; ++dy) {
        for (int dx = -3; dx <= 3; ++dx) {
          const Cell* nb = cell_at(cl.gx + dx, cl.gy + dy);
          if (nb != nullptr && nb->region != cl.region && nb->ground_region) {
            near_ground = true;
            break;
          }
        }
      }
      if (near_ground) break;
    }
    if (!near_ground) {
      for (std::uint32_t k : patch) cells[k].ground_region = true;
    }
  }
}

void MapBuilder::Impl::ledges() {
  // A ledge: level ground too narrow for the width test (or for the 3x3 plane: its neighbours
  // are the faces beside it), with terrain rising on one side and falling away on the other: a
  // bench floor between a berm or the next face and the crest, of which the road below sees only
  // a strip. A berm crest, a barrier's or an object's top has lower terrain on every side.
  std::vector<std::uint32_t> stack, members;
  std::vector<int> comp(cells.size(), -1);
  auto candidate = [&](const Cell& cl) { return !cl.ground_region && (cl.flat || cl.level_top); };
  int next = 0;
  for (std::uint32_t start = 0; start < cells.size(); ++start) {
    if (!candidate(cells[start]) || comp[start] >= 0) continue;
    const int id = next++;
    grow(
        start, id, 1, [&](std::uint32_t k) -> int& { return comp[k]; },
        [&](const Cell& cl, const Cell& nb, int, int) {
          return candidate(nb) && std::abs(nb.zlow - cl.zlow) <= config.max_step;
        },
        stack, members);
    if (members.size() < 4) continue;
    // Its cells with higher terrain within two cells, and with lower: most rise on one side
    // (the strip's uphill edge is all of it when it is a cell wide), some fall on the other.
    std::size_t rises = 0, falls = 0;
    for (std::uint32_t k : members) {
      const Cell& cl = cells[k];
      bool up = false, down = false;
      for (int dy = -2; dy <= 2; ++dy) {
        for (int dx = -2; dx <= 2; ++dx) {
          auto it = cell_index.find(cell_key(cl.gx + dx, cl.gy + dy));
          if (it == cell_index.end() || comp[it->second] == id) continue;
          const Cell& nb = cells[it->second];
          up = up || nb.zlow > cl.zlow + config.max_step;
          down = down || nb.zlow < cl.zlow - config.max_step;
        }
      }
      rises += up ? 1 : 0;
      falls += down ? 1 : 0;
    }
    if (2 * rises >= members.size() && 4 * falls >= members.size()) {
      for (std::uint32_t k : members) {
        cells[k].ground_region = true;
        cells[k].ledge = true;
      }
      ++stats.ledges;
    }
  }
}

void MapBuilder::Impl::extend_ground() {
  // Three kinds of ground the region test misses. All are level cells (their points within a
  // step), judged against the regions as they stand, so one new cell does not pull in the next.
  // The first two have no terrain rising within two cells (a berm's or a wall's toe, an object's
  // foot); the third is the road's edge at such a toe, and must lie within the ground band.
  // - Far ground seen in scraps: a cell or a few with nothing higher or lower near them, too sparse
  //   to join a region (beyond its connection radius) or to measure a plane on. It is ground when
  //   it lies at the level of accepted ground within scrap_radius, the step allowed growing with
  //   the distance as a grade would; an object's top or a berm crest stands above it.
  // - The last row before a crest: the 3x3 plane through the face falling away below tilts it past
  //   the slope limit, yet it is level (within the ground band) with two or more ground cells
  //   next to it. A low object's top, under max_step tall, has only its flanks next to it.
  // - The last row before a toe (below).
  const auto reach = static_cast<int>(std::ceil(config.scrap_radius / config.cell));
  struct Join {
    std::uint32_t cell, ground;  // the cell, and the ground cell it joins
    enum Kind : std::uint8_t { kScrap, kCrest, kToe } kind;
  };
  std::vector<Join> joins;
  for (std::uint32_t k = 0; k < cells.size(); ++k) {
    const Cell& cl = cells[k];
    if (cl.ground_region || cl.zhigh - cl.zlow >= config.max_step) continue;  // every cell has points
    const auto [up, down] = rise_fall_near(cl);
    if (up) {
      // The road's last row at a toe: terrain rises within two cells, yet all the cell's points
      // lie within the ground band of two or more ground cells beside it. Seen in a point or two,
      // with the face beside it seen from higher up, its 3x3 plane tilts past the slope limit.
      // A berm's or a wall's lowest face cell reaches above the band.
      int level = 0;
      std::uint32_t g = ~0U;
      for (int dy = -1; dy <= 1; ++dy) {
        for (int dx = -1; dx <= 1; ++dx) {
          auto it = cell_index.find(cell_key(cl.gx + dx, cl.gy + dy));
          if (it == cell_index.end() || !cells[it->second].ground_region) continue;
          const Cell& nb = cells[it->second];
          if (cl.zhigh <= nb.zlow + config.ground_band && cl.zlow >= nb.zlow - config.ground_band) {
            ++level;
            g = it->second;
          }
        }
      }
      if (level >= 2) joins.push_back({k, g, Join::kToe});
      continue;
    }
    const int r = down ? 1 : reach;  // a fall nearby: only the crest row beside the ground
    std::uint32_t best = ~0U;
    double best_d = std::numeric_limits<double>::max();
    for (int dy = -r; dy <= r; ++dy) {
      for (int dx = -r; dx <= r; ++dx) {
        auto it = cell_index.find(cell_key(cl.gx + dx, cl.gy + dy));
        if (it == cell_index.end() || !cells[it->second].ground_region) continue;
        const double d = config.cell * std::hypot(dx, dy);
        if (d < best_d && d <= config.scrap_radius) {
          best_d = d;
          best = it->second;
        }
      }
    }
    if (best == ~0U) continue;
    if (down) {
      // The crest row lies within the ground band of the ground beside it, on two cells of it at
      // least (the floor side). A low object's top (a rock, a cone) stands on its own flanks.
      int level = 0;
      for (int dy = -1; dy <= 1; ++dy) {
        for (int dx = -1; dx <= 1; ++dx) {
          const Cell* nb = cell_at(cl.gx + dx, cl.gy + dy);
          level += nb != nullptr && nb->ground_region && std::abs(nb->zlow - cl.zlow) <= config.ground_band ? 1 : 0;
        }
      }
      if (level >= 2) joins.push_back({k, best, Join::kCrest});
      continue;
    }
    const double allowed = config.max_step + best_d * config.scrap_grade;
    if (std::abs(cells[best].zlow - cl.zlow) < allowed) joins.push_back({k, best, Join::kScrap});
  }
  for (const Join& j : joins) {
    Cell& cl = cells[j.cell];
    cl.ground_region = true;
    cl.floor_side = false;  // counted as joined (a floor-side cell whose region was not ground)
    cl.ledge = cells[j.ground].ledge;
    cl.region = cells[j.ground].region;
    std::uint64_t* const counts[] = {&stats.cells_scraps, &stats.cells_crest, &stats.cells_toe};
    ++*counts[j.kind];
  }
}

void MapBuilder::Impl::toe_layers() {
  // The cell at a wall's toe holds the road's edge and the face's foot both: its lowest points
  // lie level with the ground beside it, the rest climb the face. Non-ground as a whole, it read
  // the live scan's road edge there (truth ground) as non-ground: 15-72 % of the in-road missed
  // ground on narrow_curves and switchback_dust. It takes a ground layer: its points within half
  // the ground band of its lowest are ground (level: the 3x3 plane tilts with the face), the rest
  // non-ground, and layer() makes it mixed. Only at a face (steeper than a step plus kFaceGrade
  // per metre: a wall, a cut): a dumped berm's rounded foot reaches into the cell a few
  // centimetres over the road, and the live scan read it as ground (docs/map.md). Only at
  // terrain: the face must belong to structure that runs on (kToeStructureExtent); at an object
  // standing on the ground (a rock, a parked machine) the cell stays non-ground, so the live scan
  // does not judge the object's low part against the road.
  std::vector<int> comp(cells.size(), -1);
  std::vector<float> extent;  // per component of non-ground cells: its bounding box's longer side, m
  std::vector<std::uint32_t> stack, members;
  for (std::uint32_t start = 0; start < cells.size(); ++start) {
    if (cells[start].ground_region || comp[start] >= 0) continue;
    const int id = static_cast<int>(extent.size());
    grow(
        start, id, 1, [&](std::uint32_t k) -> int& { return comp[k]; },
        [](const Cell&, const Cell& nb, int, int) { return !nb.ground_region; }, stack, members);
    std::int64_t x0 = cells[start].gx, x1 = x0, y0 = cells[start].gy, y1 = y0;
    for (std::uint32_t k : members) {
      x0 = std::min(x0, cells[k].gx);
      x1 = std::max(x1, cells[k].gx);
      y0 = std::min(y0, cells[k].gy);
      y1 = std::max(y1, cells[k].gy);
    }
    extent.push_back(config.cell * static_cast<float>(std::max(x1 - x0, y1 - y0) + 1));
  }
  std::vector<std::uint32_t> toes;
  for (std::uint32_t k = 0; k < cells.size(); ++k) {
    const Cell& cl = cells[k];
    if (cl.ground_region || cl.pts.empty() || cl.zhigh - cl.zlow <= config.ground_band) continue;
    // A ground layer of a few points, not one stray return low in a face.
    std::size_t low = 0;
    for (std::uint32_t i : cl.pts) low += points[i].z <= cl.zlow + config.ground_band ? 1U : 0U;
    if (low < kToeMinPoints) continue;
    // Level with two ground cells beside it or more (as the toe rows of extend_ground()).
    int level = 0;
    for (int dy = -1; dy <= 1; ++dy) {
      for (int dx = -1; dx <= 1; ++dx) {
        const Cell* nb = cell_at(cl.gx + dx, cl.gy + dy);
        level += nb != nullptr && nb->ground_region && std::abs(nb->zlow - cl.zlow) <= config.ground_band ? 1 : 0;
      }
    }
    if (level < 2) continue;
    // Terrain rises within two cells, none falls (a crest), and what rises runs on.
    bool rises = false, falls = false;
    for (int dy = -2; dy <= 2; ++dy) {
      for (int dx = -2; dx <= 2; ++dx) {
        auto it = cell_index.find(cell_key(cl.gx + dx, cl.gy + dy));
        if (it == cell_index.end()) continue;
        const Cell& nb = cells[it->second];
        falls = falls || nb.zlow < cl.zlow - config.max_step;
        // A face: steeper than a step plus kFaceGrade per metre (a wall, a cut; a dumped berm's
        // rounded foot reaches into the cell, and the live scan would take it for ground).
        const double dist = config.cell * std::hypot(dx, dy);
        rises = rises || (nb.zlow > cl.zlow + config.max_step + dist * kFaceGrade && comp[it->second] >= 0 &&
                          extent[static_cast<std::size_t>(comp[it->second])] >= kToeStructureExtent);
      }
    }
    if (rises && !falls) toes.push_back(k);
  }
  for (std::uint32_t k : toes) {
    Cell& cl = cells[k];
    cl.ground_region = true;
    cl.floor_side = false;
    cl.ground_slope = false;  // level: its 3x3 plane took in the face
    cl.gxs = cl.gys = 0.0F;
    cl.toe_layer = true;
    ++stats.cells_toe_layer;
  }
}

void MapBuilder::Impl::label_points() {
  // The band widens by the surface's rise over a cell, a ground slope or not: narrowing it to
  // ground slopes turned joined rows mixed (docs/map.md, "Where it goes wrong").
  for (Cell& cl : cells) {
    // A toe's ground layer: half the band (the face's foot rises through the rest of it).
    const float band = cl.toe_layer ? 0.5F * config.ground_band : config.ground_band + config.cell * std::hypot(cl.gxs, cl.gys);
    for (std::uint32_t i : cl.pts) {
      points[i].label = (cl.ground_region && points[i].z <= cl.zlow + band) ? kGround : kNonGround;
    }
  }
}

void MapBuilder::Impl::cell_layers() {
  for (Cell& cl : cells) layer(cl, cl.zlow);
}

// The cell's ground plane, counts and class from its points' labels; zbase is the bottom of its
// ground band (its lowest point, or in fill_holes() the interpolated surface less the band).
void MapBuilder::Impl::layer(Cell& cl, float zbase) {
  const double c = config.cell;
  const double cx = (static_cast<double>(cl.gx) + 0.5) * c, cy = (static_cast<double>(cl.gy) + 0.5) * c;
  Eigen::Matrix3d a = Eigen::Matrix3d::Zero();
  Eigen::Vector3d b = Eigen::Vector3d::Zero();
  double zs = 0;
  int ng = 0, nn = 0, nn_above = 0;
  for (std::uint32_t i : cl.pts) {
    const Point& p = points[i];
    if (p.label == kGround) {
      const Eigen::Vector3d row(1.0, p.x - cx, p.y - cy);
      a += row * row.transpose();
      b += row * double{p.z};
      zs += p.z;
      ++ng;
    } else {
      ++nn;
      nn_above += p.z > zbase ? 1 : 0;  // below the ground band: not structure on the ground
    }
  }
  cl.ground_count = static_cast<std::uint16_t>(std::min(ng, 65535));
  cl.gz = std::numeric_limits<float>::quiet_NaN();
  if (ng > 0) {
    // One point (or a fit rejected below): its height, and the prior's gradient (level where the
    // surface slope is no ground slope, as for a fit).
    const bool prior = cl.ground_slope;
    Eigen::Vector3d plane(zs / ng, prior ? cl.gxs : 0.0F, prior ? cl.gys : 0.0F);
    if (ng >= 2) {
      // Least squares with a prior on the gradient (BuildConfig): a weight of (point sigma /
      // gradient sigma)² on each gradient term's deviation from it. The prior is the surface
      // slope where that is a ground slope (a crest row flat by its floor side: the floor side's).
      // A cell made ground although its 3x3 plane tilts past the limit (the road's last row at a
      // toe or the row before a crest joined by extend_ground(), a ledge, a scrap) is level by
      // those rules: prior level.
      const double w = std::pow(double{config.plane_point_sigma} / double{config.plane_gradient_sigma}, 2);
      a(1, 1) += w;
      a(2, 2) += w;
      if (cl.ground_slope) {
        b(1) += w * double{cl.gxs};
        b(2) += w * double{cl.gys};
      }
      const Eigen::Vector3d fit = a.ldlt().solve(b);
      if (fit.allFinite() && std::hypot(fit[1], fit[2]) < 1.0) plane = fit;
    }
    double ss = 0;
    for (std::uint32_t i : cl.pts) {
      const Point& p = points[i];
      if (p.label != kGround) continue;
      const double d = p.z - (plane[0] + plane[1] * (p.x - cx) + plane[2] * (p.y - cy));
      ss += d * d;
    }
    cl.gz = static_cast<float>(plane[0]);
    cl.ggx = static_cast<float>(plane[1]);
    cl.ggy = static_cast<float>(plane[2]);
    cl.gvar = static_cast<float>(std::max(ss / ng, 1e-4));
  }
  if (nn >= 3) {
    std::vector<float> hz;
    hz.reserve(static_cast<std::size_t>(nn));
    for (std::uint32_t i : cl.pts) {
      if (points[i].label != kGround) hz.push_back(points[i].z);
    }
    auto q = hz.begin() + static_cast<std::ptrdiff_t>(hz.size() * 3 / 4);
    std::nth_element(hz.begin(), q, hz.end());
    cl.zstruct = *q;
  }
  // A few stray non-ground points (dust, a bird, multipath) do not make a road cell mixed; nor do
  // points below the ground band (a hole's wall): mixed is ground with structure above it.
  bool structure = nn_above >= 3 && 5 * nn_above >= ng + nn_above;
  // Nor does the upper tail of the ground layer itself: far out, attitude and angular errors
  // thicken the layer past the band, and its top is labelled non-ground. Non-ground points are
  // structure on the ground (a berm toe, an object, an overhang) when they stand a road edge's
  // rise above the ground, or when the structure goes on beside the cell (a neighbour that is
  // not ground); a tail that does neither lies on ground all around.
  if (structure && ng > 0 && !(cl.zstruct > cl.gz + config.boundary_rise)) {
    bool beside = false;
    for (int dy = -1; dy <= 1 && !beside; ++dy) {
      for (int dx = -1; dx <= 1; ++dx) {
        const Cell* nb = cell_at(cl.gx + dx, cl.gy + dy);
        if (nb != nullptr && nb != &cl && !nb->ground_region) {
          beside = true;
          break;
        }
      }
    }
    structure = beside;
  }
  cl.cls = static_cast<std::uint8_t>(ng > 0 && structure ? core::CellClass::kMixed
                                     : ng > 0            ? core::CellClass::kGround
                                                         : core::CellClass::kNonGround);
}

void MapBuilder::Impl::boundaries() {
  // Road edges bound drivable ground; a ledge's edges (a strip up on a bench face) are none: as
  // boundary points they would cut into the ROI's fill and give registration's stage 2 cells
  // the road never sees closely.
  for (Cell& cl : cells) {
    if (std::isnan(cl.gz) || cl.ledge || cl.toe_layer) continue;
    bool edge = false, drop = false;
    for (int dy = -1; dy <= 1; ++dy) {
      for (int dx = -1; dx <= 1; ++dx) {
        if (dx == 0 && dy == 0) continue;
        const Cell* nb = cell_at(cl.gx + dx, cl.gy + dy);
        if (nb == nullptr) continue;
        if (nb->cls == static_cast<std::uint8_t>(core::CellClass::kGround)) continue;
        if (!std::isnan(nb->zstruct) && nb->zstruct > cl.gz + config.boundary_rise) edge = true;
        if (std::isnan(nb->gz) && nb->zlow < cl.gz - 1.0F) drop = true;
      }
    }
    if (edge || drop) {
      cl.flags |= core::kCellBoundary;
      if (drop) cl.flags |= core::kCellDrop;
    }
  }
  // Gaps: where the cell next to the toe saw too few structure points (or none rise enough) the
  // line above breaks for metres, and the ROI's flood fill leaks through. A ground cell whose
  // neighbour two cells out rises, with no boundary cell next to it, closes such a gap (one row
  // only: next to an existing boundary cell it would thicken the line).
  std::vector<Cell*> extra;
  for (Cell& cl : cells) {
    if (std::isnan(cl.gz) || cl.ledge || cl.toe_layer || (cl.flags & core::kCellBoundary) != 0) continue;
    bool next_to_boundary = false, rise_beyond = false;
    for (int dy = -2; dy <= 2 && !next_to_boundary; ++dy) {
      for (int dx = -2; dx <= 2; ++dx) {
        const Cell* nb = cell_at(cl.gx + dx, cl.gy + dy);
        if (nb == nullptr) continue;
        if (std::max(std::abs(dx), std::abs(dy)) == 1) {
          if ((nb->flags & core::kCellBoundary) != 0) {
            next_to_boundary = true;
            break;
          }
        } else if (std::max(std::abs(dx), std::abs(dy)) == 2 &&
                   nb->cls != static_cast<std::uint8_t>(core::CellClass::kGround) &&
                   !std::isnan(nb->zstruct) && nb->zstruct > cl.gz + config.boundary_rise) {
          rise_beyond = true;
        }
      }
    }
    if (rise_beyond && !next_to_boundary) extra.push_back(&cl);
  }
  for (Cell* cl : extra) cl->flags |= core::kCellBoundary;
}

void MapBuilder::Impl::fill_holes() {
  // Cells without ground (nothing returned: puddles; or an object stands there: rocks, parked
  // machines) that ground surrounds get an interpolated ground plane, so live points there are
  // judged against the ground and not against the object.
  const auto r = static_cast<int>(std::ceil(config.fill_radius / config.cell));
  std::unordered_set<std::int64_t> candidates;
  for (const Cell& cl : cells) {
    if (std::isnan(cl.gz)) continue;
    for (int dy = -1; dy <= 1; ++dy) {
      for (int dx = -1; dx <= 1; ++dx) {
        const Cell* nb = cell_at(cl.gx + dx, cl.gy + dy);
        if (nb == nullptr || std::isnan(nb->gz)) candidates.insert(cell_key(cl.gx + dx, cl.gy + dy));
      }
    }
  }
  // Grow inwards into holes up to the fill radius.
  std::vector<std::int64_t> frontier(candidates.begin(), candidates.end());
  for (int step = 1; step < r && !frontier.empty(); ++step) {
    std::vector<std::int64_t> next;
    for (std::int64_t key : frontier) {
      const auto gx = static_cast<std::int64_t>(static_cast<std::int32_t>(static_cast<std::uint64_t>(key) >> 32));
      const auto gy = static_cast<std::int64_t>(static_cast<std::int32_t>(key & 0xFFFFFFFF));
      for (int dy = -1; dy <= 1; ++dy) {
        for (int dx = -1; dx <= 1; ++dx) {
          const std::int64_t k = cell_key(gx + dx, gy + dy);
          const Cell* nb = cell_at(gx + dx, gy + dy);
          if ((nb == nullptr || std::isnan(nb->gz)) && candidates.insert(k).second) next.push_back(k);
        }
      }
    }
    frontier.swap(next);
  }
  constexpr auto kGroundClass = static_cast<std::uint8_t>(core::CellClass::kGround);
  // Eight directions; kDirs[i] and kDirs[i + 4] are opposite.
  static constexpr int kDirs[8][2] = {{1, 0}, {1, 1}, {0, 1}, {-1, 1}, {-1, 0}, {-1, -1}, {0, -1}, {1, -1}};
  struct Fill {
    std::int64_t gx, gy;
    float z, gxs, gys;
  };
  std::vector<Fill> fills;
  std::vector<std::int64_t> sorted(candidates.begin(), candidates.end());
  std::sort(sorted.begin(), sorted.end());
  for (std::int64_t key : sorted) {
    const auto gx = static_cast<std::int64_t>(static_cast<std::int32_t>(static_cast<std::uint64_t>(key) >> 32));
    const auto gy = static_cast<std::int64_t>(static_cast<std::int32_t>(key & 0xFFFFFFFF));
    int dirs_hit = 0;
    double wsum = 0, zsum = 0, gxsum = 0, gysum = 0;
    // A cell that returned nothing is a gap in the ground (a puddle) only when ground encloses
    // it directly: where structure without ground (a berm, a wall) lies between it and the ground
    // in some direction, it is that structure's shadow (a berm's far side), not a hole.
    const Cell* here = cell_at(gx, gy);
    const bool empty = here == nullptr || here->pts.empty();
    for (const auto& d : kDirs) {
      for (int k = 1; k <= r; ++k) {
        const Cell* nb = cell_at(gx + d[0] * k, gy + d[1] * k);
        if (empty && nb != nullptr && !nb->pts.empty() && std::isnan(nb->gz)) break;
        if (nb == nullptr || std::isnan(nb->gz) || nb->cls != static_cast<std::uint8_t>(core::CellClass::kGround)) continue;
        const double dxm = -d[0] * k * double{config.cell}, dym = -d[1] * k * double{config.cell};
        const double w = 1.0 / (k * k);
        zsum += w * (nb->gz + nb->ggx * dxm + nb->ggy * dym);
        gxsum += w * nb->ggx;
        gysum += w * nb->ggy;
        wsum += w;
        ++dirs_hit;
        break;
      }
    }
    if (dirs_hit < 6) continue;
    // Structure that runs on both ways along a line, with no ground within twice the radius
    // either way (a berm or a wall along the road, a long row of barriers), is no object standing
    // on the ground: six directions across and diagonally find ground beside a berm as they do
    // around a rock, and its cells would take the surface of the road and of the floor behind it
    // (mixed), against which the live scan reads the berm's low points as ground. A parked
    // machine ends within that reach (at the 4 m default 8 m along the axes, 11.3 m diagonally,
    // when both its ends were seen). The four lines are the grid's: a berm more than about 14°
    // off all of them meets ground within the reach and is filled as before, and so are the 8 m
    // either side of a gap in a berm. Not for cells that returned nothing: the shadow rule above
    // decides those.
    // A ground cell, as the search above takes it, 1..reach cells out along d.
    auto ground_within = [&](const int (&d)[2], int reach) {
      for (int k = 1; k <= reach; ++k) {
        const Cell* nb = cell_at(gx + d[0] * k, gy + d[1] * k);
        if (nb != nullptr && !std::isnan(nb->gz) && nb->cls == kGroundClass) return true;
      }
      return false;
    };
    bool runs_on = false;
    for (int i = 0; i < 4 && !runs_on && !empty; ++i) {
      runs_on = !ground_within(kDirs[i], 2 * r) && !ground_within(kDirs[i + 4], 2 * r);
    }
    if (runs_on) continue;
    const auto z = static_cast<float>(zsum / wsum);
    if (here != nullptr && here->zlow < z - 0.3F) continue;  // a hole below the ground: leave it
    fills.push_back({gx, gy, z, static_cast<float>(gxsum / wsum), static_cast<float>(gysum / wsum)});
  }
  for (const Fill& fl : fills) {
    // An enclosed cell whose own top lies at the ground's level (a patch the flatness tests
    // missed: a few points, a slope measured across a face beside it) is ground itself; points
    // standing above that level (a rock, a parked machine) keep it a hole to interpolate.
    if (Cell* own = cell_at(fl.gx, fl.gy); own != nullptr && !own->pts.empty()) {
      const float band = config.ground_band + config.cell * std::hypot(fl.gxs, fl.gys);
      if (own->zhigh <= fl.z + band && own->zhigh >= fl.z - band) {  // its top is ground: ng > 0
        own->ground_region = true;
        own->floor_side = false;  // counted as refilled
        own->gxs = fl.gxs;
        own->gys = fl.gys;
        own->ground_slope = true;
        for (std::uint32_t i : own->pts) points[i].label = points[i].z >= fl.z - band ? kGround : kNonGround;
        layer(*own, fl.z - band);
        ++stats.cells_refilled;
        continue;
      }
    }
    auto [it, added] = cell_index.try_emplace(cell_key(fl.gx, fl.gy), static_cast<std::uint32_t>(cells.size()));
    if (added) {
      cells.emplace_back();
      cells.back().gx = fl.gx;
      cells.back().gy = fl.gy;
      cells.back().zlow = fl.z;
    }
    Cell& cl = cells[it->second];
    cl.gz = fl.z;
    cl.ggx = fl.gxs;
    cl.ggy = fl.gys;
    cl.gvar = 0.0025F;
    cl.flags |= core::kCellInterpolated;
    cl.cls = static_cast<std::uint8_t>(cl.pts.empty() ? core::CellClass::kGround : core::CellClass::kMixed);
    ++stats.cells_interpolated;
  }
}

void MapBuilder::Impl::undecided() {
  // A cell the survey saw in fewer points than a plane needs, all of them level, that no rule
  // made ground, and with no lower terrain within two cells: the rules turned it down for want of
  // evidence (a scrap of the road far ahead at the survey's end, a few cells wide beside the berm,
  // too small for a region and too far from accepted ground), not for structure seen in it. Its
  // class is left unknown, so the live scan judges its points from the nearest mapped ground, as
  // off the map; called non-ground, every live road point there was. A face seen in a point or
  // two has lower terrain beside it (the face below), a crest too: those stay non-ground. (A
  // non-ground cell has no ground plane, so boundaries() never made it a road edge.)
  for (Cell& cl : cells) {
    if (cl.cls != static_cast<std::uint8_t>(core::CellClass::kNonGround) || cl.ground_region) continue;
    if (cl.pts.size() >= config.min_decided_points || cl.zhigh - cl.zlow >= config.max_step) continue;
    if (rise_fall_near(cl).second) continue;
    cl.cls = static_cast<std::uint8_t>(core::CellClass::kUnknown);
    ++stats.cells_undecided;
  }
}

void MapBuilder::Impl::make_tiles() {
  const std::int64_t n = config.tile_cells;
  std::map<std::pair<std::int64_t, std::int64_t>, std::size_t> index;
  auto floor_tile = [n](std::int64_t g) { return g >= 0 ? g / n : -((-g - 1) / n) - 1; };
  for (const Cell& cl : cells) {
    const auto key = std::make_pair(floor_tile(cl.gx), floor_tile(cl.gy));
    if (index.count(key) == 0) {
      index[key] = tiles.size();
      tiles.emplace_back();
      tiles.back().reset({static_cast<std::int32_t>(key.first), static_cast<std::int32_t>(key.second)},
                         config.tile_cells, config.cell);
    }
  }
  const double c = config.cell;
  for (const Cell& cl : cells) {
    const std::int64_t tx = floor_tile(cl.gx), ty = floor_tile(cl.gy);
    core::MapTile& t = tiles[index[{tx, ty}]];
    const auto i = static_cast<std::size_t>((cl.gy - ty * n) * n + (cl.gx - tx * n));
    t.ground_z[i] = cl.gz;
    t.ground_gx[i] = cl.ggx;
    t.ground_gy[i] = cl.ggy;
    t.ground_var[i] = cl.gvar;
    t.ground_count[i] = cl.ground_count;
    t.count[i] = static_cast<std::uint16_t>(std::min<std::size_t>(cl.pts.size(), 65535));
    t.cell_class[i] = cl.cls;
    t.flags[i] = cl.flags;
    if (cl.cls == static_cast<std::uint8_t>(core::CellClass::kGround)) ++stats.cells_ground;
    if (cl.cls == static_cast<std::uint8_t>(core::CellClass::kNonGround)) ++stats.cells_nonground;
    if (cl.cls == static_cast<std::uint8_t>(core::CellClass::kMixed)) ++stats.cells_mixed;
    if (cl.floor_side && cl.ground_region) ++stats.cells_floor_side;
    if (!cl.pts.empty()) {
      float zmin = std::numeric_limits<float>::max(), zmax = -zmin;
      Eigen::Vector3d mu = Eigen::Vector3d::Zero();
      for (std::uint32_t k : cl.pts) {
        zmin = std::min(zmin, points[k].z);
        zmax = std::max(zmax, points[k].z);
        mu += Eigen::Vector3d(points[k].x, points[k].y, points[k].z);
      }
      t.z_min[i] = zmin;
      t.z_max[i] = zmax;
      if (cl.pts.size() >= 4) {
        mu /= static_cast<double>(cl.pts.size());
        Eigen::Matrix3d cov = Eigen::Matrix3d::Zero();
        for (std::uint32_t k : cl.pts) {
          const Eigen::Vector3d d = Eigen::Vector3d(points[k].x, points[k].y, points[k].z) - mu;
          cov += d * d.transpose();
        }
        cov /= static_cast<double>(cl.pts.size());
        for (int k = 0; k < 3; ++k) t.mean[3 * i + static_cast<std::size_t>(k)] = static_cast<float>(mu[k]);
        const float c6[6] = {static_cast<float>(cov(0, 0)), static_cast<float>(cov(0, 1)),
                             static_cast<float>(cov(0, 2)), static_cast<float>(cov(1, 1)),
                             static_cast<float>(cov(1, 2)), static_cast<float>(cov(2, 2))};
        std::copy(c6, c6 + 6, t.cov.begin() + static_cast<std::ptrdiff_t>(6 * i));
      }
    }
    if ((cl.flags & core::kCellBoundary) != 0) {
      ++stats.cells_boundary;
      // The boundary point sits on the edge toward the rising (or falling) neighbours.
      double ex = 0, ey = 0;
      int k = 0;
      for (int dy = -1; dy <= 1; ++dy) {
        for (int dx = -1; dx <= 1; ++dx) {
          if (dx == 0 && dy == 0) continue;
          const Cell* nb = cell_at(cl.gx + dx, cl.gy + dy);
          if (nb == nullptr || nb->cls == static_cast<std::uint8_t>(core::CellClass::kGround)) continue;
          const bool rises = !std::isnan(nb->zstruct) && nb->zstruct > cl.gz + config.boundary_rise;
          if (!rises && !(std::isnan(nb->gz) && nb->zlow < cl.gz - 1.0F)) continue;
          ex += dx;
          ey += dy;
          ++k;
        }
      }
      if (k == 0) {  // a gap-filling cell: toward the structure two cells out
        for (int dy = -2; dy <= 2; ++dy) {
          for (int dx = -2; dx <= 2; ++dx) {
            if (std::max(std::abs(dx), std::abs(dy)) != 2) continue;
            const Cell* nb = cell_at(cl.gx + dx, cl.gy + dy);
            if (nb == nullptr || nb->cls == static_cast<std::uint8_t>(core::CellClass::kGround)) continue;
            if (std::isnan(nb->zstruct) || !(nb->zstruct > cl.gz + config.boundary_rise)) continue;
            ex += dx;
            ey += dy;
            ++k;
          }
        }
      }
      double bx = (static_cast<double>(cl.gx) + 0.5) * c, by = (static_cast<double>(cl.gy) + 0.5) * c;
      if (k > 0) {
        const double norm = std::hypot(ex, ey);
        if (norm > 1e-9) {
          bx += 0.5 * c * ex / norm;
          by += 0.5 * c * ey / norm;
        }
      }
      t.boundary.push_back({static_cast<float>(bx), static_cast<float>(by), cl.gz});
      ++stats.boundary_points;
    }
  }
  stats.tiles = tiles.size();
  // Labelled points for the PCD views.
  out_points.reserve(points.size());
  for (const Point& p : points) {
    const Cell* cl = cell_at(floor_div(p.x, c), floor_div(p.y, c));
    out_points.push_back({p.x, p.y, p.z, p.label,
                          static_cast<std::uint8_t>(cl != nullptr && (cl->flags & core::kCellBoundary) ? 1 : 0)});
  }
}

void MapBuilder::finish() {
  Impl& s = *impl_;
  if (s.finished) return;
  s.finished = true;
  s.filter_voxels();
  s.make_cells();
  s.slopes();
  s.regions();
  s.ledges();
  s.extend_ground();
  s.toe_layers();
  s.label_points();
  s.cell_layers();
  s.boundaries();
  s.fill_holes();
  s.undecided();
  s.make_tiles();
  s.score_truth();
}

void MapBuilder::Impl::score_truth() {
  // A voxel (map point) or cell is scored where one truth class holds the majority of the survey
  // points in it; ignore-band points (class 3) count for neither side, and a cell holding any is
  // not scored (the toe band, which `map score` leaves out too).
  for (const Point& p : points) {
    if (p.truth_ground == p.truth_nonground) continue;
    ++truth.points_scored;
    if ((p.label == kGround) == (p.truth_ground > p.truth_nonground)) ++truth.points_right;
  }
  for (const Cell& cl : cells) {
    std::uint64_t g = 0, ng = 0, ig = 0;
    for (std::uint32_t k : cl.pts) {
      g += points[k].truth_ground;
      ng += points[k].truth_nonground;
      ig += points[k].truth_ignore;
    }
    if (ig > 0) {
      ++truth.cells_ignored;
      continue;
    }
    if (g == ng) continue;
    if (cl.cls == static_cast<std::uint8_t>(core::CellClass::kUnknown)) {
      ++truth.cells_undecided;
      continue;
    }
    ++truth.cells_scored;
    const bool map_ground = cl.cls == static_cast<std::uint8_t>(core::CellClass::kGround);
    if (map_ground == (g > ng)) {
      ++truth.cells_right;
    } else {
      ++(map_ground ? truth.nonground_as_ground : truth.ground_as_nonground);
    }
  }
}

}  // namespace pitseg::tools::map
