#pragma once
/// @file
/// The segmentation core's one entry point: a frame, the pose buffer and the prior map in;
/// one label byte per point and a per-frame report out (DESIGN.md "The method").

#include <Eigen/Geometry>
#include <cstdint>
#include <memory>
#include <span>
#include <vector>

#include "pitseg/core/fallback.hpp"
#include "pitseg/core/frame.hpp"
#include "pitseg/core/map/prior_map.hpp"
#include "pitseg/core/pose.hpp"
#include "pitseg/core/registration.hpp"
#include "pitseg/core/rig.hpp"
#include "pitseg/core/roi.hpp"

namespace pitseg::core {

/// Gaussian background subtraction (paper §2.4) with an effective σ.
struct BackgroundConfig {
  float k = 3.0F;                ///< |z - z0| > k·σ_eff above the surface: non-ground
  float k_below = 6.0F;          ///< threshold in σ_eff below the surface (holes, noise)
  float sigma_floor = 0.02F;     ///< σ floor: road micro-roughness and map error, m
  float range_sigma = 0.03F;     ///< lidar range noise (1σ), m; projected onto the vertical by the ray's slope
  float angle_sigma_deg = 0.01F; ///< lidar angular noise/quantisation, degrees (grows with range)
  float tilt_sigma_deg = 0.02F;  ///< residual attitude error after registration, degrees
  float z_sigma = 0.015F;        ///< residual height error after registration, m
  float interpolated_sigma = 0.06F;  ///< extra σ on cells whose ground was filled in, m
  float max_threshold = 0.45F;   ///< cap on k·σ_eff, m (keeps 0.3 m+ obstacles detectable)
  float update_rate = 0.01F;     ///< p of the online update (eq. 11), per cell per frame
  float update_gate = 1.5F;      ///< only points within this many σ_eff update a cell
  bool frozen = false;           ///< true: the map is never updated online
  float max_variance = 0.0016F;  ///< cap on an updated cell's variance, m² (σ 4 cm); a rougher surveyed cell comes down to it at its first update
  /// Obstacle completion: a ground-labelled point more than this many σ_eff above the surface
  /// becomes non-ground when its cell or a neighbour holds an obstacle's body this frame: a point
  /// more than obstacle_margin above the threshold (the low part of a rock or a wheel sits next to
  /// its high part). Points just over the threshold do not count: they are as often the road's
  /// own noise tail, a patch left misaligned by registration, or dust. 0 disables it.
  float obstacle_k = 2.0F;
  float obstacle_margin = 0.1F;  ///< m
  /// Obstacle feet: a ground-labelled point more than foot_k·σ_eff above the surface becomes
  /// non-ground when a clearly non-ground point lies above it within foot_radius horizontally, at
  /// least foot_slope times its horizontal offset higher and at most foot_max_dz: the point is on
  /// a steep face (a rock's or a cone's lowest centimetres, a wheel's foot). The road under an
  /// overhang (a rock's bulge, a tyre) has obstacle points above it too but lies on the surface,
  /// hence foot_k. foot_radius 0 disables it. 0.85 from a sweep over 0.5-1.0 on the simulated
  /// drives, with the face test below (docs/daemon.md, "Measured"): lower finds more of the
  /// rocks' and cones' feet and misses more of the road under small rocks' bulges.
  float foot_k = 0.85F;
  float foot_radius = 0.15F;     ///< m (at most half a map cell); the footprint plus range noise
  float foot_slope = 1.0F;       ///< rise over run, 1 = 45°: steeper than a berm's dumped face
  /// How far above the point the obstacle point may be: foot_dz0 + its range × tan(foot_step_deg)
  /// (two of the M1's 0.2° lines), at most foot_max_dz. A face is hit line after line; a point
  /// farther up is not the face's next one (dust over the road, a body over a tyre).
  float foot_dz0 = 0.05F;        ///< m
  float foot_step_deg = 0.4F;
  float foot_max_dz = 0.5F;      ///< m
  /// The face must go on: over the obstacle point, another low non-ground point within
  /// foot_radius, at most the same line spacing higher. A lone point low over the road (a dust
  /// grain, spray) has none, and the road under it stays ground. false: any obstacle point will do.
  bool foot_face = true;
};

/// Why a frame (or part of it) was labelled by the fallback.
enum class FallbackReason : std::uint8_t {
  kNone = 0,
  kNoNav,               ///< no pose at the frame time
  kNavGap,              ///< the pose falls in a navigation dropout
  kNavQuality,          ///< fix below the configured minimum (e.g. not RTK)
  kNoMap,               ///< no map, or no map tile around the vehicle
  kLowCoverage,         ///< too few points fall on mapped cells
  kRegistrationFailed,  ///< registration failed a check
};
[[nodiscard]] const char* to_string(FallbackReason r) noexcept;

struct SegmenterConfig {
  bool deskew = true;            ///< each packet at its own pose (else the frame's reference pose)
  bool use_roi = true;           ///< ROI from map boundaries (else registration uses all ground)
  bool use_registration = true;  ///< both registration stages (see registration.stage1/2)
  bool use_fallback = true;      ///< map-free fallback where the map can't be used
  NavFix min_fix = NavFix::kRtkFloat;  ///< worse nav: fallback frame
  float min_coverage = 0.25F;    ///< fraction of valid points on mapped cells needed
  std::int64_t reference_offset_us = 50'000;  ///< deskew reference = frame stamp + this
  float registration_radius_no_roi = 50.0F;   ///< without ROI: ground samples within this, m
  /// A frame whose registration finds too few ground points to sample (the ROI shrinks to little
  /// at the map's end, or traffic hides the road) applies the last good correction when it is at
  /// most this old, instead of falling back: the nav's error drifts slowly. Rebuilt about the
  /// vehicle's new position and heading (attitude error in the vehicle's axes, position error in
  /// the map's). Not across a frame without a usable nav, nor when the height gate took the
  /// candidates (a nav jump). 0: always fall back.
  std::int64_t carry_correction_us = 2'000'000;
  /// When the last good correction (at most carry_correction_us old, so 0 there turns this off
  /// too; its totals within registration's sanity limits) turns by 0.5 degrees or shifts by
  /// 0.25 m horizontally or more, registration also runs from it, rebuilt about this frame's pose,
  /// and the better run wins (compared as below), if its total is within the sanity limits. The
  /// nav's error drifts slowly: a heading error too large for one
  /// frame's search from the nav (about 2-2.5 degrees) is followed as it grows, up to the limits,
  /// while the run from the nav keeps a scene that holds stage 2 poorly from walking the
  /// correction away. When the run from the nav itself moves 0.5 degrees or 0.25 m or more, it
  /// runs again from its own result (stage 1 at the nav's pose matched ground points displaced
  /// by the heading error, and leans to make up for it). Runs are compared by stage 2's fit times
  /// stage 1's RMS. On those frames only it costs one or two more registrations and passes over
  /// the points (registration's median 0.5-1 ms more on perturbed_nav's and switchback_dust's
  /// drives, its p99 4 -> 6-8 ms). false: only from the nav, once.
  bool warm_start = true;
  /// In a map-labelled frame, points on unmapped cells are labelled by the fallback when they are
  /// at least this fraction of the valid points; fewer are extrapolated from the map's edge (below)
  /// or stay unclassified (3). The fallback costs most of a whole frame's work (2-3 ms). Lower
  /// (0.02) labels more of a road running on past the survey's reach, which extrapolation covers
  /// only its first 14 m of, but more frames pay for it: on the four scenarios in-road R_TP +0.02
  /// to +0.06 point, R_FP +0.00 to +0.03 point; on the daemon's 120 s bench R_TP 99.91 -> 99.98 %
  /// and latency p99 9.96 / 9.73 -> 12.73 / 10.64 ms, over the 10 ms budget (docs/daemon.md).
  float fallback_min_uncovered = 0.05F;
  /// In such a frame the fallback segments out to the ring that holds this fraction of the
  /// points off the map (nearest first; its rings further out would cost most of a whole frame's
  /// work for a handful of far points); the farthest few are labelled like the few points off a
  /// mostly mapped frame (below). 1 = out to the farthest.
  float fallback_reach_quantile = 0.99F;
  /// In a frame with fewer points off the map, those that extrapolation (below) leaves
  /// unclassified are labelled by the fallback when they are at least this fraction of the valid
  /// points (a patch of road running on past the survey's reach). 0 (the default) leaves them
  /// unclassified: such a frame pays for extrapolation and the fallback both (3–6 ms more), and
  /// the drives that reach past their map do it often enough to take the daemon's p99 over its
  /// 10 ms budget (docs/daemon.md). For replay and where labels matter more than latency.
  float fallback_min_unlabelled = 0.0F;
  /// Points off the map below that fraction are judged against the nearest mapped ground within
  /// this distance (its plane extrapolated, with a wider threshold); else unclassified.
  float extrapolate_radius = 4.0F;
  /// Points off the map with no mapped ground within extrapolate_radius (the road ahead beyond
  /// the survey's reach): the ground surface is continued along the line of sight. From the
  /// point, walk towards the sensor up to this far to the first known cell; when it is ground
  /// (the map ends in road, not in a berm or a wall), the surface there is extended to the point
  /// with the slope measured along the same line over extrapolate_baseline. 0 disables it.
  float extrapolate_ray_max = 40.0F;
  float extrapolate_baseline = 10.0F;  ///< m behind the map's edge for the slope
  /// Height error of the continued surface per metre of extrapolation (a road's grade changes,
  /// the slope's estimate is noisy), 1σ; the threshold is capped at max_threshold both ways.
  float extrapolate_grade_sigma = 0.01F;
  /// Past extrapolation's reach the live scan carries the ground on (the road running on past
  /// the survey): per azimuth sector of this width seen from the sensor, the points in order of
  /// range. A line z(range) is fitted to the sector's ground points (the map's, extrapolation's
  /// or the partial fallback's, then those accepted here), each weighted by exp(-Δrange / continue_memory)
  /// so it follows a grade change; an unclassified off-map point within continue_tolerance +
  /// continue_grade_change × its distance from the last ground point above the line is ground,
  /// higher non-ground (with obstacle completion, as on the map), more than twice that below it
  /// (a drop, the far side of a crest) unclassified; where that tolerance passes max_threshold
  /// (a gap behind an occluder) the sector ends. Labelled points count as extrapolated. It runs
  /// after extrapolation (extrapolate_radius > 0). 0 disables it.
  float continue_sector_deg = 0.5F;
  float continue_tolerance = 0.12F;      ///< m: two points' noise and the road's roughness, 3σ (< max_threshold)
  float continue_grade_change = 0.02F;   ///< m per m of gap: the grade may change that much
  float continue_memory = 3.0F;          ///< m of range over which the line forgets a point
  /// Degrees either side within which a sector left without ground (behind an occluder, past a
  /// gap) takes its ground from the sectors beside it; 0: off.
  float continue_lateral_deg = 2.0F;
  /// Tiles prefetch_map() loads at most per call (between frames; ~1 ms each: two stay well within
  /// the daemon's 20 ms tick tolerance).
  std::size_t map_prefetch_tiles = 2;
  RoiConfig roi;
  RegistrationConfig registration;
  BackgroundConfig background;
  /// The map-free segmenter; sensor_height 0 means "the lidar's height in the rig".
  FallbackConfig fallback = [] {
    FallbackConfig f;
    f.sensor_height = 0.0F;
    return f;
  }();
};

/// Per-stage wall times, nanoseconds (zero without a clock). fallback: the points off the map,
/// whichever labelled them (the map-free segmenter, or the ground continued from the map's edge).
struct StageTimes {
  std::int64_t deskew = 0, map = 0, roi = 0, registration = 0, background = 0, fallback = 0,
               total = 0;
};

struct FrameReport {
  std::uint64_t sequence = 0;
  std::int64_t stamp_utc_us = 0;
  PoseStatus pose_status = PoseStatus::kEmpty;
  NavFix fix = NavFix::kNone;
  FallbackReason fallback = FallbackReason::kNone;  ///< whole-frame fallback reason
  RegistrationResult registration;
  RoiStats roi;
  MapUpdate map_update;
  std::uint32_t valid = 0, ground = 0, nonground = 0, unclassified = 0;
  std::uint32_t in_roi = 0;         ///< valid points flagged 0x80
  std::uint32_t uncovered = 0;      ///< valid points on unmapped cells
  std::uint32_t fallback_points = 0;  ///< points labelled by the fallback (0x40)
  std::uint32_t extrapolated = 0;   ///< points off the map labelled against extrapolated ground
  std::uint32_t cells_updated = 0;  ///< cells whose Gaussian the online update moved
  std::uint32_t completed = 0;      ///< ground-threshold points made non-ground as part of an obstacle (completion, feet)
  StageTimes times;
  Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();  ///< map ← vehicle at the reference time (registered)
};

/// Monotonic nanoseconds; injected so the core itself reads no clock.
using ClockFn = std::int64_t (*)() noexcept;

/// One instance per lidar stream. Not thread-safe. Allocates only in the constructor (and when
/// the map loads a tile); segment() allocates nothing.
class Segmenter {
 public:
  /// map may be null (every frame then falls back).
  Segmenter(const SegmenterConfig& config, const Rig& rig, PriorMap* map, ClockFn clock = nullptr);
  ~Segmenter();
  Segmenter(const Segmenter&) = delete;
  Segmenter& operator=(const Segmenter&) = delete;

  /// Labels frame into labels (labels.size() == frame.size(), DESIGN.md label byte). A point
  /// flagged valid whose coordinates are NaN, infinite or beyond ±10 km counts as invalid (0).
  FrameReport segment(const FrameView& frame, const PoseBuffer& poses, std::span<std::uint8_t> labels);

  /// Loads map tiles ahead of need, off the latency path: around the last frame's position, at
  /// most config().map_prefetch_tiles. The daemon calls it after publishing each frame and
  /// `pitseg run` after each frame (the same sequence, so their labels agree), so that segment()
  /// seldom has a tile to load. Allocates (new tiles). Without a map, or before any frame had a
  /// pose: nothing.
  MapUpdate prefetch_map();
  /// Every tile in range of (x, y), map frame: at start-up, at the first nav pose, so that the
  /// first frames neither wait for tiles nor fall back for want of them.
  MapUpdate prefetch_map_at(double x, double y);
  /// The same, at most `budget` tiles per call (call again while the result has pending > 0).
  MapUpdate prefetch_map_at(double x, double y, std::size_t budget);

  /// The last frame's ROI outline (vehicle heading frame, metres).
  [[nodiscard]] std::span<const Eigen::Vector2f> roi_polygon() const noexcept;
  [[nodiscard]] const SegmenterConfig& config() const noexcept { return config_; }

 private:
  struct Impl;
  SegmenterConfig config_;
  std::unique_ptr<Impl> impl_;
};

}  // namespace pitseg::core
