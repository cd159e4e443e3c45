#pragma once
/// @file
/// Map-free ground segmentation, the fallback of DESIGN.md "The method" step 5.
///
/// A concentric-zone, region-wise plane-fitting segmenter in the spirit of Patchwork/Patchwork++
/// (Lim et al. RA-L 2021; Lee et al. IROS 2022), written for this project. Outline:
///  1. Points are binned into patches of a concentric zone model (zones of rings x sectors whose
///     patches grow with range, so far-away sparse patches still hold enough points).
///  2. Rings are processed from the sensor outwards. In each patch the lowest points seed a plane;
///     steep seed planes are peeled off first (walls standing on the ground: region-wise vertical
///     plane fitting); the plane is then refined by a few weighted PCA fits on the points near it,
///     points above the plane weighing less than points below (the ground is the lowest surface,
///     so a fit does not tilt up a berm's toe or the foot of an object). A patch crossed by a
///     single scan line fixes its plane only along the line; it takes its tilt across the line
///     from the ground further in.
///  3. A patch is ground when its plane is upright enough, holds enough points, and continues the
///     ground already found further in along the same azimuth (or the sensor-height prior when
///     there is none): a plane that sits above that ground, extrapolated, by more than a step plus
///     a grade allowance over the gap is an object's top or a bench behind a wall, not ground.
///     This replaces Patchwork's fixed elevation thresholds and keeps ramps, crossfall and
///     downhill roads.
///  4. In a ground patch every point at most its band above the plane (or below it) is ground:
///     `ground_distance`, narrowed to `band_k` times the spread of the patch's own points about
///     the plane where they lie closer (a smooth road: the low part of a rock is not ground). Points in patches without a usable plane are judged against the nearest ground
///     further in, extrapolated to them.
/// There is no state between calls: every frame is segmented on its own (the fallback runs on
/// arbitrary, non-consecutive frames, so Patchwork++'s temporal adaptation is not used).

#include <cstddef>
#include <cstdint>
#include <limits>
#include <span>
#include <string>
#include <vector>

namespace pitseg::core {

/// One zone of the concentric zone model: `rings` rings of equal width between `min_range` and the
/// next zone's `min_range` (or `FallbackConfig::max_range`), each cut into `sectors` sectors.
struct FallbackZone {
  float min_range = 0.0F;       ///< inner edge of the zone, horizontal range from the sensor, m
  std::uint16_t rings = 1;      ///< rings in the zone
  std::uint16_t sectors = 16;   ///< sectors per ring (360° / sectors each)
};

/// Parameters of FallbackSegmenter. Every default is chosen from the physics of the problem (road
/// grades, lidar noise, kerb and berm sizes), not fitted to a data set; the same defaults are
/// checked on SemanticKITTI (HDL-64), RELLIS-3D (OS1-64) and synthetic RS-M1 haul roads in
/// tests/unit/core_fallback_test.cpp. Only sensor_height is per sensor.
struct FallbackConfig {
  float sensor_height = 1.73F;  ///< sensor origin above the ground beneath it, m (M1 on a truck: ~3.5)
  float max_range = 150.0F;     ///< points at or beyond this horizontal range are non-ground, m
  /// Concentric zones, inner edges increasing; the first edge is the minimum range (points nearer
  /// are the own vehicle and are labelled non-ground). Patchwork's layout, extended to 150 m:
  /// patches of about 4.9 x 2.9 m near the vehicle, 2.4 x 3.3 m at 12–22 m, 4.9 x 3.6 m at
  /// 22–41 m, 9.7 x 12 m at 41–80 m and 23 x 30 m beyond, so far, sparse patches still hold
  /// points from two scan lines.
  std::vector<FallbackZone> zones = {
      {2.7F, 2, 16}, {12.4F, 4, 32}, {22.0F, 4, 54}, {41.4F, 4, 32}, {80.0F, 3, 24}};

  std::uint32_t min_patch_points = 10;  ///< fewer points (or plane inliers) and a patch has no plane
  std::uint32_t seed_count = 20;    ///< lowest points whose mean height starts the seed search
  float seed_margin = 0.25F;        ///< seeds: at most this far above that mean, m
  std::uint32_t plane_iterations = 3;  ///< PCA refinements of the ground plane per patch
  /// Plane fits use at most about this many points of a patch, evenly strided (a denser patch
  /// gives no better plane, only a slower one); every point is still labelled.
  std::uint32_t max_fit_points = 256;
  /// Points at most this far above a patch's ground plane (or anywhere below it) are ground, m.
  /// Road roughness (ruts, gravel) plus a few sigma of lidar range noise.
  float ground_distance = 0.15F;
  /// Extra allowance per metre of range (beam-angle noise grows with range; taken at the middle
  /// of each ring), m/m.
  float ground_distance_per_m = 0.001F;
  /// A ground patch whose own points lie closer to its plane takes a narrower band: band_k times
  /// their spread about it (RMS, the fit's weights), at least ground_distance_min and at most the
  /// band above. A smooth road then keeps the low part of a rock or a cone standing on it out of
  /// the ground; rough terrain keeps the full band. 0 = the fixed band everywhere (Patchwork).
  float band_k = 4.0F;
  /// The narrowest band, m: three times the M1's and HDL-64's few-centimetre range noise.
  float ground_distance_min = 0.06F;

  /// A ground plane may tilt at most this much from horizontal, degrees: twice the steepest road
  /// (a 10 % ramp, 5.7°, plus crossfall and levelling error). Berm faces (33–40°) and walls fail,
  /// and so does a patch whose plane a berm's toe tilts up from the road beside it: its points
  /// are then judged against the ground further in. (25° labelled the toes of berms ground: on
  /// the four simulated mines' map-free runs all points R_FP 3.4–4.1 → 2.7–3.5 %, road R_TP
  /// +0.01–0.03 point; SemanticKITTI and RELLIS samples within 0.06 point of F1.)
  float max_ground_slope_deg = 15.0F;
  /// Seed planes steeper than this are vertical structure (walls, trunks, truck sides), degrees.
  float vertical_slope_deg = 60.0F;
  float vertical_distance = 0.1F;  ///< points this close to a vertical seed plane are non-ground, m
  std::uint32_t vertical_iterations = 3;  ///< vertical planes peeled off per patch at most

  /// Largest height step between neighbouring ground surfaces (kerbs, road edges), m.
  float max_step = 0.3F;
  /// Largest ground slope change to allow per metre of gap between a patch and the ground found
  /// further in (10 % road grade plus levelling error), m/m. Also bounds the slope used to
  /// extrapolate that ground across empty patches: a ground plane steeper than this is not
  /// continued at all (taken as level).
  float max_grade = 0.15F;
  /// Points in a patch without a usable plane are ground when at most ground_distance above the
  /// neighbouring ground extrapolated to them, if that ground is at most this far away, m.
  float max_extrapolation = 10.0F;

  /// All problems with this configuration, one message each; empty when it is usable.
  [[nodiscard]] std::vector<std::string> validate() const;
};

/// What happened in one call of FallbackSegmenter::segment(). Timings are measured by callers.
struct FallbackReport {
  bool input_ok = true;          ///< false: span sizes differ or exceed max_points; nothing written
  std::uint32_t ground = 0;      ///< points labelled 1
  std::uint32_t nonground = 0;   ///< points labelled 2
  std::uint32_t invalid = 0;     ///< points labelled 0 (valid == 0, or non-finite coordinates)
  std::uint32_t nonfinite = 0;   ///< of those: valid points with a NaN or infinite coordinate
  std::uint32_t out_of_range = 0;  ///< valid points nearer than the first zone or beyond max_range
  std::uint32_t patches_occupied = 0;   ///< patches with at least one point
  std::uint32_t patches_ground = 0;     ///< patches accepted as ground
  std::uint32_t patches_sparse = 0;     ///< too few points or plane inliers for a plane
  std::uint32_t patches_steep = 0;      ///< rejected: plane steeper than max_ground_slope_deg
  std::uint32_t patches_elevated = 0;   ///< rejected: starts above the inner ground by too much
  std::uint32_t vertical_planes = 0;    ///< vertical seed planes peeled off (R-VPF)
  std::uint32_t extrapolated_ground = 0;  ///< ground points found in patches without a plane
  std::uint32_t beyond_limit = 0;  ///< valid points in range but beyond the call's range_limit (label 0)
};

/// Map-free ground / non-ground segmentation of one frame. See the file comment for the method.
/// Deterministic; keeps no state between calls. Not thread-safe (one instance per thread: it owns
/// scratch buffers).
class FallbackSegmenter {
 public:
  /// Allocates all scratch memory for frames of up to `max_points` points. Throws
  /// std::invalid_argument listing every problem when `config.validate()` is not empty.
  explicit FallbackSegmenter(const FallbackConfig& config = {}, std::size_t max_points = 157'500);

  /// Segments one frame. Points are in a level frame with its origin at the sensor, metres: +z up
  /// (against gravity), ground expected near z = -sensor_height under the sensor; x/y azimuth is
  /// arbitrary (360° spinning and forward-looking sensors alike). All spans have the same size
  /// (<= max_points). For each point i: valid[i] == 0 gives labels[i] = 0 and the point is not
  /// used; a valid point with a NaN or infinite coordinate is treated as invalid (label 0, counted
  /// in `nonfinite`); every other point gets 1 (ground) or 2 (non-ground). Only the class is
  /// written: the caller adds the 0x40 fallback flag. Size mismatch: nothing is written and
  /// `input_ok` is false. Allocates: no. Not thread-safe.
  ///
  /// `range_limit` (horizontal, m) segments only the rings up to the one that holds it: points
  /// beyond that ring's outer edge (and nearer than max_range) get 0 and are counted in
  /// `beyond_limit`. Every nearer point gets exactly the label of a call without the limit: a
  /// patch is judged against the rings inside it and its own ring only. For callers that need
  /// the labels of near points alone (a frame only partly off the map), at a fraction of the work.
  FallbackReport segment(std::span<const float> x, std::span<const float> y,
                         std::span<const float> z, std::span<const std::uint8_t> valid,
                         std::span<std::uint8_t> labels,
                         float range_limit = std::numeric_limits<float>::infinity());

  /// The outer edge of the ring segment() reaches with `range_limit` (max_range at most), m.
  [[nodiscard]] float reach(float range_limit) const noexcept;

  [[nodiscard]] const FallbackConfig& config() const noexcept { return config_; }
  [[nodiscard]] std::size_t max_points() const noexcept { return max_points_; }

 private:
  struct Ring {
    float inner = 0.0F;         // m
    float outer = 0.0F;         // m
    float band = 0.0F;          // ground_distance at the ring's middle, m
    std::uint32_t first_patch = 0;
    std::uint32_t sectors = 0;
  };
  enum class PatchStatus : std::uint8_t { kEmpty, kSparse, kSteep, kElevated, kGround };
  struct Patch {
    float nx = 0.0F, ny = 0.0F, nz = 1.0F, d = 0.0F;  // ground plane n.p + d = 0, nz > 0
    float cx = 0.0F, cy = 0.0F, cz = 0.0F, cr = 0.0F;  // inlier centroid and its range
    float az_center = 0.0F;                            // sector centre azimuth, rad
    bool tilt_known = false;  // inliers span two directions: the plane's tilt is measured
    float band = 0.0F;        // a ground patch's points at most this far above the plane are ground
    PatchStatus status = PatchStatus::kEmpty;
  };
  // Height of the ground expected at a point from a reference, and the horizontal distance it was
  // extrapolated over.
  struct Prediction {
    float z = 0.0F;
    float gap = 0.0F;
  };
  // The ground surface a patch is compared with: an accepted plane further in along the same
  // azimuth, or the sensor-height prior (plane == nullptr, outer == 0).
  struct Reference {
    const Patch* plane = nullptr;
    float outer = 0.0F;  // outer edge of the reference patch's ring, m
  };

  void fit_patch(std::uint32_t ring, std::uint32_t sector, FallbackReport& report);
  [[nodiscard]] Reference find_reference(std::uint32_t ring, float azimuth) const;
  [[nodiscard]] Prediction predict(const Reference& ref, float x, float y, float r) const noexcept;
  [[nodiscard]] float carried(const Patch& q, float x, float y) const noexcept;
  [[nodiscard]] float beside(const Patch& q, float x, float y) const noexcept;
  [[nodiscard]] float within_grade(float rise, float run) const noexcept;

  FallbackConfig config_;
  std::size_t max_points_;
  std::vector<Ring> rings_;
  std::vector<std::uint16_t> ring_lut_;         // range bin -> first candidate ring
  std::uint32_t num_patches_ = 0;
  float min_range_ = 0.0F;
  float cos_max_slope_ = 0.0F;
  float cos_vertical_ = 0.0F;

  // Per-frame scratch, sized in the constructor.
  std::vector<std::uint32_t> point_patch_;   // patch of each input point (kNoPatch: not binned)
  std::vector<std::uint32_t> patch_start_;   // num_patches + 1 offsets into the patch-ordered arrays
  std::vector<std::uint32_t> patch_fill_;    // scatter cursor per patch
  std::vector<std::uint32_t> order_;         // input index of each patch-ordered point
  std::vector<float> px_, py_, pz_;          // patch-ordered coordinates
  std::vector<float> pr_;                    // patch-ordered horizontal range
  std::vector<float> point_r_;               // horizontal range of each input point
  std::vector<std::uint8_t> flags_;          // patch-ordered per-point state
  std::vector<float> weight_;                // patch-ordered fit eligibility (0 or 1)
  std::vector<float> zsort_;                 // scratch for seed selection
  std::vector<Patch> patches_;
};

}  // namespace pitseg::core
