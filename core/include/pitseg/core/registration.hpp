#pragma once
/// @file
/// Registration of the live scan to the prior map (paper §2.3).
/// Stage 1: Levenberg–Marquardt over [tz, roll, pitch] fitting live ground points inside the
/// shrunk ROI to the map's ground surface, with a redescending robust loss so obstacles on the
/// road do not pull it. Stage 2: distribution-to-distribution (paper eq. 5) over [tx, ty, yaw] on
/// the boundary cells of largest live height variance and their 8 neighbours, each cell pair's
/// Mahalanobis distance under a redescending loss (Geman–McClure, scale from the pairs' median)
/// so that structure the map holds elsewhere than the scan sees it does not pull it.
/// Both stages work on points already in the map frame (after the prior pose) and return a
/// correction to apply to them.

#include <Eigen/Geometry>
#include <cstdint>
#include <limits>
#include <span>
#include <vector>

#include "pitseg/core/map/prior_map.hpp"

namespace pitseg::core {

struct RegistrationConfig {
  bool stage1 = true;                   ///< [tz, roll, pitch] to the ground surface
  bool stage2 = true;                   ///< [tx, ty, yaw] on boundary structure
  // Stage 1.
  std::size_t max_points = 1000;        ///< ground samples used (stratified by range)
  float initial_gate = 2.0F;            ///< |z - z0| beyond this is never a ground sample, m
  float min_scale = 0.02F;              ///< floor of the robust scale (MAD-based), m
  int max_iterations = 8;               ///< LM iterations
  float convergence = 1e-4F;            ///< stop when the step is below this (m / rad)
  std::size_t min_points = 80;          ///< fewer samples/inliers: stage 1 fails
  float min_inlier_fraction = 0.25F;
  float max_tz = 1.5F;                  ///< sanity limits of the correction
  float max_tilt_deg = 4.0F;
  // Stage 2.
  std::size_t top_cells = 48;           ///< boundary cells of largest live height variance kept
  std::size_t min_cell_points = 4;      ///< live points needed in a cell to use it
  std::size_t min_cells = 12;           ///< fewer usable cells: stage 2 skipped (no structure)
  int outer_iterations = 5;             ///< re-association rounds
  int inner_iterations = 10;            ///< Gauss–Newton steps per round
  float max_txy = 2.0F;                 ///< sanity limits, m
  float max_yaw_deg = 3.0F;
  float prior_sigma_xy = 0.5F;          ///< weak prior on [tx, ty] (degenerate straight roads), m
  float prior_sigma_yaw_deg = 1.0F;
  /// A warm-started frame (SegmenterConfig::warm_start): how far the correction may move in one
  /// frame period (1σ of a random walk). The nav's error drifts, so a stage 2 poorly held by the
  /// scene (few boundary cells at a map's end) does not swing from its start; a bias coming in
  /// over a second, or a heading error growing by 1°/s, is still followed.
  float step_sigma_xy = 0.1F;           ///< m per frame
  float step_sigma_yaw_deg = 0.1F;      ///< degrees per frame
  float covariance_floor = 0.0004F;     ///< added to each cell covariance diagonal, m² (keeps planar cells anisotropic)
  std::size_t max_boundary_cells = 4096;
  std::size_t max_candidates = 40'000;  ///< live points kept for stage 2
  std::size_t max_scan_points = 24'000; ///< valid points examined for stage 2 (strided)
};

enum class RegistrationStatus : std::uint8_t {
  kOff,        ///< both stages disabled
  kOk,         ///< stage 1 converged (stage 2 ok or skipped)
  kFailed,     ///< stage 1 failed a check: the frame must fall back
};
[[nodiscard]] const char* to_string(RegistrationStatus s) noexcept;

struct RegistrationResult {
  RegistrationStatus status = RegistrationStatus::kOff;
  const char* reason = "";       ///< why it failed / why stage 2 was skipped
  bool stage1_ok = false;
  bool stage2_ok = false;
  /// Failed for want of evidence (too few ground points to sample), not against it.
  bool starved = false;
  /// The segmenter applied its last good correction instead (a starved frame soon after one).
  bool carried = false;
  /// The run from the last good correction won (SegmenterConfig::warm_start): the figures below
  /// and `correction` are the totals (that start and this frame's increment composed); the fit
  /// figures are the winning run's.
  bool warm = false;
  /// The run from the nav moved far (SegmenterConfig::warm_start: 0.5 degrees or 0.25 m), and the
  /// run again from its result fitted better and won: the figures are the totals.
  bool refined = false;
  float tz = 0, roll_deg = 0, pitch_deg = 0;   ///< stage 1 (heading frame about the pivot)
  float tx = 0, ty = 0, yaw_deg = 0;           ///< stage 2 (map frame)
  std::uint32_t samples = 0, inliers = 0;      ///< stage 1
  float rms = 0;                 ///< stage 1 fitness: inlier RMS residual to the map ground, m
  float scale = 0;               ///< robust scale of the final stage-1 residuals, m
  int iterations1 = 0, iterations2 = 0;
  std::uint32_t cells = 0;       ///< stage 2 cell pairs used
  /// Stage 2's fit at its result: the pairs' robust loss at a fixed scale, without the priors,
  /// per pair weight (lower is better; infinite when stage 2 did not get as far as its pairs).
  float fit = std::numeric_limits<float>::infinity();
  float cost_before = 0, cost_after = 0;  ///< stage 2 robust cost per pair weight, at the prior pose (first round's loss scale) and at the result (last round's)
  Eigen::Isometry3d correction = Eigen::Isometry3d::Identity();  ///< map ← map (apply to points)
};

/// Live points in the map frame (after the prior pose), structure of arrays.
struct MapPoints {
  std::span<const float> x, y, z;
};

/// Not thread-safe (scratch state). Allocates in the constructor only.
class Registration {
 public:
  explicit Registration(const RegistrationConfig& config = {});

  /// Runs the enabled stages. ground_candidates: indices of valid points inside the ROI shrunk by
  /// 1.5 m over map ground cells; boundary: the map boundary points near the vehicle;
  /// pivot/yaw: vehicle position and heading (map frame) used as the rotation centre.
  /// prior_xy_yaw: a correction [tx, ty, yaw (rad)] already applied to the points (a warm start
  /// from an earlier frame's): stage 2's weak prior then pulls the total, not the increment, to
  /// zero. step_frames > 0: that start is this many frame periods old, and stage 2's increment
  /// from it has the step prior (step_sigma_xy, step_sigma_yaw_deg, their variances times it).
  RegistrationResult run(const MapPoints& pts, std::span<const std::uint32_t> ground_candidates,
                         std::span<const std::uint32_t> all_valid, std::span<const BoundaryPoint> boundary,
                         const PriorMap& map, const Eigen::Vector3d& pivot, double yaw,
                         const Eigen::Vector3d& prior_xy_yaw = Eigen::Vector3d::Zero(),
                         double step_frames = 0.0) noexcept;

  [[nodiscard]] const RegistrationConfig& config() const noexcept { return config_; }

 private:
  bool stage1(const MapPoints& pts, std::span<const std::uint32_t> cand, const PriorMap& map,
              const Eigen::Vector3d& pivot, double yaw, RegistrationResult& r) noexcept;
  void stage2(const MapPoints& pts, std::span<const std::uint32_t> all_valid,
              std::span<const BoundaryPoint> boundary, const PriorMap& map,
              const Eigen::Vector3d& pivot, const Eigen::Vector3d& prior_xy_yaw,
              double step_frames, RegistrationResult& r) noexcept;

  struct CellStats {
    std::int64_t key = 0;  // packed cell coordinates
    std::uint32_t grid = 0;  // its entry in grid_
    bool used = false;
    bool boundary = false;
    bool selected = false;
    std::uint32_t n = 0;
    double sx = 0, sy = 0, sz = 0, sxx = 0, sxy = 0, sxz = 0, syy = 0, syz = 0, szz = 0;
  };
  CellStats* find_or_add(std::int64_t key) noexcept;
  [[gnu::always_inline]] inline CellStats* find(std::int64_t key) noexcept;
  void clear_cells() noexcept;

  RegistrationConfig config_;
  std::vector<std::uint32_t> samples_;
  std::vector<float> residuals_, abs_dev_, lx_, ly_;
  // Stage 2's cells: a dense grid of indices around the vehicle (direct look-up, no hashing,
  // 1 MB) into the cells in use, stored densely in insertion order.
  std::vector<std::int32_t> grid_;  // kGridSide², -1: no cell
  std::int64_t gx0_ = 0, gy0_ = 0;  // global cell index of grid_ (0, 0)
  std::vector<CellStats> cells_;    // capacity fixed in the constructor
  std::size_t ncells_ = 0;
  // Stage 2's live points (of the strided scan) that landed in a cell, their coordinates.
  std::vector<float> cand_x_, cand_y_, cand_z_;
  std::size_t ncand_ = 0;
  std::vector<std::uint32_t> selected_;  // indices into cells_ of the cells paired with the map, ascending
  struct Pair {
    Eigen::Vector3d mu_s, mu_g;
    Eigen::Matrix3d c_s, c_g;
    double n;
  };
  std::vector<Pair> pairs_;
  std::vector<double> pair_q_;  // a pair's squared Mahalanobis distance (the loss scale's median)
  std::vector<std::int64_t> boundary_keys_;
  std::vector<std::uint8_t> coarse_;  // boundary-neighbourhood occupancy, 8-cell blocks
  Eigen::Vector3d prior_ = Eigen::Vector3d::Zero();  // the total before the current round: the start's and this run's estimate
};

}  // namespace pitseg::core
