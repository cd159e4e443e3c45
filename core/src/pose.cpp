#include "pitseg/core/pose.hpp"

#include <algorithm>

namespace pitseg::core {

const char* to_string(NavFix f) noexcept {
  switch (f) {
    case NavFix::kNone: return "none";
    case NavFix::kDeadReckoning: return "dead-reckoning";
    case NavFix::kSingle: return "single";
    case NavFix::kDgps: return "dgps";
    case NavFix::kRtkFloat: return "rtk-float";
    case NavFix::kRtkFixed: return "rtk-fixed";
  }
  return "?";
}

const char* to_string(PoseStatus s) noexcept {
  switch (s) {
    case PoseStatus::kInterpolated: return "interpolated";
    case PoseStatus::kExtrapolated: return "extrapolated";
    case PoseStatus::kGap: return "gap";
    case PoseStatus::kOutOfRange: return "out-of-range";
    case PoseStatus::kEmpty: return "empty";
  }
  return "?";
}

Eigen::Isometry3d interpolate(const Eigen::Isometry3d& a, const Eigen::Isometry3d& b,
                              double t) noexcept {
  const Eigen::Quaterniond qa(a.rotation());
  const Eigen::Quaterniond qb(b.rotation());
  Eigen::Isometry3d out = Eigen::Isometry3d::Identity();
  out.linear() = qa.slerp(t, qb).toRotationMatrix();
  out.translation() = (1.0 - t) * a.translation() + t * b.translation();
  return out;
}

PoseBuffer::PoseBuffer(const PoseBufferConfig& config)
    : config_(config), ring_(std::max<std::size_t>(config.capacity, 2)) {}

const PoseSample& PoseBuffer::get(std::size_t i) const noexcept {
  return ring_[(head_ + i) % ring_.size()];
}
const PoseSample& PoseBuffer::oldest() const noexcept { return get(0); }
const PoseSample& PoseBuffer::newest() const noexcept { return get(size_ - 1); }

bool PoseBuffer::push(const PoseSample& s) noexcept {
  // A zero (or denormal) quaternion is finite but normalises to NaN.
  if (!s.usable || !s.position.allFinite() || !s.rotation.coeffs().allFinite() ||
      s.rotation.squaredNorm() < 1e-12) {
    ++rejected_unusable_;
    return false;
  }
  if (size_ > 0 && s.utc_us <= newest().utc_us) {
    ++rejected_order_;
    return false;
  }
  if (size_ == ring_.size()) {
    ring_[head_] = s;
    head_ = (head_ + 1) % ring_.size();
  } else {
    ring_[(head_ + size_) % ring_.size()] = s;
    ++size_;
  }
  PoseSample& stored = ring_[(head_ + size_ - 1) % ring_.size()];
  stored.rotation.normalize();
  return true;
}

namespace {

Eigen::Isometry3d to_iso(const PoseSample& s) {
  Eigen::Isometry3d t = Eigen::Isometry3d::Identity();
  t.linear() = s.rotation.toRotationMatrix();
  t.translation() = s.position;
  return t;
}

void copy_sigma(const PoseSample& s, PoseQuery& q) {
  q.fix = s.fix;
  q.sigma_xy = s.sigma_xy;
  q.sigma_z = s.sigma_z;
  q.sigma_att_deg = s.sigma_att_deg;
  q.sigma_yaw_deg = s.sigma_yaw_deg;
}

}  // namespace

// Constant velocity in position from `end`, orientation held (rates are not in every sample);
// `beyond` when t is more than max_extrapolation_us away.
PoseQuery PoseBuffer::extrapolate(const PoseSample& end, std::int64_t t, PoseStatus beyond) const noexcept {
  PoseQuery q;
  const std::int64_t span = t - end.utc_us;
  const std::int64_t abs_span = span < 0 ? -span : span;
  q.gap_us = abs_span;
  copy_sigma(end, q);
  q.pose = to_iso(end);
  if (abs_span > config_.max_extrapolation_us) {
    q.status = beyond;
    return q;
  }
  q.pose.translation() += end.velocity * (static_cast<double>(span) * 1e-6);
  const float grow = config_.extrapolation_sigma_per_s * static_cast<float>(abs_span) * 1e-6F;
  q.sigma_xy += grow;
  q.sigma_z += grow;
  q.status = abs_span == 0 ? PoseStatus::kInterpolated : PoseStatus::kExtrapolated;
  return q;
}

PoseQuery PoseBuffer::at(std::int64_t t) const noexcept {
  PoseQuery q;
  if (size_ == 0) return q;
  const PoseSample& first = oldest();
  const PoseSample& last = newest();
  if (t < first.utc_us || t > last.utc_us || size_ == 1) {
    const PoseSample& end = (t < first.utc_us) ? first : last;
    return extrapolate(end, t, PoseStatus::kOutOfRange);
  }
  // Binary search for the first sample with time >= t (ring indices are time-ordered).
  std::size_t lo = 0, hi = size_ - 1;
  while (lo < hi) {
    const std::size_t mid = (lo + hi) / 2;
    if (get(mid).utc_us < t) {
      lo = mid + 1;
    } else {
      hi = mid;
    }
  }
  const PoseSample& b = get(lo);
  if (b.utc_us == t || lo == 0) {
    q.pose = to_iso(b);
    copy_sigma(b, q);
    q.status = PoseStatus::kInterpolated;
    return q;
  }
  const PoseSample& a = get(lo - 1);
  const double dt_s = static_cast<double>(b.utc_us - a.utc_us) * 1e-6;
  if ((b.position - a.position).norm() > config_.max_speed_mps * dt_s + config_.max_jump_m) {
    // Not one trajectory: the older sample carried on, never a blend across the jump.
    q = extrapolate(a, t, PoseStatus::kGap);
    if (!q.ok()) q.gap_us = b.utc_us - a.utc_us;
    return q;
  }
  q.gap_us = b.utc_us - a.utc_us;
  const double w = static_cast<double>(t - a.utc_us) / static_cast<double>(q.gap_us);
  q.pose = interpolate(to_iso(a), to_iso(b), w);
  const PoseSample& worse = static_cast<int>(a.fix) <= static_cast<int>(b.fix) ? a : b;
  copy_sigma(worse, q);
  q.sigma_xy = std::max(a.sigma_xy, b.sigma_xy);
  q.sigma_z = std::max(a.sigma_z, b.sigma_z);
  q.sigma_att_deg = std::max(a.sigma_att_deg, b.sigma_att_deg);
  q.sigma_yaw_deg = std::max(a.sigma_yaw_deg, b.sigma_yaw_deg);
  q.status = q.gap_us > config_.max_gap_us ? PoseStatus::kGap : PoseStatus::kInterpolated;
  return q;
}

}  // namespace pitseg::core
