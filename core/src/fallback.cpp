#include "pitseg/core/fallback.hpp"

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>
#include <stdexcept>

namespace pitseg::core {

namespace {

constexpr std::uint32_t kNoPatch = std::numeric_limits<std::uint32_t>::max();
constexpr float kTwoPi = 2.0F * std::numbers::pi_v<float>;
constexpr std::size_t kMaxPatches = 1U << 16U;
constexpr float kRingLutPerMetre = 10.0F;  // resolution of the range -> ring table
constexpr float kNoGround = std::numeric_limits<float>::infinity();  // no ground to compare with
// A plane's normal is determined when its points spread at least this many times more
// (variance) along the plane's second direction than along the normal.
constexpr double kMinSpreadRatio2 = 10.0;
// A plane's tilt across its principal direction is measured when its points spread that way,
// horizontally, by at least this much (standard deviation), m. Points of one scan line on the
// ground spread only by range noise and the arc's sagitta (centimetres); two lines are metres
// apart.
constexpr double kMinAcrossSpread = 0.08;

// Per-point state in the patch-ordered arrays.
constexpr std::uint8_t kVertical = 1U;  // on a vertical plane peeled off by R-VPF

// atan2 in [0, 2*pi) to ~1e-5 rad; std::atan2 is a large share of the per-point cost.
float azimuth(float y, float x) noexcept {
  const float ax = std::fabs(x);
  const float ay = std::fabs(y);
  const float mx = std::max(ax, ay);
  if (mx == 0.0F) return 0.0F;
  const float a = std::min(ax, ay) / mx;
  const float s = a * a;
  float r = ((-0.0464964749F * s + 0.15931422F) * s - 0.327622764F) * s * a + a;
  if (ay > ax) r = 0.5F * std::numbers::pi_v<float> - r;
  if (x < 0.0F) r = std::numbers::pi_v<float> - r;
  if (y < 0.0F) r = kTwoPi - r;
  return r >= kTwoPi ? 0.0F : r;
}

std::uint32_t sector_of(float az, std::uint32_t sectors) noexcept {
  const auto s = static_cast<std::uint32_t>(az * (static_cast<float>(sectors) / kTwoPi));
  return std::min(s, sectors - 1U);
}

// Result of a least-squares plane fit.
struct Fit {
  float nx = 0.0F, ny = 0.0F, nz = 1.0F, d = 0.0F;
  float cx = 0.0F, cy = 0.0F, cz = 0.0F;  // centroid
  float ux = 1.0F, uy = 0.0F, uz = 0.0F;  // principal direction
  std::uint32_t count = 0;
  bool determined = false;  // the normal is determined (the points are not a line)
  bool tilt_known = false;  // the tilt across the principal direction is measured (not one line)
};

// Weighted first and second moments about an origin near the points (the patch's first point),
// accumulated in single precision in a single pass.
struct Moments {
  float sw = 0, sx = 0, sy = 0, sz = 0, sxx = 0, sxy = 0, sxz = 0, syy = 0, syz = 0, szz = 0;
  std::uint32_t n = 0;
  void add(float dx, float dy, float dz, float w) noexcept {
    const float wx = w * dx, wy = w * dy, wz = w * dz;
    sw += w;
    sx += wx;
    sy += wy;
    sz += wz;
    sxx += wx * dx;
    sxy += wx * dy;
    sxz += wx * dz;
    syy += wy * dy;
    syz += wy * dz;
    szz += wz * dz;
    ++n;
  }
};

// A point's weight in the ground plane's refits, dist above (< 0: below) the last plane: points
// above weigh less the higher they are (biweight, zero at the band's edge), points below fully.
inline float refit_weight(float dist, float inv_band) noexcept {
  const float q = std::max(dist, 0.0F) * inv_band;
  const float b = 1.0F - q * q;
  return b * b;
}

// Weighted least-squares plane from moments about (ox, oy, oz): the normal is the eigenvector of
// the smallest covariance eigenvalue, oriented up.
Fit fit_plane(const Moments& m, float ox, float oy, float oz) noexcept {
  Fit f;
  f.count = m.n;
  const double sw = static_cast<double>(m.sw);
  if (f.count < 3 || !(sw > 0.0)) return f;
  const double inv = 1.0 / sw;
  const double mx = static_cast<double>(m.sx) * inv;
  const double my = static_cast<double>(m.sy) * inv;
  const double mz = static_cast<double>(m.sz) * inv;
  Eigen::Matrix3d c;
  c(0, 0) = static_cast<double>(m.sxx) * inv - mx * mx;
  c(0, 1) = static_cast<double>(m.sxy) * inv - mx * my;
  c(0, 2) = static_cast<double>(m.sxz) * inv - mx * mz;
  c(1, 1) = static_cast<double>(m.syy) * inv - my * my;
  c(1, 2) = static_cast<double>(m.syz) * inv - my * mz;
  c(2, 2) = static_cast<double>(m.szz) * inv - mz * mz;
  c(1, 0) = c(0, 1);
  c(2, 0) = c(0, 2);
  c(2, 1) = c(1, 2);
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> es;
  es.computeDirect(c);
  Eigen::Vector3d n = es.eigenvectors().col(0);
  if (!n.allFinite() || n.norm() < 0.5) {
    f.count = 0;
    return f;
  }
  n.normalize();
  if (n.z() < 0.0) n = -n;
  const double cx = mx + static_cast<double>(ox);
  const double cy = my + static_cast<double>(oy);
  const double cz = mz + static_cast<double>(oz);
  f.nx = static_cast<float>(n.x());
  f.ny = static_cast<float>(n.y());
  f.nz = static_cast<float>(n.z());
  f.d = static_cast<float>(-(n.x() * cx + n.y() * cy + n.z() * cz));
  f.cx = static_cast<float>(cx);
  f.cy = static_cast<float>(cy);
  f.cz = static_cast<float>(cz);
  const Eigen::Vector3d u = es.eigenvectors().col(2);
  f.ux = static_cast<float>(u.x());
  f.uy = static_cast<float>(u.y());
  f.uz = static_cast<float>(u.z());
  f.determined = es.eigenvalues()(1) >= kMinSpreadRatio2 * es.eigenvalues()(0);
  // Spread across the principal direction, horizontally: metres for two scan lines.
  const double uxy = std::hypot(u.x(), u.y());
  double across = 0.0;
  if (uxy > 1e-6) {
    const Eigen::Vector3d v(-u.y() / uxy, u.x() / uxy, 0.0);
    across = v.dot(c * v);
  }
  f.tilt_known = f.determined && across >= kMinAcrossSpread * kMinAcrossSpread;
  return f;
}

bool finite3(float x, float y, float z) noexcept {
  return std::isfinite(x) && std::isfinite(y) && std::isfinite(z);
}

}  // namespace

std::vector<std::string> FallbackConfig::validate() const {
  std::vector<std::string> e;
  auto positive = [&e](float v, const char* name) {
    if (!(v > 0.0F) || !std::isfinite(v)) e.push_back(std::string(name) + " must be > 0");
  };
  auto non_negative = [&e](float v, const char* name) {
    if (!(v >= 0.0F) || !std::isfinite(v)) e.push_back(std::string(name) + " must be >= 0");
  };
  positive(sensor_height, "sensor_height");
  positive(max_range, "max_range");
  if (max_range > 1000.0F) e.emplace_back("max_range must be <= 1000 m");
  positive(ground_distance, "ground_distance");
  non_negative(ground_distance_per_m, "ground_distance_per_m");
  non_negative(band_k, "band_k");
  positive(ground_distance_min, "ground_distance_min");
  if (ground_distance_min > ground_distance) e.emplace_back("ground_distance_min must be <= ground_distance");
  positive(seed_margin, "seed_margin");
  positive(vertical_distance, "vertical_distance");
  non_negative(max_step, "max_step");
  non_negative(max_grade, "max_grade");
  non_negative(max_extrapolation, "max_extrapolation");
  if (!(max_ground_slope_deg > 0.0F && max_ground_slope_deg < 90.0F)) {
    e.emplace_back("max_ground_slope_deg must be in (0, 90)");
  }
  if (!(vertical_slope_deg > 0.0F && vertical_slope_deg < 90.0F)) {
    e.emplace_back("vertical_slope_deg must be in (0, 90)");
  }
  if (min_patch_points < 3) e.emplace_back("min_patch_points must be >= 3");
  if (seed_count < 1) e.emplace_back("seed_count must be >= 1");
  if (plane_iterations < 1) e.emplace_back("plane_iterations must be >= 1");
  if (max_fit_points < 3) e.emplace_back("max_fit_points must be >= 3");
  if (zones.empty()) e.emplace_back("zones must not be empty");
  std::size_t patches = 0;
  for (std::size_t i = 0; i < zones.size(); ++i) {
    const FallbackZone& zn = zones[i];
    const std::string tag = "zones[" + std::to_string(i) + "]";
    const float next = i + 1 < zones.size() ? zones[i + 1].min_range : max_range;
    if (!(zn.min_range > 0.0F) || !std::isfinite(zn.min_range)) {
      e.push_back(tag + ".min_range must be > 0");
    }
    if (!(next > zn.min_range)) e.push_back(tag + " must end beyond its min_range");
    if (zn.rings < 1) e.push_back(tag + ".rings must be >= 1");
    if (zn.sectors < 1) e.push_back(tag + ".sectors must be >= 1");
    patches += static_cast<std::size_t>(zn.rings) * zn.sectors;
  }
  if (patches > kMaxPatches) e.emplace_back("zones hold more than 65536 patches");
  return e;
}

FallbackSegmenter::FallbackSegmenter(const FallbackConfig& config, std::size_t max_points)
    : config_(config), max_points_(max_points) {
  const std::vector<std::string> errors = config_.validate();
  if (!errors.empty()) {
    std::string msg = "FallbackConfig:";
    for (const std::string& m : errors) msg += " " + m + ";";
    throw std::invalid_argument(msg);
  }
  if (max_points_ >= std::numeric_limits<std::uint32_t>::max()) {
    throw std::invalid_argument("FallbackSegmenter: max_points too large");
  }
  const auto nz = config_.zones.size();
  for (std::size_t i = 0; i < nz; ++i) {
    const FallbackZone& zn = config_.zones[i];
    const float next = i + 1 < nz ? config_.zones[i + 1].min_range : config_.max_range;
    const float width = (next - zn.min_range) / static_cast<float>(zn.rings);
    for (std::uint16_t k = 0; k < zn.rings; ++k) {
      Ring ring;
      ring.inner = zn.min_range + width * static_cast<float>(k);
      ring.outer = k + 1U == zn.rings ? next : ring.inner + width;
      ring.band = config_.ground_distance +
                  config_.ground_distance_per_m * 0.5F * (ring.inner + ring.outer);
      ring.first_patch = num_patches_;
      ring.sectors = zn.sectors;
      rings_.push_back(ring);
      num_patches_ += zn.sectors;
    }
  }
  min_range_ = config_.zones.front().min_range;
  // Range -> first ring that may hold it, per 1/kRingLutPerMetre m bin.
  ring_lut_.resize(static_cast<std::size_t>(config_.max_range * kRingLutPerMetre) + 2U);
  std::uint16_t k = 0;
  for (std::size_t b = 0; b < ring_lut_.size(); ++b) {
    const float r = static_cast<float>(b) / kRingLutPerMetre;
    while (k + 1U < rings_.size() && r >= rings_[k].outer) ++k;
    ring_lut_[b] = k;
  }
  cos_max_slope_ = std::cos(config_.max_ground_slope_deg * std::numbers::pi_v<float> / 180.0F);
  cos_vertical_ = std::cos(config_.vertical_slope_deg * std::numbers::pi_v<float> / 180.0F);

  patches_.resize(num_patches_);
  for (const Ring& ring : rings_) {
    for (std::uint32_t s = 0; s < ring.sectors; ++s) {
      patches_[ring.first_patch + s].az_center =
          (static_cast<float>(s) + 0.5F) * kTwoPi / static_cast<float>(ring.sectors);
    }
  }
  point_patch_.resize(max_points_);
  patch_start_.resize(num_patches_ + 1U);
  patch_fill_.resize(num_patches_);
  order_.resize(max_points_);
  px_.resize(max_points_);
  py_.resize(max_points_);
  pz_.resize(max_points_);
  pr_.resize(max_points_);
  point_r_.resize(max_points_);
  flags_.resize(max_points_);
  weight_.resize(max_points_);
  zsort_.resize(max_points_);
}

FallbackSegmenter::Reference FallbackSegmenter::find_reference(std::uint32_t ring,
                                                               float az) const {
  for (std::uint32_t j = ring; j-- > 0;) {
    const Ring& rj = rings_[j];
    const std::uint32_t s = sector_of(az, rj.sectors);
    const Patch& direct = patches_[rj.first_patch + s];
    if (direct.status == PatchStatus::kGround) return {&direct, rj.outer};
    // A lone obstacle straight in: the neighbouring sectors of the same ring still see ground.
    const Patch* best = nullptr;
    float best_z = std::numeric_limits<float>::infinity();
    const float bx = rj.outer * std::cos(az);
    const float by = rj.outer * std::sin(az);
    for (const std::uint32_t t : {(s + 1U) % rj.sectors, (s + rj.sectors - 1U) % rj.sectors}) {
      const Patch& p = patches_[rj.first_patch + t];
      if (p.status != PatchStatus::kGround || !p.tilt_known) continue;
      const float zb = predict({&p, rj.outer}, bx, by, rj.outer).z;
      if (zb < best_z) {
        best_z = zb;
        best = &p;
      }
    }
    if (best != nullptr) return {best, rj.outer};
  }
  return {};
}

// The reference ground extrapolated to (x, y) at range r > 0: the reference plane evaluated at
// its ring's outer edge on the ray to (x, y), continued with its slope along the ray when that
// is within +-max_grade (else level). The gap is what max_grade must cover.
FallbackSegmenter::Prediction FallbackSegmenter::predict(const Reference& ref, float x, float y,
                                                         float r) const noexcept {
  Prediction p;
  if (ref.plane == nullptr) {
    p.z = -config_.sensor_height;
    p.gap = r;
    return p;
  }
  const Patch& q = *ref.plane;
  const float ux = x / r;
  const float uy = y / r;
  // The plane at the ring's edge on the ray, reached from its inlier centroid like the
  // extrapolation along the ray: a plane tilted that way by more than a road's grade (accepted up
  // to max_ground_slope_deg: a few low points of a patch taken by a berm or a vehicle, or a line
  // fit whose tilt was borrowed) is not a road's tilt and is not continued; the ground is taken
  // as level. Clamped to max_grade instead, such a tilt uses up the allowance before the gap does,
  // and a road climbing the other way beyond it reads as an object.
  const float zb = carried(q, ux * ref.outer, uy * ref.outer);
  const float slope = within_grade(-(q.nx * ux + q.ny * uy) / q.nz, 1.0F);
  p.gap = std::max(r - ref.outer, 0.0F);
  p.z = zb + slope * p.gap;
  return p;
}

// A ground patch's surface carried to (x, y): its plane from the inlier centroid, unless it
// climbs or falls that way by more than max_grade per metre (not a road's tilt: the few low
// points of a patch taken by a berm or a vehicle), then level from the centroid.
float FallbackSegmenter::carried(const Patch& q, float x, float y) const noexcept {
  const float dx = x - q.cx, dy = y - q.cy;
  return q.cz + within_grade(-(q.nx * dx + q.ny * dy) / q.nz, std::sqrt(dx * dx + dy * dy));
}

// A ground plane's rise over a run: itself when a road could climb or fall that much
// (max_grade), else 0 (that tilt is not a road's; the ground is taken as level).
float FallbackSegmenter::within_grade(float rise, float run) const noexcept {
  return std::abs(rise) <= config_.max_grade * run ? rise : 0.0F;
}

// A neighbouring ground patch's surface continued sideways to (x, y); kNoGround beyond
// max_extrapolation.
float FallbackSegmenter::beside(const Patch& q, float x, float y) const noexcept {
  const float dx = x - q.cx, dy = y - q.cy;
  if (dx * dx + dy * dy > config_.max_extrapolation * config_.max_extrapolation) return kNoGround;
  return carried(q, x, y);
}

void FallbackSegmenter::fit_patch(std::uint32_t ring, std::uint32_t sector,
                                  FallbackReport& report) {
  const Ring& rg = rings_[ring];
  const std::uint32_t pid = rg.first_patch + sector;
  Patch& patch = patches_[pid];
  const std::uint32_t begin = patch_start_[pid];
  const std::uint32_t end = patch_start_[pid + 1U];
  const std::uint32_t n = end - begin;
  if (n == 0) {
    patch.status = PatchStatus::kEmpty;
    return;
  }
  ++report.patches_occupied;
  if (n < config_.min_patch_points) {
    patch.status = PatchStatus::kSparse;
    ++report.patches_sparse;
    return;
  }
  const float* x = px_.data() + begin;
  const float* y = py_.data() + begin;
  const float* z = pz_.data() + begin;
  std::uint8_t* flags = flags_.data() + begin;
  float* w = weight_.data() + begin;  // 1: may seed and fit the plane, 0: excluded
  const float ox = x[0], oy = y[0], oz = z[0];

  const Reference ref = find_reference(ring, patch.az_center);
  const float grade = config_.max_grade;

  // Points far below the ground further in are noise (multipath under the vehicle) unless they
  // are all there is (the ground really drops away): keep them out of seeds and fits. The floor
  // is the lowest tolerated height over the patch's four corners.
  float floor = std::numeric_limits<float>::infinity();
  const float half = kTwoPi / static_cast<float>(rg.sectors) * 0.5F;
  for (const float a : {patch.az_center - half, patch.az_center + half}) {
    for (const float rr : {rg.inner, rg.outer}) {
      const Prediction p = predict(ref, rr * std::cos(a), rr * std::sin(a), rr);
      floor = std::min(floor, p.z - (config_.max_step + p.gap * grade));
    }
  }
  std::uint32_t not_low = 0;
  for (std::uint32_t i = 0; i < n; ++i) {
    const bool low = z[i] < floor;
    w[i] = low ? 0.0F : 1.0F;
    not_low += low ? 0U : 1U;
  }
  if (not_low < config_.min_patch_points) std::fill(w, w + n, 1.0F);
  // Dense patches are fitted on an even subsample: beyond a few hundred points a plane gets no
  // better, only slower.
  const std::uint32_t stride = (n + config_.max_fit_points - 1U) / config_.max_fit_points;

  // Seeds: eligible points within seed_margin of the mean of the lowest seed_count of them.
  auto fit_seeds = [&]() noexcept {
    std::uint32_t m = 0;
    for (std::uint32_t i = 0; i < n; ++i) {
      if (w[i] > 0.0F) zsort_[m++] = z[i];
    }
    if (m < 3) return Fit{};
    const std::uint32_t k = std::min(config_.seed_count, m);
    std::nth_element(zsort_.begin(), zsort_.begin() + (k - 1U), zsort_.begin() + m);
    float sum = 0.0F;
    for (std::uint32_t i = 0; i < k; ++i) sum += zsort_[i];
    const float thr = sum / static_cast<float>(k) + config_.seed_margin;
    Moments mo;
    for (std::uint32_t i = 0; i < n; i += stride) {
      if (w[i] > 0.0F && z[i] < thr) mo.add(x[i] - ox, y[i] - oy, z[i] - oz, 1.0F);
    }
    return fit_plane(mo, ox, oy, oz);
  };
  // A line-like fit keeps its line and takes its tilt across the line from the reference ground.
  float rnx = 0.0F, rny = 0.0F, rnz = 1.0F;
  if (ref.plane != nullptr) {
    rnx = ref.plane->nx;
    rny = ref.plane->ny;
    rnz = ref.plane->nz;
  }
  auto finish = [&](Fit f) noexcept {
    if (f.count < 3 || f.tilt_known) return f;
    const float dot = rnx * f.ux + rny * f.uy + rnz * f.uz;
    float ax = rnx - dot * f.ux, ay = rny - dot * f.uy, az = rnz - dot * f.uz;
    const float len = std::sqrt(ax * ax + ay * ay + az * az);
    if (!(len > 1e-3F)) return f;  // the line runs along the reference normal: keep the fit
    if (az < 0.0F) {
      ax = -ax;
      ay = -ay;
      az = -az;
    }
    f.nx = ax / len;
    f.ny = ay / len;
    f.nz = az / len;
    f.d = -(f.nx * f.cx + f.ny * f.cy + f.nz * f.cz);
    return f;
  };

  // R-VPF: while the seed plane is vertical, peel its points off and reseed.
  Fit fit;
  for (std::uint32_t v = 0;; ++v) {
    fit = fit_seeds();
    if (fit.count < 3) {
      patch.status = PatchStatus::kSparse;
      ++report.patches_sparse;
      return;
    }
    if (!fit.determined || fit.nz >= cos_vertical_ || v >= config_.vertical_iterations) {
      fit = finish(fit);
      break;
    }
    std::uint32_t peeled = 0;
    for (std::uint32_t i = 0; i < n; ++i) {
      const float dist = fit.nx * x[i] + fit.ny * y[i] + fit.nz * z[i] + fit.d;
      if (w[i] > 0.0F && std::fabs(dist) < config_.vertical_distance) {
        flags[i] = kVertical;
        w[i] = 0.0F;
        ++peeled;
      }
    }
    ++report.vertical_planes;
    if (peeled == 0) break;
  }

  // R-GPF: refit on the points near the plane, each pass selecting with the previous plane.
  // The ground is the lowest surface: points above the plane (grass, a berm's toe, the foot of
  // an object) weigh less the higher they are (biweight, zero at the band's edge), points below
  // weigh fully, so refits settle on the lowest surface instead of tilting up a rise.
  const float band = rg.band;
  const float inv_band = 1.0F / band;
  for (std::uint32_t it = 0; it < config_.plane_iterations && fit.count >= 3; ++it) {
    Moments mo;
    const float fnx = fit.nx, fny = fit.ny, fnz = fit.nz;
    const float fd = fit.d + fnx * ox + fny * oy + fnz * oz;  // plane about the origin
    for (std::uint32_t i = 0; i < n; i += stride) {
      const float dx = x[i] - ox, dy = y[i] - oy, dz = z[i] - oz;
      const float dist = fnx * dx + fny * dy + fnz * dz + fd;
      if (!(w[i] > 0.0F && std::fabs(dist) < band)) continue;
      mo.add(dx, dy, dz, refit_weight(dist, inv_band));
    }
    fit = finish(fit_plane(mo, ox, oy, oz));
  }
  if (fit.count < config_.min_patch_points) {
    patch.status = PatchStatus::kSparse;
    ++report.patches_sparse;
    return;
  }
  patch.nx = fit.nx;
  patch.ny = fit.ny;
  patch.nz = fit.nz;
  patch.d = fit.d;
  patch.cx = fit.cx;
  patch.cy = fit.cy;
  patch.cz = fit.cz;
  patch.cr = std::sqrt(fit.cx * fit.cx + fit.cy * fit.cy);
  patch.tilt_known = fit.tilt_known;
  if (fit.tilt_known && fit.nz < cos_max_slope_) {
    patch.status = PatchStatus::kSteep;
    ++report.patches_steep;
    return;
  }
  // Continuity with the ground further in, compared at the inlier centroid.
  const Prediction p = predict(ref, patch.cx, patch.cy, std::max(patch.cr, rg.inner));
  if (patch.cz - p.z > config_.max_step + p.gap * grade) {
    patch.status = PatchStatus::kElevated;
    ++report.patches_elevated;
    return;
  }
  // Its band (only a ground patch's is used): narrower where its points lie closer to the plane.
  patch.band = band;
  if (config_.band_k > 0.0F) {
    float sw = 0.0F, swd = 0.0F;  // the points' spread about the final plane, weighted as in the refits
    for (std::uint32_t i = 0; i < n; i += stride) {
      const float dist = fit.nx * x[i] + fit.ny * y[i] + fit.nz * z[i] + fit.d;
      if (!(w[i] > 0.0F && std::fabs(dist) < band)) continue;
      const float b = refit_weight(dist, inv_band);
      sw += b;
      swd += b * dist * dist;
    }
    if (sw > 0.0F) {
      patch.band = std::clamp(config_.band_k * std::sqrt(swd / sw), std::min(config_.ground_distance_min, band), band);
    }
  }
  patch.status = PatchStatus::kGround;
  ++report.patches_ground;
}

float FallbackSegmenter::reach(float range_limit) const noexcept {
  for (const Ring& rg : rings_) {
    if (range_limit < rg.outer) return rg.outer;
  }
  return config_.max_range;
}

FallbackReport FallbackSegmenter::segment(std::span<const float> x, std::span<const float> y,
                                          std::span<const float> z,
                                          std::span<const std::uint8_t> valid,
                                          std::span<std::uint8_t> labels, float range_limit) {
  FallbackReport report;
  const std::size_t n = x.size();
  if (y.size() != n || z.size() != n || valid.size() != n || labels.size() != n ||
      n > max_points_) {
    report.input_ok = false;
    return report;
  }
  // Everything the per-point loops read goes into locals first: the label writes go through
  // an unsigned char pointer, which may alias anything the compiler would otherwise re-read.
  const float min_r = min_range_;
  const float max_r = config_.max_range;
  // Rings are cut whole: the ring holding range_limit is the last one segmented.
  const float cut_r = reach(range_limit);
  std::uint32_t num_rings = 0;
  while (num_rings < rings_.size() && rings_[num_rings].inner < cut_r) ++num_rings;
  const float lut_scale = kRingLutPerMetre;
  const std::uint16_t* const lut = ring_lut_.data();
  const Ring* const rings = rings_.data();
  std::uint32_t* const point_patch = point_patch_.data();
  float* const point_r = point_r_.data();
  std::uint32_t* const fill = patch_fill_.data();
  std::uint8_t* const out = labels.data();
  std::uint32_t invalid = 0, nonfinite = 0, out_of_range = 0, beyond = 0;

  // Bin into patches (counting sort: count, prefix sum, scatter).
  std::fill(patch_fill_.begin(), patch_fill_.end(), 0U);
  for (std::size_t i = 0; i < n; ++i) {
    const float xi = x[i], yi = y[i], zi = z[i];
    point_patch[i] = kNoPatch;
    if (valid[i] == 0 || !finite3(xi, yi, zi)) {
      out[i] = 0;
      ++invalid;
      nonfinite += valid[i] != 0 ? 1U : 0U;
      continue;
    }
    const float r = std::sqrt(xi * xi + yi * yi);
    point_r[i] = r;
    if (!(r >= min_r && r < max_r)) {
      out[i] = 2;
      ++out_of_range;
      continue;
    }
    if (r >= cut_r) {
      out[i] = 0;
      ++beyond;
      continue;
    }
    std::uint32_t k = lut[static_cast<std::size_t>(r * lut_scale)];
    while (r >= rings[k].outer) ++k;  // the table gives the ring at the bin's start
    const std::uint32_t pid = rings[k].first_patch + sector_of(azimuth(yi, xi), rings[k].sectors);
    point_patch[i] = pid;
    ++fill[pid];
  }
  report.invalid = invalid;
  report.nonfinite = nonfinite;
  report.out_of_range = out_of_range;
  report.beyond_limit = beyond;
  std::uint32_t acc = 0;
  for (std::uint32_t p = 0; p < num_patches_; ++p) {
    patch_start_[p] = acc;
    acc += fill[p];
    fill[p] = patch_start_[p];
  }
  patch_start_[num_patches_] = acc;
  {
    std::uint32_t* const order = order_.data();
    float* const px = px_.data();
    float* const py = py_.data();
    float* const pz = pz_.data();
    float* const pr = pr_.data();
    std::uint8_t* const flags = flags_.data();
    for (std::size_t i = 0; i < n; ++i) {
      const std::uint32_t pid = point_patch[i];
      if (pid == kNoPatch) continue;
      const std::uint32_t k = fill[pid]++;
      order[k] = static_cast<std::uint32_t>(i);
      px[k] = x[i];
      py[k] = y[i];
      pz[k] = z[i];
      pr[k] = point_r[i];
      flags[k] = 0;
    }
  }

  // Fit ring by ring outwards: each ring is judged against the ground already found inside it.
  for (std::uint32_t k = 0; k < num_rings; ++k) {
    for (std::uint32_t s = 0; s < rings_[k].sectors; ++s) fit_patch(k, s, report);
  }

  // Label.
  const std::uint32_t* const order = order_.data();
  const float* const px = px_.data();
  const float* const py = py_.data();
  const float* const pz = pz_.data();
  const float* const pr = pr_.data();
  const std::uint8_t* const flags = flags_.data();
  std::uint32_t ground = 0, extrapolated = 0;
  for (std::uint32_t k = 0; k < num_rings; ++k) {
    const Ring& rg = rings_[k];
    const float band = rg.band;
    for (std::uint32_t s = 0; s < rg.sectors; ++s) {
      const std::uint32_t pid = rg.first_patch + s;
      const Patch& patch = patches_[pid];
      const std::uint32_t begin = patch_start_[pid];
      const std::uint32_t end = patch_start_[pid + 1U];
      if (patch.status == PatchStatus::kGround) {
        const float nx = patch.nx, ny = patch.ny, nz = patch.nz, d = patch.d, pband = patch.band;
        for (std::uint32_t j = begin; j < end; ++j) {
          const float dist = nx * px[j] + ny * py[j] + nz * pz[j] + d;
          const bool g = (flags[j] & kVertical) == 0 && dist < pband;
          out[order[j]] = g ? 1 : 2;
          ground += g ? 1U : 0U;
        }
        continue;
      }
      // No usable plane here (a berm's face, an obstacle or too few points took the patch):
      // compare with the nearest ground further in and with accepted ground beside it in the
      // same ring, the lower of them, if near enough. The sensor-height prior only stands in
      // when neither exists: on a grade it is a metre off ten metres out, where the road beside
      // a berm is measured.
      const Reference ref = find_reference(k, patch.az_center);
      const bool usable = rg.inner - ref.outer <= config_.max_extrapolation;
      const Patch* side[2] = {nullptr, nullptr};
      std::uint32_t nside = 0;
      if (rg.sectors > 1) {
        for (const std::uint32_t t : {(s + 1U) % rg.sectors, (s + rg.sectors - 1U) % rg.sectors}) {
          const Patch* q = &patches_[rg.first_patch + t];
          // As for references: a line fit's borrowed tilt is not carried sideways.
          if (q->status == PatchStatus::kGround && q->tilt_known && (nside == 0 || side[0] != q)) {
            side[nside++] = q;
          }
        }
      }
      for (std::uint32_t j = begin; j < end; ++j) {
        float zs = kNoGround;
        for (std::uint32_t t = 0; t < nside; ++t) zs = std::min(zs, beside(*side[t], px[j], py[j]));
        // The prior (ref.plane == nullptr) only where no measured ground beside is near enough.
        const bool use_ref = usable && (ref.plane != nullptr || !(zs < kNoGround));
        const float zg = use_ref ? std::min(zs, predict(ref, px[j], py[j], pr[j]).z) : zs;
        const bool g = (flags[j] & kVertical) == 0 && zg < kNoGround && pz[j] - zg < band;
        out[order[j]] = g ? 1 : 2;
        extrapolated += g ? 1U : 0U;
      }
    }
  }
  report.extrapolated_ground = extrapolated;
  report.ground = ground + extrapolated;
  report.nonground = static_cast<std::uint32_t>(n) - report.ground - report.invalid - beyond;
  return report;
}

}  // namespace pitseg::core
