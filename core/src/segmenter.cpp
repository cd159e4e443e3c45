#include "pitseg/core/segmenter.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstring>
#include <limits>
#include <numbers>

#include "pitseg/core/deskew.hpp"
#include "pitseg/core/labels.hpp"
#include "pitseg/core/off_map_search.hpp"

namespace pitseg::core {

const char* to_string(FallbackReason r) noexcept {
  switch (r) {
    case FallbackReason::kNone: return "none";
    case FallbackReason::kNoNav: return "no-nav";
    case FallbackReason::kNavGap: return "nav-gap";
    case FallbackReason::kNavQuality: return "nav-quality";
    case FallbackReason::kNoMap: return "no-map";
    case FallbackReason::kLowCoverage: return "low-coverage";
    case FallbackReason::kRegistrationFailed: return "registration-failed";
  }
  return "?";
}

namespace {
constexpr double kDeg = std::numbers::pi / 180.0;
constexpr std::size_t kMaxBoundary = 40'000;
// Cells holding low non-ground points, listed per frame for the feet's face test (at most 749 in
// a frame on six simulated drives of four scenarios). A frame with more has no face test: every
// obstacle point counts, as with BackgroundConfig::foot_face false.
constexpr std::size_t kMaxFootCells = 16'384;
// continue_ground()'s azimuth sectors at most (its sectors are 0.05° wide or wider).
constexpr std::size_t kMaxSectors = 7'201;
// continue_ground()'s lateral pass reads at most this many walk entries on either side of a
// point's range in each sector beside it.
constexpr std::ptrdiff_t kLateralScan = 8;
// A sensor-frame coordinate this large (or NaN/Inf) is garbage, not a lidar return (the M1
// reaches 200 m): such points are invalid, which keeps every later cell index in range.
constexpr float kMaxPointCoordinate = 10'000.0F;
// A warm start of registration is tried when the last good correction turns or shifts this
// much: smaller ones lie well inside a run from the nav's reach (about 2.5 degrees, 1 m).
constexpr double kWarmMinYawDeg = 0.5;
constexpr double kWarmMinShift = 0.25;  // m, horizontal
constexpr std::int64_t kFramePeriodUs = 100'000;  // the M1's 10 Hz: the warm run's step prior per frame
}  // namespace

FallbackConfig fallback_config(const SegmenterConfig& c, const Rig& r) {
  FallbackConfig f = c.fallback;
  if (f.sensor_height <= 0.0F) f.sensor_height = static_cast<float>(r.vehicle_from_lidar.translation().z());
  return f;
}

namespace {
/// Frame-local per-cell lists keyed by the cell (RuntimeCell has room for one list head, the
/// ground points'): an open-addressing table of fixed capacity, allocated once. A cell that
/// finds the table full has no list (head() returns nullptr).
class CellLists {
 public:
  explicit CellLists(std::size_t max_cells) {
    std::size_t n = 1;
    while (n < 2 * max_cells) n <<= 1;
    keys_.assign(n, nullptr);
    heads_.assign(n, 0);
    used_.reserve(max_cells);
    max_cells_ = max_cells;
    mask_ = n - 1;
  }
  void clear() noexcept {
    for (std::size_t slot : used_) keys_[slot] = nullptr;
    used_.clear();
  }
  /// The cell's head (1 + a point index, 0: empty), created empty; nullptr when full.
  std::uint32_t* head(const RuntimeCell* c) noexcept {
    std::size_t slot = hash(c);
    while (keys_[slot] != nullptr && keys_[slot] != c) slot = (slot + 1) & mask_;
    if (keys_[slot] == nullptr) {
      if (used_.size() == max_cells_) return nullptr;
      keys_[slot] = c;
      heads_[slot] = 0;
      used_.push_back(slot);
    }
    return &heads_[slot];
  }
  /// The cell's head, 0 when it has no list.
  [[nodiscard]] std::uint32_t find(const RuntimeCell* c) const noexcept {
    std::size_t slot = hash(c);
    while (keys_[slot] != nullptr) {
      if (keys_[slot] == c) return heads_[slot];
      slot = (slot + 1) & mask_;
    }
    return 0;
  }

 private:
  [[nodiscard]] std::size_t hash(const RuntimeCell* c) const noexcept {
    const auto v = reinterpret_cast<std::uintptr_t>(c) / sizeof(RuntimeCell);
    return static_cast<std::size_t>(v * 0x9E3779B97F4A7C15ULL >> 20) & mask_;
  }
  std::vector<const RuntimeCell*> keys_;
  std::vector<std::uint32_t> heads_;
  std::vector<std::size_t> used_;
  std::size_t max_cells_ = 0, mask_ = 0;
};

/// An obstacle point in the cell this frame; strong: well above the threshold.
inline void mark_obstacle(RuntimeCell& c, std::uint32_t frame, bool strong) noexcept {
  if (c.obstacle_stamp != frame) {
    c.obstacle_stamp = frame;
    c.obstacle_strong = 0;
  }
  if (strong) c.obstacle_strong = 1;
}
}  // namespace

struct Segmenter::Impl {
  Impl(const SegmenterConfig& c, const Rig& r, PriorMap* m, ClockFn clk)
      : rig(r), map(m), clock(clk), roi(c.roi), registration(c.registration),
        fallback(fallback_config(c, r)) {
    mx.resize(kMaxPointsPerFrame);
    my.resize(kMaxPointsPerFrame);
    mz.resize(kMaxPointsPerFrame);
    lx.resize(kMaxPointsPerFrame);
    ly.resize(kMaxPointsPerFrame);
    lz.resize(kMaxPointsPerFrame);
    fb_labels.resize(kMaxPointsPerFrame);
    low_idx.reserve(kMaxPointsPerFrame);
    pending_updates.reserve(kMaxPointsPerFrame);
    uncovered_idx.reserve(kMaxPointsPerFrame);
    far_idx.reserve(kMaxPointsPerFrame);
    rest_idx.reserve(kMaxPointsPerFrame);
    far_r.reserve(kMaxPointsPerFrame);
    valid_idx.reserve(kMaxPointsPerFrame);
    ground_cand.reserve(kMaxPointsPerFrame);
    ground_next.resize(kMaxPointsPerFrame);
    listed_cells.reserve(kMaxPointsPerFrame);
    foot_idx.reserve(kMaxPointsPerFrame);
    foot_next.resize(kMaxPointsPerFrame);
    walk.reserve(kMaxPointsPerFrame);
    walk_open.resize(kMaxPointsPerFrame);
    sector_open.resize(kMaxSectors);
    sector_near.resize(kMaxSectors);
    sector_begin.resize(kMaxSectors);
    sector_end.resize(kMaxSectors);
    lateral.reserve(kMaxPointsPerFrame);
    boundary.resize(kMaxBoundary);
  }
  std::int64_t now() const noexcept { return clock != nullptr ? clock() : 0; }

  Rig rig;
  PriorMap* map;
  ClockFn clock;
  RoiExtractor roi;
  Registration registration;
  FallbackSegmenter fallback;
  std::vector<float> mx, my, mz;
  std::vector<float> lx, ly, lz;           // level frame at the sensor, for the fallback
  std::vector<std::uint8_t> fb_labels;
  std::vector<std::uint32_t> uncovered_idx;
  std::vector<std::uint32_t> far_idx;  // off-map points beyond the partial fallback's reach
  std::vector<std::uint32_t> rest_idx;  // off-map points extrapolation left unclassified
  std::vector<float> far_r;            // scratch: horizontal ranges of the off-map points
  std::vector<std::uint32_t> low_idx;  // ground points above obstacle_k·σ: candidates for completion
  // Obstacle feet: per cell, a list of its ground points (head in RuntimeCell::ground_head, the
  // links here); the cells whose head was set, to clear them; the low non-ground points to test.
  std::vector<std::uint32_t> ground_next;
  std::vector<RuntimeCell*> listed_cells;
  std::vector<std::uint32_t> foot_idx;
  // The low non-ground points per cell (the links here), to find a face's next point up.
  CellLists foot_lists{kMaxFootCells};
  std::vector<std::uint32_t> foot_next;
  bool foot_lists_full = false;  // this frame: a cell found no room (then every face goes on)
  struct PendingUpdate {
    MapTile* tile;
    std::uint32_t index;
    float d;     // the point's height above the cell's ground
    float x, y;  // the point, map frame
  };
  struct WalkPoint {
    std::uint64_t key;  // azimuth sector, then the range's bits
    std::uint32_t i;
    float r;  // horizontal range from the sensor, m
  };
  std::vector<WalkPoint> walk;  // continue_ground()'s points in sector and range order
  std::vector<std::uint8_t> walk_open;  // per point: off the map, unclassified, to be walked
  std::vector<float> sector_open;       // per sector: the nearest open point's range (inf: none)
  std::vector<float> sector_near;       // per sector: the nearest open range within the lateral reach
  std::vector<std::uint32_t> sector_begin, sector_end;  // per sector: its run in walk (empty: equal)
  struct LateralCall {
    std::uint32_t i;
    float d, tol;  // height above the neighbours' ground, and the tolerance it is judged with
  };
  std::vector<LateralCall> lateral;  // continue_ground()'s calls from the neighbouring sectors
  std::vector<PendingUpdate> pending_updates;  // online map updates, applied after the frame's obstacles are known

  /// Levels the frame's points for the map-free segmenter: the nav's roll and pitch taken out
  /// when known (else the vehicle frame is taken as level), origin at the sensor.
  void level_points(const FrameView& f, std::size_t n, const PoseQuery* q) {
    Eigen::Matrix3d level = Eigen::Matrix3d::Identity();
    if (q != nullptr && q->ok()) {
      const Eigen::Matrix3d r = q->pose.linear();
      const double yaw = std::atan2(r(1, 0), r(0, 0));
      level = Eigen::AngleAxisd(-yaw, Eigen::Vector3d::UnitZ()).toRotationMatrix() * r;
    }
    const Eigen::Matrix3d rl = level * rig.vehicle_from_lidar.linear();
    const Eigen::Matrix3f r = rl.cast<float>();
    for (std::size_t i = 0; i < n; ++i) {
      const Eigen::Vector3f v = r * Eigen::Vector3f(f.x[i], f.y[i], f.z[i]);
      lx[i] = v.x();
      ly[i] = v.y();
      lz[i] = v.z();
    }
  }
  /// The map-free segmenter on the levelled points (level_points first), out to range_limit.
  FallbackReport segment_levelled(const FrameView& f, std::size_t n,
                                  float range_limit = std::numeric_limits<float>::infinity()) {
    return fallback.segment(std::span<const float>(lx.data(), n), std::span<const float>(ly.data(), n),
                            std::span<const float>(lz.data(), n), f.valid.first(n),
                            std::span<std::uint8_t>(fb_labels.data(), n), range_limit);
  }
  /// Runs the map-free segmenter on the frame: points levelled with the nav's roll and pitch
  /// when known (else the vehicle frame is taken as level), origin at the sensor.
  FallbackReport run_fallback(const FrameView& f, std::size_t n, const PoseQuery* q) {
    level_points(f, n, q);
    return segment_levelled(f, n);
  }
  std::vector<std::uint32_t> valid_idx, ground_cand;
  std::vector<BoundaryPoint> boundary;
  std::uint32_t frame_counter = 0;
  bool roi_valid = false;
  // The last registered frame's correction (dropped when the nav fails a frame): its result,
  // its rotation in that frame's vehicle axes, its shift at that vehicle, its reference time (µs).
  bool have_corr = false;
  RegistrationResult last_reg;
  Eigen::Matrix3d corr_rotation_body = Eigen::Matrix3d::Identity();
  Eigen::Vector3d corr_shift = Eigen::Vector3d::Zero();
  std::int64_t corr_stamp = 0;
  // The stored correction rebuilt about a new vehicle pose: the nav's attitude error turns with
  // the vehicle, its position error stays put (map <- map).
  [[nodiscard]] Eigen::Isometry3d carried_correction(const Eigen::Isometry3d& pose) const noexcept {
    const Eigen::Matrix3d rv = pose.linear();
    const Eigen::Matrix3d r = rv * corr_rotation_body * rv.transpose();
    const Eigen::Vector3d p = pose.translation();
    Eigen::Isometry3d c = Eigen::Isometry3d::Identity();
    c.linear() = r;
    c.translation() = p - r * p + corr_shift;
    return c;
  }
  bool have_pivot = false;  // a frame had a pose: prefetch_map() centres on it
  double pivot_x = 0, pivot_y = 0;
};

Segmenter::Segmenter(const SegmenterConfig& config, const Rig& rig, PriorMap* map, ClockFn clock)
    : config_(config), impl_(std::make_unique<Impl>(config, rig, map, clock)) {}

Segmenter::~Segmenter() = default;

MapUpdate Segmenter::prefetch_map() {
  if (impl_->map == nullptr || !impl_->have_pivot) return {};
  return impl_->map->update(impl_->pivot_x, impl_->pivot_y, config_.map_prefetch_tiles);
}

MapUpdate Segmenter::prefetch_map_at(double x, double y) {
  if (impl_->map == nullptr) return {};
  return impl_->map->load_all_near(x, y);
}

MapUpdate Segmenter::prefetch_map_at(double x, double y, std::size_t budget) {
  if (impl_->map == nullptr) return {};
  return impl_->map->update(x, y, budget);
}

std::span<const Eigen::Vector2f> Segmenter::roi_polygon() const noexcept {
  if (!impl_->roi_valid) return {};
  return impl_->roi.polygon();
}

FrameReport Segmenter::segment(const FrameView& f, const PoseBuffer& poses,
                               std::span<std::uint8_t> labels) {
  Impl& s = *impl_;
  FrameReport rep;
  const std::int64_t t_start = s.now();
  const std::size_t n = std::min({f.size(), labels.size(), kMaxPointsPerFrame});
  if (f.meta != nullptr) {
    rep.sequence = f.meta->sequence;
    rep.stamp_utc_us = f.meta->stamp_utc_us;
  }
  ++s.frame_counter;
  s.roi_valid = false;
  s.valid_idx.clear();
  s.uncovered_idx.clear();
  s.low_idx.clear();
  s.listed_cells.clear();
  s.foot_idx.clear();
  s.foot_lists.clear();
  s.foot_lists_full = false;
  s.pending_updates.clear();
  // Branch-free: write every index, advance only past the valid ones (NaN fails the compares).
  std::fill(labels.begin(), labels.end(), std::uint8_t{0});
  s.valid_idx.resize(n);
  std::size_t nvalid = 0;
  for (std::size_t i = 0; i < n; ++i) {
    s.valid_idx[nvalid] = static_cast<std::uint32_t>(i);
    // Bitwise on 0/1 integers so no branch is taken per compare.
    const unsigned ok = static_cast<unsigned>(f.valid[i] != 0) &
                        static_cast<unsigned>(std::abs(f.x[i]) < kMaxPointCoordinate) &
                        static_cast<unsigned>(std::abs(f.y[i]) < kMaxPointCoordinate) &
                        static_cast<unsigned>(std::abs(f.z[i]) < kMaxPointCoordinate);
    nvalid += ok;
  }
  s.valid_idx.resize(nvalid);
  rep.valid = static_cast<std::uint32_t>(s.valid_idx.size());

  // The whole frame to the map-free segmenter (or unclassified when it is disabled).
  auto finish_fallback = [&](FallbackReason why, const PoseQuery* q) {
    rep.fallback = why;
    // A correction is carried across frames with a usable nav only (a gap or a worse fix may
    // change the nav's error); a failed registration or a stretch off the map keep it.
    if (why == FallbackReason::kNoNav || why == FallbackReason::kNavGap || why == FallbackReason::kNavQuality) {
      s.have_corr = false;
    }
    if (!config_.use_fallback) {
      for (std::uint32_t i : s.valid_idx) labels[i] = static_cast<std::uint8_t>(LabelClass::kUnclassified);
      rep.unclassified = rep.valid;
    } else {
      const std::int64_t tf = s.now();
      (void)s.run_fallback(f, n, q);
      for (std::uint32_t i : s.valid_idx) {
        const std::uint8_t c = s.fb_labels[i];
        labels[i] = c == 0 ? static_cast<std::uint8_t>(LabelClass::kUnclassified)
                           : static_cast<std::uint8_t>(c | kLabelFallbackBit);
        if (c == 1) ++rep.ground;
        if (c == 2) ++rep.nonground;
        if (c == 0) ++rep.unclassified;
      }
      rep.fallback_points = rep.ground + rep.nonground;
      rep.times.fallback = s.now() - tf;
    }
    rep.times.total = s.now() - t_start;
    return rep;
  };

  // 1. Prior pose at the reference time.
  const std::int64_t t_ref = rep.stamp_utc_us + config_.reference_offset_us;
  const PoseQuery q = poses.at(t_ref);
  rep.pose_status = q.status;
  rep.fix = q.fix;
  rep.pose = q.pose;
  if (!q.ok()) {
    return finish_fallback(q.status == PoseStatus::kGap ? FallbackReason::kNavGap
                                                        : FallbackReason::kNoNav,
                           nullptr);
  }
  // The fix over the whole frame: its first and last points are deskewed with the poses there,
  // and a frame whose end reaches into a worse fix (a single-point solution metres off) smears
  // its points towards it though the fix at the reference time is good.
  NavFix worst_fix = q.fix;
  if (f.meta != nullptr && f.meta->last_point_utc_us > f.meta->stamp_utc_us) {
    for (const std::int64_t t : {f.meta->stamp_utc_us, f.meta->last_point_utc_us}) {
      const PoseQuery e = poses.at(t);
      if (e.ok() && static_cast<int>(e.fix) < static_cast<int>(worst_fix)) worst_fix = e.fix;
    }
  }
  if (static_cast<int>(worst_fix) < static_cast<int>(config_.min_fix)) {
    rep.fix = worst_fix;
    return finish_fallback(FallbackReason::kNavQuality, &q);
  }
  if (s.map == nullptr) return finish_fallback(FallbackReason::kNoMap, &q);

  // 2. Deskew: every packet's points at that packet's pose, into the map frame.
  const std::int64_t t0 = s.now();
  const Eigen::Vector3d lidar_in_vehicle = s.rig.vehicle_from_lidar.translation();
  (void)deskew_to_map(f, s.valid_idx, poses, q.pose, s.rig.vehicle_from_lidar, config_.deskew,
                      s.mx, s.my, s.mz);
  const std::int64_t t1 = s.now();
  rep.times.deskew = t1 - t0;

  // 3. Map tiles around the vehicle; coverage.
  const Eigen::Vector3d pivot = q.pose.translation();
  const Eigen::Vector3d fwd = q.pose.linear().col(0);
  const double yaw = std::atan2(fwd.y(), fwd.x());
  rep.map_update = s.map->update(pivot.x(), pivot.y());
  const PriorMap::Lookup map_at = s.map->lookup();  // the window stays put until the next frame
  s.have_pivot = true;
  s.pivot_x = pivot.x();
  s.pivot_y = pivot.y();
  // Coverage from every 8th valid point (the background pass counts the exact figure).
  std::uint32_t covered = 0, probed = 0;
  for (std::size_t k = 0; k < s.valid_idx.size(); k += 8, ++probed) {
    const std::uint32_t i = s.valid_idx[k];
    if (map_at.cell(s.mx[i], s.my[i]).cell_class() != CellClass::kUnknown) ++covered;
  }
  const std::int64_t t2 = s.now();
  rep.times.map = t2 - t1;
  if (probed == 0 || static_cast<float>(covered) < config_.min_coverage * static_cast<float>(probed)) {
    rep.uncovered = rep.valid;
    return finish_fallback(covered == 0 ? FallbackReason::kNoMap : FallbackReason::kLowCoverage, &q);
  }

  // 4. ROI from the map's boundary points.
  const auto vx = static_cast<float>(pivot.x());
  const auto vy = static_cast<float>(pivot.y());
  std::size_t nb = 0;
  if (config_.use_roi) {
    nb = s.map->boundary_near(vx, vy, config_.roi.boundary_radius, s.boundary);
    // The fill stops where the map does: a cell the survey never saw has no class.
    struct Coverage final : RoiCoverage {
      const PriorMap::Lookup* at = nullptr;
      [[nodiscard]] bool known(float mx, float my) const noexcept override {
        return at->cell(mx, my).cell_class() != CellClass::kUnknown;
      }
    } coverage;
    coverage.at = &map_at;
    rep.roi = s.roi.extract(std::span<const BoundaryPoint>(s.boundary.data(), nb), pivot.x(),
                            pivot.y(), yaw, &coverage);
    s.roi_valid = rep.roi.seeded;
  } else if (config_.use_registration && config_.registration.stage2) {
    nb = s.map->boundary_near(vx, vy, config_.roi.boundary_radius, s.boundary);
  }
  const std::int64_t t3 = s.now();
  rep.times.roi = t3 - t2;

  // 5. Registration.
  Eigen::Isometry3d corr = Eigen::Isometry3d::Identity();
  if (config_.use_registration) {
    // Points over mapped ground not above it by more than the gate. Those the gate takes below
    // the ground contradict the map (a nav jump). Those above it contradict it when they lie at
    // one height, as the road lifted by the nav does; spread over heights (a dust cloud, a
    // truck's face ahead) they only hide the road. Their heights above the gate in 0.1 m bins,
    // up to 10 m.
    constexpr int kLiftBins = 100;
    constexpr float kLiftBin = 0.1F;
    struct Gathered {
      std::size_t not_above = 0, above = 0;
      std::array<std::uint32_t, kLiftBins> lift{};
    };
    const float r2 = config_.registration_radius_no_roi * config_.registration_radius_no_roi;
    const float gate = config_.registration.initial_gate;
    // Stage 1 samples about max_points of them: look at a strided subset, ~8x the need.
    const std::size_t stride = std::max<std::size_t>(
        1, s.valid_idx.size() / std::max<std::size_t>(8 * config_.registration.max_points, 1));
    auto gather = [&](float cx, float cy) {
      Gathered gd;
      s.ground_cand.clear();
      for (std::size_t k = 0; k < s.valid_idx.size(); k += stride) {
        const std::uint32_t i = s.valid_idx[k];
        if (s.roi_valid) {
          if (!s.roi.inside_for_registration(s.mx[i], s.my[i])) continue;
        } else {
          const float dx = s.mx[i] - cx, dy = s.my[i] - cy;
          if (dx * dx + dy * dy > r2) continue;
        }
        const CellRef c = map_at.cell(s.mx[i], s.my[i]);
        if (!c.has_ground()) continue;
        const float dz = s.mz[i] - c.ground_at(s.mx[i], s.my[i]);
        if (dz > gate) {
          ++gd.above;
          const auto b = static_cast<int>((dz - gate) / kLiftBin);
          if (b < kLiftBins) ++gd.lift[static_cast<std::size_t>(b)];
          continue;
        }
        ++gd.not_above;
        if (dz < -gate) continue;
        s.ground_cand.push_back(i);
      }
      return gd;
    };
    const MapPoints mp{std::span<const float>(s.mx.data(), n), std::span<const float>(s.my.data(), n),
                       std::span<const float>(s.mz.data(), n)};
    const std::span<const BoundaryPoint> boundary(s.boundary.data(), nb);
    Gathered gd = gather(vx, vy);
    rep.registration = s.registration.run(mp, s.ground_cand, s.valid_idx, boundary, *s.map, pivot, yaw);
    const std::int64_t age = t_ref - s.corr_stamp;
    const Eigen::Matrix3d rv = q.pose.linear();
    const bool recent = s.have_corr && age >= 0 && age <= config_.carry_correction_us;
    // A second run from the last good correction (a warm start), when that correction is large
    // and within the sanity limits: the nav's error drifts slowly, so a heading error too large
    // for one frame's search from the nav (its basin is about 2.5 degrees) is followed as it
    // grows. The run whose two stages fit better wins (better(), below); a scene that holds
    // stage 2 poorly cannot walk the correction away from the nav, since the run from the nav is
    // always there to compare.
    Eigen::Isometry3d applied = Eigen::Isometry3d::Identity();  // on the points now (map <- map)
    const RegistrationResult& last = s.last_reg;
    const RegistrationConfig& regc = config_.registration;
    auto within_limits = [&regc](const RegistrationResult& r) {
      return std::abs(r.tz) <= regc.max_tz && std::abs(r.roll_deg) <= regc.max_tilt_deg &&
             std::abs(r.pitch_deg) <= regc.max_tilt_deg && std::hypot(r.tx, r.ty) <= regc.max_txy &&
             std::abs(r.yaw_deg) <= regc.max_yaw_deg;
    };
    auto stage2_good = [&regc](const RegistrationResult& r) {
      return r.stage2_ok && r.cells >= regc.min_cells && std::isfinite(r.fit);
    };
    auto is_large = [](const RegistrationResult& r) {
      return std::abs(static_cast<double>(r.yaw_deg)) >= kWarmMinYawDeg ||
             static_cast<double>(std::hypot(r.tx, r.ty)) >= kWarmMinShift;
    };
    // Registration again from `start` (a total correction, map <- map; start_shift its shift at
    // the vehicle): the points moved there, the candidates gathered again about the moved pose,
    // stage 2's weak prior on the total and its step prior (step_frames frame periods) on the
    // increment. The result's correction and figures are the totals.
    auto run_from = [&](const Eigen::Isometry3d& start, const Eigen::Vector3d& start_shift, double step_frames,
                        Gathered& gw) {
      const Eigen::Isometry3d delta = start * applied.inverse();
      if (!delta.isApprox(Eigen::Isometry3d::Identity())) transform_points(s.mx, s.my, s.mz, n, delta);
      applied = start;
      const Eigen::Vector3d wpivot = applied * pivot;
      const Eigen::Vector3d wfwd = applied.linear() * fwd;
      gw = gather(static_cast<float>(wpivot.x()), static_cast<float>(wpivot.y()));
      // The start's share of stage 2's parameters (its shift at the vehicle, its turn about z),
      // so that stage 2's prior acts on the total, and its step prior on the change.
      const Eigen::Vector3d start_xy_yaw(start_shift.x(), start_shift.y(),
                                         std::atan2(applied.linear()(1, 0), applied.linear()(0, 0)));
      RegistrationResult w = s.registration.run(mp, s.ground_cand, s.valid_idx, boundary, *s.map, wpivot,
                                                std::atan2(wfwd.y(), wfwd.x()), start_xy_yaw, step_frames);
      if (w.status == RegistrationStatus::kOk && w.stage1_ok) {
        // The totals, from the composed correction: the shift at the vehicle, the turn about z,
        // and the tilt left in the vehicle's heading frame (as stage 1 and 2 report theirs).
        w.correction = w.correction * applied;
        const Eigen::Vector3d shift = w.correction * pivot - pivot;
        const Eigen::Matrix3d& rc = w.correction.linear();
        const double turn = std::atan2(rc(1, 0), rc(0, 0));
        const Eigen::Matrix3d rh = Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()).toRotationMatrix();
        const Eigen::Matrix3d tilt =
            rh.transpose() * Eigen::AngleAxisd(-turn, Eigen::Vector3d::UnitZ()).toRotationMatrix() * rc * rh;
        w.tz = static_cast<float>(shift.z());
        w.tx = static_cast<float>(shift.x());
        w.ty = static_cast<float>(shift.y());
        w.yaw_deg = static_cast<float>(turn / kDeg);
        w.pitch_deg = static_cast<float>(std::asin(std::clamp(tilt(0, 2), -1.0, 1.0)) / kDeg);
        w.roll_deg = static_cast<float>(std::atan2(tilt(2, 1), tilt(1, 1)) / kDeg);
      }
      return w;
    };
    // The total must be within the sanity limits too: a frame's own search is bounded by them.
    auto usable = [&](const RegistrationResult& r) {
      return r.status == RegistrationStatus::kOk && r.stage1_ok && stage2_good(r) && within_limits(r);
    };
    // Of two runs, the one whose two stages fit better together: the product of the ratios of
    // stage 2's fit to the boundary structure and of stage 1's RMS to the ground surface. Stage
    // 2's fit alone preferred, on switchback_dust seed 404's hairpin, a run sliding along the
    // berms by 0.5 degrees a frame with its tilt leaning 0.2-0.3 degrees to make up for it.
    // Floored, so that an exact zero (noise-free data) cannot make the other factor count for
    // nothing: 1 mm is a tenth of the RMS of the runs compared on the scenarios.
    auto better = [](const RegistrationResult& a, const RegistrationResult& b) {
      auto score = [](const RegistrationResult& r) {
        return std::max(static_cast<double>(r.fit), 1e-9) * std::max(static_cast<double>(r.rms), 1e-3);
      };
      return score(a) < score(b);
    };
    // Stage 1 ran at the nav's pose. When stage 2 then moved it far (a large heading error), the
    // ground points stage 1 matched lay off their cells by as much, and the tilt it found leans
    // to make up for it (0.2-0.35 degrees on switchback_dust seed 404's hairpin at a 2.3-degree
    // heading error, with 700-2,600 road points lost a frame): both stages again from the result,
    // with the step prior of one frame, and the better of the two wins.
    if (config_.warm_start && usable(rep.registration) && is_large(rep.registration)) {
      const Eigen::Isometry3d c0 = rep.registration.correction;
      Gathered gr;
      RegistrationResult rf = run_from(c0, c0 * pivot - pivot, 1.0, gr);
      if (usable(rf) && better(rf, rep.registration)) {
        rf.refined = true;
        rep.registration = rf;
        gd = gr;
      }
    }
    const double frames_since = std::max(1.0, static_cast<double>(age) / static_cast<double>(kFramePeriodUs));
    if (config_.warm_start && recent && is_large(last) && within_limits(last)) {
      Gathered gw;
      RegistrationResult w = run_from(s.carried_correction(q.pose), s.corr_shift, frames_since, gw);
      const bool cold_ok = rep.registration.status == RegistrationStatus::kOk && rep.registration.stage1_ok;
      if (usable(w) && (!cold_ok || !stage2_good(rep.registration) || better(w, rep.registration))) {
        w.warm = true;
        rep.registration = w;
        gd = gw;
      }
    }
    if (rep.registration.status == RegistrationStatus::kFailed) {
      // Starved, not contradicted: few points over mapped ground that are not above it, not many
      // that the height gate took below it (a nav jump), and those above it not the road raised
      // by one (four in five of them or more within a 0.6 m band of heights). A dust cloud or a
      // truck filling the ROI ahead leaves the frame starved: narrow_curves' dust at its map's
      // end puts about half its points in the densest 0.6 m band.
      constexpr int kBand = 6;
      std::uint32_t in_band = 0, best_band = 0;
      for (int b = 0; b < kLiftBins; ++b) {
        in_band += gd.lift[static_cast<std::size_t>(b)];
        if (b >= kBand) in_band -= gd.lift[static_cast<std::size_t>(b - kBand)];
        best_band = std::max(best_band, in_band);
      }
      const bool lifted = gd.above >= config_.registration.min_points && 5 * std::size_t{best_band} >= 4 * gd.above;
      const bool starved = rep.registration.starved && gd.not_above < config_.registration.min_points && !lifted;
      if (!(starved && recent)) {
        rep.times.registration = s.now() - t3;
        return finish_fallback(FallbackReason::kRegistrationFailed, &q);
      }
      // The nav's attitude error turns with the vehicle, its position error stays put: the
      // rotation in the vehicle frame, the shift at the vehicle, both rebuilt about this frame's.
      rep.registration.tz = last.tz;
      rep.registration.roll_deg = last.roll_deg;
      rep.registration.pitch_deg = last.pitch_deg;
      rep.registration.tx = last.tx;
      rep.registration.ty = last.ty;
      rep.registration.yaw_deg = last.yaw_deg;
      rep.registration.carried = true;
      rep.registration.reason = "stage 1: too few ground points in the shrunk ROI; the last good correction carried";
      rep.registration.correction = s.carried_correction(q.pose);
    } else if (rep.registration.stage1_ok) {
      const Eigen::Isometry3d& c = rep.registration.correction;  // the total
      s.last_reg = rep.registration;
      s.corr_rotation_body = rv.transpose() * c.linear() * rv;
      s.corr_shift = c * pivot - pivot;
      s.corr_stamp = t_ref;
      s.have_corr = true;
    }
    corr = rep.registration.correction;
    rep.pose = corr * q.pose;
    // The points carry `applied` already (a warm run or a run again from the result was tried).
    const Eigen::Isometry3d rest = corr * applied.inverse();
    if (!rest.isApprox(Eigen::Isometry3d::Identity())) transform_points(s.mx, s.my, s.mz, n, rest);
  }
  const std::int64_t t4 = s.now();
  rep.times.registration = t4 - t3;

  // 6. Background subtraction against the (registered) map ground.
  const BackgroundConfig& bg = config_.background;
  const bool registered = rep.registration.stage1_ok;
  const float tilt_sigma = static_cast<float>(
      (registered ? static_cast<double>(bg.tilt_sigma_deg) : static_cast<double>(q.sigma_att_deg)) *
      kDeg);
  const float z_sigma = registered ? std::max(bg.z_sigma, 0.5F * rep.registration.rms) : q.sigma_z;
  const float base_var = bg.sigma_floor * bg.sigma_floor + z_sigma * z_sigma;
  const float angle_sigma = static_cast<float>(static_cast<double>(bg.angle_sigma_deg) * kDeg);
  const float horiz_var_per_m2 = tilt_sigma * tilt_sigma + angle_sigma * angle_sigma;
  const float range_var = bg.range_sigma * bg.range_sigma;
  const bool update = !bg.frozen && bg.update_rate > 0.0F && registered;
  const bool feet = bg.foot_radius > 0.0F;
  const bool foot_face = feet && bg.foot_face;
  const Eigen::Vector3d lidar_map = corr * (q.pose * lidar_in_vehicle);
  const auto sx = static_cast<float>(lidar_map.x());
  const auto sy = static_cast<float>(lidar_map.y());
  const auto sz = static_cast<float>(lidar_map.z());
  // The loop's constants in locals: the label stores go through an unsigned char pointer, which
  // may alias the configuration, so the compiler would reload it for every point.
  const float bg_k = bg.k, k_below = bg.k_below, max_threshold = bg.max_threshold;
  const float interp_var = bg.interpolated_sigma * bg.interpolated_sigma;
  // Ground points above low_k·σ are candidates for obstacle completion (obstacle_k) or for the
  // feet (foot_k); a switched-off rule has an infinite factor.
  constexpr float kOff = std::numeric_limits<float>::infinity();
  const float obstacle_margin = bg.obstacle_margin, foot_max_dz = bg.foot_max_dz, update_gate = bg.update_gate;
  const float obstacle_k = bg.obstacle_k > 0.0F ? bg.obstacle_k : kOff;
  const float foot_k = feet ? bg.foot_k : kOff;
  const float low_k = std::min(obstacle_k, foot_k);
  // A low non-ground point joins its cell's list, for the feet's face test.
  auto list_foot = [&s](std::uint32_t i, const RuntimeCell& cell) {
    if (std::uint32_t* head = s.foot_lists.head(&cell); head != nullptr) {
      s.foot_next[i] = *head;
      *head = i + 1;
    } else {
      s.foot_lists_full = true;
    }
  };
  for (std::uint32_t i : s.valid_idx) {
    const float x = s.mx[i], y = s.my[i], z = s.mz[i];
    const bool in_roi = s.roi_valid && s.roi.in_roi(x, y);
    std::uint8_t cls = static_cast<std::uint8_t>(LabelClass::kUnclassified);
    const CellRef c = map_at.cell(x, y);
    if (c.has_ground()) {
      const float dxh = x - sx, dyh = y - sy, dzh = z - sz;
      const float dh2 = dxh * dxh + dyh * dyh;
      const float range2 = dh2 + dzh * dzh;
      // Range noise acts along the ray: its vertical share is the ray's slope (steep near the
      // truck, grazing far away). Angular and attitude errors grow with horizontal distance.
      float var = base_var + c.rt().var + range_var * (dzh * dzh) / std::max(range2, 1e-6F) +
                  horiz_var_per_m2 * dh2;
      if ((c.flags() & kCellInterpolated) != 0) var += interp_var;
      const float sigma = std::sqrt(var);
      const float d = z - c.ground_at(x, y);
      const float above = std::min(bg_k * sigma, max_threshold);
      const float below = k_below * sigma;
      const bool ground = d <= above && d >= -below;
      cls = static_cast<std::uint8_t>(ground ? LabelClass::kGround : LabelClass::kNonGround);
      if (!ground) {
        if (d > above) {
          mark_obstacle(c.rt(), s.frame_counter, d > above + obstacle_margin);
          // An obstacle point for the feet lies at most foot_max_dz over the threshold; the face's
          // next point up over it at most foot_max_dz higher still.
          if (feet && d <= above + foot_max_dz) s.foot_idx.push_back(i);
          if (foot_face && d <= above + 2.0F * foot_max_dz) list_foot(i, c.rt());
        }
      } else {
        if (d > low_k * sigma) {  // high in the band: may be an obstacle's low part
          if (d > foot_k * sigma) {
            RuntimeCell& rc = c.rt();
            if (rc.ground_head == 0) s.listed_cells.push_back(&rc);
            s.ground_next[i] = rc.ground_head;
            rc.ground_head = i + 1;
          }
          if (d > obstacle_k * sigma) s.low_idx.push_back(i);
        }
        if (update && std::abs(d) <= update_gate * sigma && c.rt().update_stamp != s.frame_counter) {
          // Once per cell per frame; applied below, after the frame's obstacles are known.
          c.rt().update_stamp = s.frame_counter;
          s.pending_updates.push_back({c.tile, c.index, d, x, y});
        }
      }
    } else if (c.cell_class() == CellClass::kNonGround) {
      cls = static_cast<std::uint8_t>(LabelClass::kNonGround);
    } else {
      ++rep.uncovered;
      s.uncovered_idx.push_back(i);
    }
    if (cls == static_cast<std::uint8_t>(LabelClass::kGround)) ++rep.ground;
    if (cls == static_cast<std::uint8_t>(LabelClass::kNonGround)) ++rep.nonground;
    if (cls == static_cast<std::uint8_t>(LabelClass::kUnclassified)) ++rep.unclassified;
    if (in_roi) ++rep.in_roi;
    labels[i] = static_cast<std::uint8_t>(cls | (in_roi ? kLabelRoiBit : 0));
  }
  // Obstacle completion: low points next to an obstacle's clearly non-ground points join it.
  const float cell_size = s.map->metadata().cell_size;
  // Whether (x, y)'s cell or one of its eight neighbours held a clearly non-ground point this frame.
  // strong: only cells with an obstacle's body in them count.
  auto obstacle_near = [&](float x, float y, bool strong) {
    for (int dy = -1; dy <= 1; ++dy) {
      for (int dx = -1; dx <= 1; ++dx) {
        const CellRef c = map_at.cell(x + static_cast<float>(dx) * cell_size, y + static_cast<float>(dy) * cell_size);
        if (c.loaded() && c.rt().obstacle_stamp == s.frame_counter && (!strong || c.rt().obstacle_strong != 0)) {
          return true;
        }
      }
    }
    return false;
  };
  // Ground point i is part of an obstacle: non-ground, and its cell (when loaded) is not
  // background this frame.
  auto join_obstacle = [&](std::uint32_t i, RuntimeCell* cell) {
    if (cell != nullptr) mark_obstacle(*cell, s.frame_counter, false);
    labels[i] = static_cast<std::uint8_t>(static_cast<std::uint8_t>(LabelClass::kNonGround) |
                                          (labels[i] & kLabelRoiBit));
    --rep.ground;
    ++rep.nonground;
    ++rep.completed;
  };
  auto complete_obstacles = [&] {
    for (std::uint32_t i : s.low_idx) {
      if (!obstacle_near(s.mx[i], s.my[i], true)) continue;
      const CellRef own = map_at.cell(s.mx[i], s.my[i]);
      join_obstacle(i, own.loaded() ? &own.rt() : nullptr);
    }
  };
  complete_obstacles();
  // Obstacle feet: a ground point with a clearly non-ground point steeply above it, close by,
  // lies on the obstacle's face, when the face goes on above that point. The disc of
  // foot_radius (at most half a cell) meets at most four cells.
  auto complete_feet = [&] {
    const float r = std::min(bg.foot_radius, 0.5F * cell_size), r2 = r * r;
    const auto foot_per_m = static_cast<float>(std::tan(static_cast<double>(bg.foot_step_deg) * kDeg));
    // The cells the disc of r around (x, y) meets, each once.
    auto disc_cells = [&](float x, float y, RuntimeCell* (&out)[4]) {
      int found = 0;
      for (const float oy : {-r, r}) {
        for (const float ox : {-r, r}) {
          const CellRef c = map_at.cell(x + ox, y + oy);
          if (!c.loaded()) continue;
          RuntimeCell* rc = &c.rt();
          if (std::find(out, out + found, rc) == out + found) out[found++] = rc;
        }
      }
      return found;
    };
    // A face is hit line after line: over obstacle point j another low non-ground point lies
    // within r, at most a line's spacing (max_dz) higher. A lone point low over the road is dust
    // or spray, and the road under it stays ground. cells: the disc's cells around j.
    auto face_goes_on = [&](std::uint32_t j, float max_dz, RuntimeCell* const (&cells)[4], int ncells) {
      if (!foot_face || s.foot_lists_full) return true;
      const float qx = s.mx[j], qy = s.my[j], qz = s.mz[j];
      for (int k = 0; k < ncells; ++k) {
        for (std::uint32_t link = s.foot_lists.find(cells[k]); link != 0; link = s.foot_next[link - 1]) {
          const std::uint32_t p = link - 1;
          const float dx = s.mx[p] - qx, dy = s.my[p] - qy, dz = s.mz[p] - qz;
          if (dx * dx + dy * dy <= r2 && dz > 0.0F && dz <= max_dz) return true;  // (dz > 0: not j)
        }
      }
      return false;
    };
    for (std::uint32_t j : s.foot_idx) {
      const float qx = s.mx[j], qy = s.my[j], qz = s.mz[j];
      // A face is hit line after line: the next point up lies about a line's spacing higher (the
      // range times the lidar's vertical step). A point farther above is something else: dust
      // over the road, a body over the wheels.
      const float max_dz = std::min(foot_max_dz, bg.foot_dz0 + std::hypot(qx - sx, qy - sy) * foot_per_m);
      RuntimeCell* cells[4];
      const int ncells = disc_cells(qx, qy, cells);
      int face = -1;  // whether the face goes on above j: tested at j's first candidate
      for (int k = 0; k < ncells && face != 0; ++k) {
        RuntimeCell* rc = cells[k];
        for (std::uint32_t link = rc->ground_head; link != 0; link = s.ground_next[link - 1]) {
          const std::uint32_t p = link - 1;
          const float dx = s.mx[p] - qx, dy = s.my[p] - qy;
          const float h2 = dx * dx + dy * dy;
          if (h2 > r2) continue;
          const float dz = qz - s.mz[p];  // rise >= foot_slope x run, at most max_dz
          if (dz <= 0.0F || dz > max_dz || dz * dz < bg.foot_slope * bg.foot_slope * h2) continue;
          if (label_class(labels[p]) != LabelClass::kGround) continue;
          if (face < 0) face = face_goes_on(j, max_dz, cells, ncells) ? 1 : 0;
          if (face == 0) break;
          join_obstacle(p, rc);
        }
      }
    }
    for (RuntimeCell* rc : s.listed_cells) rc->ground_head = 0;
  };
  if (feet) complete_feet();
  // Online update (paper Eq. 11) as a running mean and variance, only in cells with no obstacle
  // point this frame in them or next to them: the low ground-labelled points at the foot of a
  // parked truck or a rock would otherwise lift the map's ground there pass after pass, and with
  // it the threshold, until the obstacle's lower part reads as ground. A rock's sloping flank
  // reaches a cell beyond the ones its clearly non-ground points fall in.
  for (const Impl::PendingUpdate& u : s.pending_updates) {
    if (obstacle_near(u.x, u.y, false)) continue;  // the point's own cell included
    RuntimeCell& rc = u.tile->runtime[u.index];
    const float p = bg.update_rate;
    rc.z += p * u.d;
    // The cap applies to the survey's variance too: the first update brings a rougher surveyed
    // cell down to max_variance (capping only what updates add raised intersection_ramp seeds
    // 303 / 404's in-road false positives by 261 / 139 and their obstacle misses 26 -> 33, 1 -> 3).
    rc.var = std::min((1.0F - p) * rc.var + p * u.d * u.d, bg.max_variance);
    u.tile->ground_z[u.index] = rc.z;  // the stored layers stay the truth for tools and tests
    u.tile->ground_var[u.index] = rc.var;
    ++rep.cells_updated;
  }
  const std::int64_t t5 = s.now();
  rep.times.background = t5 - t4;
  // Points beyond the map's coverage (the survey's reach). A few: the nearest mapped ground,
  // extrapolated. Many: the map-free fallback (flagged 0x40), out to where nearly all of them
  // are; the farthest few beyond it are extrapolated like the few.
  // An off-map point d above its continued surface, against that surface's threshold `above`
  // (every path checks first that it is not far below). Over it, the point marks its cell (when
  // loaded) as an obstacle's, strong when more than obstacle_margin over; within it and more than
  // `low` up, it is a candidate for obstacle completion (low infinite: none). As on the map: a
  // rock's low part fits the continued surface, but stands out from it next to the rock's
  // clearly non-ground part.
  auto stamp_off_map = [&](std::uint32_t i, float d, float above, float low) {
    const CellRef own = map_at.cell(s.mx[i], s.my[i]);
    if (!own.loaded()) return;
    if (d > above) {
      mark_obstacle(own.rt(), s.frame_counter, d > above + obstacle_margin);
    } else if (d > low) {
      s.low_idx.push_back(i);
    }
  };
  // An unclassified off-map point labelled from the map's edge (extrapolated or carried on).
  auto label_off_map = [&](std::uint32_t i, bool ground) {
    labels[i] = static_cast<std::uint8_t>(
        static_cast<std::uint8_t>(ground ? LabelClass::kGround : LabelClass::kNonGround) |
        (labels[i] & kLabelRoiBit));
    --rep.unclassified;
    ++(ground ? rep.ground : rep.nonground);
    ++rep.extrapolated;
  };
  auto extrapolate = [&](std::span<const std::uint32_t> idx) {
    // Nearest mapped ground within extrapolate_radius, its plane extrapolated.
    const auto rmax = static_cast<int>(std::ceil(config_.extrapolate_radius / cell_size));
    s.low_idx.clear();  // now: extrapolated points, candidates for obstacle completion
    // Line of sight: from the point towards the sensor in steps of two cells (the edge found to a
    // metre: the slope carries it), to the first known cell within extrapolate_ray_max.
    const float ray_step = 2.0F * cell_size;
    const int ray_steps = static_cast<int>(std::max(config_.extrapolate_ray_max, 0.0F) / ray_step);
    const int base_steps = std::max(1, static_cast<int>(config_.extrapolate_baseline / ray_step));
    auto extrapolate_along_ray = [&](std::uint32_t i) {
      const float x = s.mx[i], y = s.my[i], z = s.mz[i];
      const float ux = sx - x, uy = sy - y;
      const float dh2 = ux * ux + uy * uy;
      const float len = std::sqrt(dh2);
      const float dzh = z - sz;
      // The farthest edge worth finding: beyond it σ_eff exceeds the trusted limit whatever the
      // edge cell's variance and the range term (both only add), so the walk stops there.
      const float limit = bg.max_threshold / bg.k;
      const float room = limit * limit - base_var - horiz_var_per_m2 * dh2;
      if (!(room > 0.0F)) return;
      const float gap_max = config_.extrapolate_grade_sigma > 0.0F
                                ? std::sqrt(room) / config_.extrapolate_grade_sigma
                                : config_.extrapolate_ray_max;
      const int steps = static_cast<int>(
          std::min({static_cast<float>(ray_steps), len / ray_step, gap_max / ray_step}));
      if (steps < 1) return;
      const float ex = ux / len * ray_step, ey = uy / len * ray_step;
      CellRef edge;
      int k_edge = 0;
      for (int k = 1; k <= steps; ++k) {
        const CellRef c =
            map_at.cell(x + ex * static_cast<float>(k), y + ey * static_cast<float>(k));
        if (c.has_ground()) {
          edge = c;
          k_edge = k;
          break;
        }
        if (c.cell_class() != CellClass::kUnknown) return;  // the map ends in a berm or a wall
      }
      if (!edge.loaded()) return;
      const float qx = x + ex * static_cast<float>(k_edge),
                  qy = y + ey * static_cast<float>(k_edge);
      const float z_edge = edge.ground_at(qx, qy);
      const float gap = static_cast<float>(k_edge) * ray_step;
      // Slope along the ray over the baseline behind the edge (the edge cell's own plane, fitted
      // to the survey's sparsest points, is the worse estimate); that cell's plane if none.
      const float bx = qx + ex * static_cast<float>(base_steps),
                  by = qy + ey * static_cast<float>(base_steps);
      const CellRef back = map_at.cell(bx, by);
      const float z_at = back.has_ground() ? z_edge + (z_edge - back.ground_at(bx, by)) /
                                                          static_cast<float>(base_steps) *
                                                          static_cast<float>(k_edge)
                                           : edge.ground_at(x, y);
      const float gs = config_.extrapolate_grade_sigma * gap;
      const float var = base_var + edge.rt().var +
                        range_var * (dzh * dzh) / std::max(dh2 + dzh * dzh, 1e-6F) +
                        horiz_var_per_m2 * dh2 + gs * gs;
      const float sigma = std::sqrt(var);
      // Farther from the edge than the surface can be trusted to tell a max_threshold obstacle
      // from ground: the point stays unclassified (no evidence either way).
      if (bg.k * sigma > bg.max_threshold) return;
      const float d = z - z_at;
      const bool ground = d <= bg.k * sigma && d >= -std::min(bg.k_below * sigma, bg.max_threshold);
      // Obstacle completion off the map too (cells of loaded tiles hold the stamps): a rock's or
      // a berm's low part lies within the wide threshold of the continued surface, but stands out
      // from it by the measurement's own σ (without the gap's share).
      stamp_off_map(i, d, bg.k * sigma, obstacle_k * std::sqrt(var - gs * gs));
      label_off_map(i, ground);
    };
    for (std::uint32_t i : idx) {
      const float x = s.mx[i], y = s.my[i], z = s.mz[i];
      // Far off the map no block around holds ground: skip the (2 rmax + 1)² cells' search.
      int bdx = 0, bdy = 0;
      const int best_d2 =
          map_at.ground_possible_near(x, y, rmax + 1)
              ? nearest_in_rings(
                    rmax,
                    [&](int dx, int dy) {
                      return map_at.cell(x + static_cast<float>(dx) * cell_size, y + static_cast<float>(dy) * cell_size)
                          .has_ground();
                    },
                    bdx, bdy)
              : 0;
      if (best_d2 == 0) {
        if (ray_steps > 0) extrapolate_along_ray(i);
        continue;
      }
      const CellRef best = map_at.cell(x + static_cast<float>(bdx) * cell_size, y + static_cast<float>(bdy) * cell_size);
      const float dist = std::sqrt(static_cast<float>(best_d2)) * cell_size;
      const float sigma = std::sqrt(base_var + best.rt().var) + 0.05F * dist;
      const float d = z - best.ground_at(x, y);
      const float above = std::min(bg.k * sigma, bg.max_threshold);
      const bool ground = d <= above && d >= -bg.k_below * sigma;
      // Obstacle marks and completion candidates as along the ray: a rock just past the map's
      // edge leaves its body's stamp, and its low part joins it when more than obstacle_k σ up
      // (this σ, with the distance's share: the measurement's own took road points beside
      // obstacles, 97 more missed on narrow_curves seed 101).
      stamp_off_map(i, d, above, obstacle_k * sigma);
      label_off_map(i, ground);
    }
    complete_obstacles();
  };
  // The road running on past extrapolation's reach, carried along the live scan: per azimuth
  // sector, in order of range, the ground points (the map's, extrapolation's, the partial
  // fallback's) from a little before the first off-map point left unclassified, and those points
  // (SegmenterConfig's continue_* fields). Labels only the unclassified ones.
  auto continue_ground = [&](std::span<const std::uint32_t> idx) {
    if (!(config_.continue_sector_deg > 0.0F)) return;
    const AzimuthSectors sectors(config_.continue_sector_deg);  // at most kMaxSectors (0.05° wide)
    const float per_rad = sectors.per_rad();
    const float memory = std::max(config_.continue_memory, 0.5F);
    const float lookback = 2.0F * memory + 2.0F;  // ground before the first open point: the line's start
    // The open points' sectors, and in each the nearest open range.
    float r_open = std::numeric_limits<float>::infinity();
    std::fill_n(s.sector_open.begin(), sectors.count(), std::numeric_limits<float>::infinity());
    for (std::uint32_t i : idx) {
      if (label_class(labels[i]) != LabelClass::kUnclassified) continue;
      const float dx = s.mx[i] - sx, dy = s.my[i] - sy;
      const float r = std::sqrt(dx * dx + dy * dy);
      const std::size_t sec = sectors.of(dx, dy);
      s.sector_open[sec] = std::min(s.sector_open[sec], r);
      r_open = std::min(r_open, r);
      s.walk_open[i] = 1;
    }
    if (!std::isfinite(r_open)) return;
    // Ground points are walked in the sectors beside open ones too: the lateral pass reads them.
    const float lateral_rad = std::max(config_.continue_lateral_deg, 0.0F) * static_cast<float>(kDeg);
    const auto reach = static_cast<std::ptrdiff_t>(std::floor(lateral_rad * per_rad));
    const std::size_t nsec = sectors.count();
    for (std::size_t c = 0; c < nsec; ++c) {
      float near = s.sector_open[c];
      for (std::ptrdiff_t k = -reach; k <= reach; ++k) near = std::min(near, s.sector_open[sectors.step(c, k)]);
      s.sector_near[c] = near;
    }
    s.walk.clear();
    for (std::size_t j = 0; j < n; ++j) {
      const auto i = static_cast<std::uint32_t>(j);
      if (s.walk_open[i] == 0 && label_class(labels[i]) != LabelClass::kGround) continue;
      const float dx = s.mx[i] - sx, dy = s.my[i] - sy;
      const float r = std::sqrt(dx * dx + dy * dy);
      if (r < r_open - lookback) continue;
      const std::size_t sec = sectors.of(dx, dy);
      if (r < (s.walk_open[i] != 0 ? s.sector_open[sec] : s.sector_near[sec]) - lookback) continue;
      std::uint32_t rbits = 0;  // r >= 0: its bits order as its value does
      std::memcpy(&rbits, &r, sizeof rbits);
      s.walk.push_back({(static_cast<std::uint64_t>(sec) << 32U) | rbits, i, r});
    }
    for (std::uint32_t i : idx) s.walk_open[i] = 0;
    s.low_idx.clear();  // now: the walk's ground points, candidates for obstacle completion
    std::sort(s.walk.begin(), s.walk.end(), [](const Impl::WalkPoint& a, const Impl::WalkPoint& b) { return a.key < b.key; });
    const float tol0 = config_.continue_tolerance, tol_per_m = config_.continue_grade_change;
    const float max_grade = config_.fallback.max_grade;
    // An open point d above the surface (not more than 2 tol below it): ground within tol, else
    // non-ground; a candidate for completion more than tol / 2 up (low: the walk's own call).
    auto label_walked = [&](std::uint32_t i, float d, float tol, bool low) {
      label_off_map(i, d <= tol);
      stamp_off_map(i, d, tol, low && std::isfinite(obstacle_k) ? 0.5F * tol : kOff);
    };
    auto walk_sectors = [&] {
      for (std::size_t b = 0; b < s.walk.size();) {
        const std::uint64_t sector = s.walk[b].key >> 32U;
        std::size_t e = b;
        while (e < s.walk.size() && s.walk[e].key >> 32U == sector) ++e;
        // The surface: a line z(r) fitted to the sector's ground points so far, each weighted by
        // exp(-(r_now - r_i) / memory) (it follows a grade change), its grade drawn towards the last
        // estimate by a prior worth a point spread of 1 m (points of one scan line do not set it).
        // Sums about the sector's first ground point (r00, z00).
        float r00 = 0.0F, z00 = 0.0F, g = 0.0F;
        double sw = 0.0, sr = 0.0, szs = 0.0, srr = 0.0, srz = 0.0;  // double: a variance of centimetres over 100 m
        float r_last = 0.0F;  // the last ground point's range
        bool have = false;
        for (std::size_t k = b; k < e; ++k) {
          const std::uint32_t i = s.walk[k].i;
          const float r = s.walk[k].r, z = s.mz[i];
          const bool ground = label_class(labels[i]) == LabelClass::kGround;
          if (!have) {
            if (!ground) continue;  // nothing to carry yet
            r00 = r_last = r;
            z00 = z;
            sw = 1.0;
            have = true;
            continue;
          }
          const float gap = r - r_last;
          const float tol = tol0 + tol_per_m * gap;
          if (tol > bg.max_threshold) break;  // the rest of the sector lies farther still
          const double rm = sr / sw, zm = szs / sw;
          const double vrr = srr / sw - rm * rm, vrz = srz / sw - rm * zm;
          const double gd = static_cast<double>(g);
          const auto g_now = static_cast<float>(
              std::clamp((sw * vrz + gd) / (sw * std::max(vrr, 0.0) + 1.0), -static_cast<double>(max_grade),
                         static_cast<double>(max_grade)));
          const float d = z - z00 - static_cast<float>(zm + static_cast<double>(g_now) * (static_cast<double>(r - r00) - rm));
          // Ground within the tolerance above the line; well below it: a drop, not labelled. The
          // ground points labelled before (the map's, extrapolation's) all carry the line.
          const bool fits = d >= -2.0F * tol && d <= tol;
          if (!ground) {
            // Labelled on an earlier run of the walk, or left below: as it was.
            if (d < -2.0F * tol || label_class(labels[i]) != LabelClass::kUnclassified) continue;
            label_walked(i, d, tol, true);
          }
          if (!fits && !ground) continue;
          g = g_now;  // the prior moves with the sums only
          const double decay = std::exp(-static_cast<double>(r - r_last) / static_cast<double>(memory));
          const auto rq = static_cast<double>(r - r00), zq = static_cast<double>(z - z00);
          sw = sw * decay + 1.0;
          sr = sr * decay + rq;
          szs = szs * decay + zq;
          srr = srr * decay + rq * rq;
          srz = srz * decay + rq * zq;
          r_last = r;
        }
        b = e;
      }
    };
    walk_sectors();
    // Sectors whose walk found no ground to start from (the first open points lie behind an
    // occluder, or past everything labelled) or broke off at a gap: an open point still
    // unclassified is judged against the ground points of the sectors beside it, within
    // continue_lateral_deg and continue_memory in range (at least two, their mean height). The
    // calls are made first and applied after, so one does not feed the next; then the walk runs
    // again from the new ground points.
    if (reach > 0) {
      std::fill_n(s.sector_begin.begin(), nsec, 0U);
      std::fill_n(s.sector_end.begin(), nsec, 0U);
      for (std::size_t k = 0; k < s.walk.size();) {
        const std::size_t sec = s.walk[k].key >> 32U;
        std::size_t e = k;
        while (e < s.walk.size() && (s.walk[e].key >> 32U) == sec) ++e;
        s.sector_begin[sec] = static_cast<std::uint32_t>(k);
        s.sector_end[sec] = static_cast<std::uint32_t>(e);
        k = e;
      }
      const float sector_rad = 1.0F / per_rad;
      s.lateral.clear();
      for (const Impl::WalkPoint& w : s.walk) {
        if (label_class(labels[w.i]) != LabelClass::kUnclassified) continue;
        const std::size_t sec = w.key >> 32U;
        double zsum = 0.0, sd = 0.0;
        int cnt = 0;
        for (std::ptrdiff_t k = -reach; k <= reach; ++k) {
          if (k == 0) continue;
          const std::size_t o = sectors.step(sec, k);
          const auto first = s.walk.begin() + s.sector_begin[o], last = s.walk.begin() + s.sector_end[o];
          const auto at = std::lower_bound(first, last, w.r,
                                           [](const Impl::WalkPoint& a, float r) { return a.r < r; });
          const float across = w.r * sector_rad * static_cast<float>(std::abs(k));
          auto take = [&](const Impl::WalkPoint& e2) {
            if (label_class(labels[e2.i]) != LabelClass::kGround) return;
            zsum += static_cast<double>(s.mz[e2.i]);
            sd += static_cast<double>(std::hypot(e2.r - w.r, across));
            ++cnt;
          };
          // The kLateralScan entries nearest in range on either side, within continue_memory
          // (bounded work where a sector is dense).
          for (auto it = at; it != last && it - at < kLateralScan && it->r <= w.r + memory; ++it) take(*it);
          for (auto it = at; it != first && at - it < kLateralScan && (it - 1)->r >= w.r - memory;) take(*--it);
        }
        if (cnt < 2) continue;
        const auto mean_dist = static_cast<float>(sd / cnt);
        const float tol = tol0 + tol_per_m * mean_dist;
        if (tol > bg.max_threshold) continue;
        s.lateral.push_back({w.i, s.mz[w.i] - static_cast<float>(zsum / cnt), tol});
      }
      for (const Impl::LateralCall& c : s.lateral) {
        if (c.d < -2.0F * c.tol) continue;  // below the ground beside it: a drop, not labelled
        label_walked(c.i, c.d, c.tol, false);
      }
      if (!s.lateral.empty()) walk_sectors();
    }
    complete_obstacles();
  };
  const bool extrapolation = config_.extrapolate_radius > 0.0F;
  // The map-free segmenter on the points idx (all unclassified so far), out to the ring that
  // holds fallback_reach_quantile of them; those beyond its reach go to s.far_idx.
  auto fallback_on = [&](std::span<const std::uint32_t> idx) {
    s.level_points(f, n, &q);
    const float max_range = s.fallback.config().max_range;
    s.far_r.clear();
    for (std::uint32_t i : idx) {
      const float r = std::sqrt(s.lx[i] * s.lx[i] + s.ly[i] * s.ly[i]);
      if (r < max_range) s.far_r.push_back(r);  // beyond it the fallback says non-ground anyway
    }
    float limit = std::numeric_limits<float>::infinity();
    const float quantile = std::clamp(config_.fallback_reach_quantile, 0.0F, 1.0F);
    if (!s.far_r.empty() && quantile < 1.0F) {
      const auto k = static_cast<std::size_t>(quantile * static_cast<float>(s.far_r.size() - 1));
      std::nth_element(s.far_r.begin(), s.far_r.begin() + static_cast<std::ptrdiff_t>(k), s.far_r.end());
      limit = s.far_r[k];
    }
    (void)s.segment_levelled(f, n, limit);
    s.far_idx.clear();
    for (std::uint32_t i : idx) {
      const std::uint8_t c = s.fb_labels[i];
      if (c == 0) {  // beyond the fallback's reach
        s.far_idx.push_back(i);
        continue;
      }
      labels[i] = static_cast<std::uint8_t>(c | kLabelFallbackBit | (labels[i] & kLabelRoiBit));
      --rep.unclassified;  // every point of idx was unclassified
      if (c == 1) ++rep.ground;
      if (c == 2) ++rep.nonground;
      ++rep.fallback_points;
    }
  };
  if (config_.use_fallback && !s.uncovered_idx.empty() &&
      static_cast<float>(s.uncovered_idx.size()) >= config_.fallback_min_uncovered * static_cast<float>(rep.valid)) {
    fallback_on(s.uncovered_idx);
    if (extrapolation && !s.far_idx.empty()) {
      extrapolate(s.far_idx);
      continue_ground(s.far_idx);
    }
    rep.times.fallback = s.now() - t5;
  } else if (extrapolation && !s.uncovered_idx.empty()) {
    extrapolate(s.uncovered_idx);
    continue_ground(s.uncovered_idx);
    // Extrapolation trusts the map's surface only so far past its edge: when it leaves a patch
    // worth the work unclassified (the road running on past the survey's reach), the map-free
    // segmenter labels what it can of it.
    if (config_.use_fallback && config_.fallback_min_unlabelled > 0.0F) {
      s.rest_idx.clear();
      for (std::uint32_t i : s.uncovered_idx) {
        if (label_class(labels[i]) == LabelClass::kUnclassified) s.rest_idx.push_back(i);
      }
      if (static_cast<float>(s.rest_idx.size()) >= config_.fallback_min_unlabelled * static_cast<float>(rep.valid)) {
        fallback_on(s.rest_idx);
      }
    }
    rep.times.fallback = s.now() - t5;  // the off-map points' time, whichever labelled them
  }
  rep.times.total = s.now() - t_start;
  return rep;
}

}  // namespace pitseg::core
