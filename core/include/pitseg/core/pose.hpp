#pragma once
/// @file
/// Timed vehicle poses in the map frame and the buffer that interpolates them
/// (DESIGN.md "Frames of reference", "Time").

#include <Eigen/Geometry>
#include <cstdint>
#include <vector>

namespace pitseg::core {

/// GNSS solution quality of a navigation sample, best last.
enum class NavFix : std::uint8_t {
  kNone = 0,           ///< no position: never trusted
  kDeadReckoning = 1,  ///< INS only, GNSS lost
  kSingle = 2,         ///< single point (metres)
  kDgps = 3,           ///< pseudorange differential
  kRtkFloat = 4,       ///< decimetres
  kRtkFixed = 5,       ///< centimetres
};
[[nodiscard]] const char* to_string(NavFix f) noexcept;

/// One navigation epoch turned into a vehicle pose: map (ENU) ← vehicle (FLU, origin on the
/// ground under the rear axle).
struct PoseSample {
  std::int64_t utc_us = 0;                 ///< measurement time, µs since the Unix epoch (UTC)
  Eigen::Vector3d position = Eigen::Vector3d::Zero();  ///< vehicle origin in the map, metres
  Eigen::Quaterniond rotation = Eigen::Quaterniond::Identity();  ///< map ← vehicle
  Eigen::Vector3d velocity = Eigen::Vector3d::Zero();  ///< map frame, m/s (zero when unknown)
  NavFix fix = NavFix::kNone;
  bool usable = false;       ///< false: the sample must not be used for a pose (no fix, bad data)
  float sigma_xy = 10.0F;    ///< horizontal position σ, metres
  float sigma_z = 10.0F;     ///< vertical position σ, metres
  float sigma_att_deg = 5.0F;  ///< roll/pitch σ, degrees
  float sigma_yaw_deg = 5.0F;  ///< heading σ, degrees
};

/// How a pose was obtained.
enum class PoseStatus : std::uint8_t {
  kInterpolated,  ///< between two usable samples no further apart than max_gap_us
  kExtrapolated,  ///< past the newest (or before the oldest) sample within max_extrapolation_us
  kGap,           ///< between two samples further apart than max_gap_us (or a position jump): not trusted
  kOutOfRange,    ///< too far outside the buffer
  kEmpty,         ///< no usable sample
};
[[nodiscard]] const char* to_string(PoseStatus s) noexcept;

/// Answer of PoseBuffer::at().
struct PoseQuery {
  Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();  ///< map ← vehicle
  PoseStatus status = PoseStatus::kEmpty;
  NavFix fix = NavFix::kNone;    ///< the worse fix of the samples used
  float sigma_xy = 10.0F;        ///< grows with extrapolation time
  float sigma_z = 10.0F;
  float sigma_att_deg = 5.0F;
  float sigma_yaw_deg = 5.0F;
  std::int64_t gap_us = 0;       ///< spacing of the bracketing samples (or extrapolation span)
  [[nodiscard]] bool ok() const noexcept {
    return status == PoseStatus::kInterpolated || status == PoseStatus::kExtrapolated;
  }
};

struct PoseBufferConfig {
  std::size_t capacity = 4096;               ///< samples kept (200 s at 20 Hz)
  std::int64_t max_gap_us = 250'000;         ///< larger spacing is a gap (nav dropout)
  std::int64_t max_extrapolation_us = 150'000;  ///< how far past the ends a pose is given
  float extrapolation_sigma_per_s = 0.5F;    ///< σ growth (m/s) while extrapolating
  /// Two consecutive samples further apart than max_speed_mps · Δt + max_jump_m are not one
  /// trajectory (a position reset, a recording played in a loop): poses between them are never a
  /// blend of the two; they are the older sample carried on (extrapolated, within
  /// max_extrapolation_us), else a gap. A haul truck does 17 m/s; an RTK fix settling, a metre.
  double max_speed_mps = 50.0;
  double max_jump_m = 5.0;
};

/// Ring buffer of usable pose samples ordered by time. push() and at() never allocate.
/// Not thread-safe.
class PoseBuffer {
 public:
  explicit PoseBuffer(const PoseBufferConfig& config = {});

  /// Adds a sample. Unusable samples, and samples not newer than the newest, are counted and
  /// dropped (returns false). The oldest sample is overwritten when full.
  bool push(const PoseSample& s) noexcept;
  /// Pose at time t: slerp/lerp between the bracketing samples, bounded constant-velocity
  /// extrapolation beyond the ends.
  [[nodiscard]] PoseQuery at(std::int64_t utc_us) const noexcept;

  [[nodiscard]] std::size_t size() const noexcept { return size_; }
  [[nodiscard]] bool empty() const noexcept { return size_ == 0; }
  [[nodiscard]] const PoseSample& oldest() const noexcept;
  [[nodiscard]] const PoseSample& newest() const noexcept;
  void clear() noexcept { size_ = 0; head_ = 0; }

  [[nodiscard]] std::uint64_t rejected_unusable() const noexcept { return rejected_unusable_; }
  [[nodiscard]] std::uint64_t rejected_order() const noexcept { return rejected_order_; }
  [[nodiscard]] const PoseBufferConfig& config() const noexcept { return config_; }

 private:
  [[nodiscard]] const PoseSample& get(std::size_t i) const noexcept;  // 0 = oldest
  [[nodiscard]] PoseQuery extrapolate(const PoseSample& end, std::int64_t t,
                                      PoseStatus beyond) const noexcept;
  PoseBufferConfig config_;
  std::vector<PoseSample> ring_;
  std::size_t head_ = 0;  // index of the oldest
  std::size_t size_ = 0;
  std::uint64_t rejected_unusable_ = 0;
  std::uint64_t rejected_order_ = 0;
};

/// Interpolates two poses (t in [0, 1]): linear in position, slerp in rotation.
[[nodiscard]] Eigen::Isometry3d interpolate(const Eigen::Isometry3d& a, const Eigen::Isometry3d& b,
                                            double t) noexcept;

}  // namespace pitseg::core
