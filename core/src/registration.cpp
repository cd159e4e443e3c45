#include "pitseg/core/registration.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>

namespace pitseg::core {

const char* to_string(RegistrationStatus s) noexcept {
  switch (s) {
    case RegistrationStatus::kOff: return "off";
    case RegistrationStatus::kOk: return "ok";
    case RegistrationStatus::kFailed: return "failed";
  }
  return "?";
}

namespace {

constexpr double kDeg = std::numbers::pi / 180.0;
// Stage 2's robust loss: Geman–McClure on a cell pair's squared Mahalanobis distance q,
// ρ(q) = q / (1 + q/s²), its scale s² set each round from the pairs' median q (four times it;
// the pairs of a good fit, 3 dof, have a median near 2.4), never below 9 (three σ).
constexpr double kMinLossScale2 = 9.0;
constexpr double kLossScalePerMedian = 4.0;
constexpr std::int64_t kGridSide = 512;       // stage-2 cell grid: ±128 m at 0.5 m cells
constexpr std::size_t kMaxCells = 1U << 15;    // stage-2 cells in use at most
constexpr std::size_t kMaxTopCells = 256;      // stage 2 ranks at most this many boundary cells

std::int64_t pack(std::int64_t gx, std::int64_t gy) {
  return static_cast<std::int64_t>((static_cast<std::uint64_t>(gx) << 32) ^
                                   (static_cast<std::uint64_t>(gy) & 0xFFFFFFFFULL));
}

std::int64_t key_x(std::int64_t key) {
  return static_cast<std::int32_t>(static_cast<std::uint64_t>(key) >> 32);
}
std::int64_t key_y(std::int64_t key) { return static_cast<std::int32_t>(key & 0xFFFFFFFF); }

float median_inplace(std::vector<float>& v, std::size_t n) {
  if (n == 0) return 0.0F;
  auto mid = v.begin() + static_cast<std::ptrdiff_t>(n / 2);
  std::nth_element(v.begin(), mid, v.begin() + static_cast<std::ptrdiff_t>(n));
  return *mid;
}

// Rotation of the tilt correction about the heading frame's axes, expressed in the map frame.
Eigen::Matrix3d tilt_rotation(double roll, double pitch, double yaw) {
  const Eigen::Matrix3d rh = Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  const Eigen::Matrix3d rt = (Eigen::AngleAxisd(roll, Eigen::Vector3d::UnitX()) *
                              Eigen::AngleAxisd(pitch, Eigen::Vector3d::UnitY()))
                                 .toRotationMatrix();
  return rh * rt * rh.transpose();
}

Eigen::Isometry3d about(const Eigen::Matrix3d& r, const Eigen::Vector3d& pivot,
                        const Eigen::Vector3d& t) {
  Eigen::Isometry3d out = Eigen::Isometry3d::Identity();
  out.linear() = r;
  out.translation() = pivot - r * pivot + t;
  return out;
}

}  // namespace

Registration::Registration(const RegistrationConfig& config) : config_(config) {
  samples_.reserve(config.max_points + 8);
  residuals_.resize(config.max_points + 8);
  abs_dev_.resize(config.max_points + 8);
  lx_.resize(config.max_points + 8);
  ly_.resize(config.max_points + 8);
  grid_.assign(static_cast<std::size_t>(kGridSide * kGridSide), -1);
  cells_.resize(kMaxCells);
  cand_x_.resize(config.max_candidates);
  cand_y_.resize(config.max_candidates);
  cand_z_.resize(config.max_candidates);
  pairs_.reserve(config.top_cells * 9 + 8);
  pair_q_.resize(pairs_.capacity());  // pairs_ never grows past its capacity
  boundary_keys_.reserve(config.max_boundary_cells);
  selected_.reserve(kMaxTopCells * 9);  // the top cells and their 3x3 neighbours, each once
  coarse_.resize(256 * 256);
}

inline Registration::CellStats* Registration::find(std::int64_t key) noexcept {
  const std::int64_t ix = key_x(key) - gx0_, iy = key_y(key) - gy0_;
  if (ix < 0 || iy < 0 || ix >= kGridSide || iy >= kGridSide) return nullptr;
  const std::int32_t k = grid_[static_cast<std::size_t>(iy * kGridSide + ix)];
  return k < 0 ? nullptr : &cells_[static_cast<std::size_t>(k)];
}

Registration::CellStats* Registration::find_or_add(std::int64_t key) noexcept {
  const std::int64_t ix = key_x(key) - gx0_, iy = key_y(key) - gy0_;
  if (ix < 0 || iy < 0 || ix >= kGridSide || iy >= kGridSide) return nullptr;
  const auto g = static_cast<std::size_t>(iy * kGridSide + ix);
  if (grid_[g] >= 0) return &cells_[static_cast<std::size_t>(grid_[g])];
  if (ncells_ >= cells_.size()) return nullptr;
  CellStats& c = cells_[ncells_];
  c = CellStats{};
  c.used = true;
  c.key = key;
  c.grid = static_cast<std::uint32_t>(g);
  grid_[g] = static_cast<std::int32_t>(ncells_++);
  return &c;
}

void Registration::clear_cells() noexcept {
  for (std::size_t s = 0; s < ncells_; ++s) grid_[cells_[s].grid] = -1;
  ncells_ = 0;
}

RegistrationResult Registration::run(const MapPoints& pts, std::span<const std::uint32_t> ground,
                                     std::span<const std::uint32_t> all_valid,
                                     std::span<const BoundaryPoint> boundary, const PriorMap& map,
                                     const Eigen::Vector3d& pivot, double yaw,
                                     const Eigen::Vector3d& prior_xy_yaw, double step_frames) noexcept {
  RegistrationResult r;
  if (!config_.stage1 && !config_.stage2) return r;
  r.status = RegistrationStatus::kOk;
  if (config_.stage1 && !stage1(pts, ground, map, pivot, yaw, r)) {
    r.status = RegistrationStatus::kFailed;
    return r;
  }
  if (config_.stage2) stage2(pts, all_valid, boundary, map, pivot, prior_xy_yaw, step_frames, r);
  return r;
}

bool Registration::stage1(const MapPoints& pts, std::span<const std::uint32_t> cand,
                          const PriorMap& map, const Eigen::Vector3d& pivot, double yaw,
                          RegistrationResult& r) noexcept {
  // Stratified sample by horizontal range: near points are dense, far points constrain tilt.
  constexpr int kBands = 4;
  constexpr float kEdges[kBands] = {15.0F, 30.0F, 60.0F, 1e9F};
  std::size_t counts[kBands] = {0, 0, 0, 0};
  const auto px = static_cast<float>(pivot.x());
  const auto py = static_cast<float>(pivot.y());
  auto band_of = [&](std::uint32_t i) {
    const float dx = pts.x[i] - px, dy = pts.y[i] - py;
    const float d = std::sqrt(dx * dx + dy * dy);
    int b = 0;
    while (d >= kEdges[b]) ++b;
    return b;
  };
  for (std::uint32_t i : cand) ++counts[band_of(i)];
  const std::size_t quota = config_.max_points / kBands;
  std::size_t stride[kBands], seen[kBands] = {0, 0, 0, 0};
  for (int b = 0; b < kBands; ++b) stride[b] = std::max<std::size_t>(1, (counts[b] + quota - 1) / std::max<std::size_t>(quota, 1));
  samples_.clear();
  for (std::uint32_t i : cand) {
    const int b = band_of(i);
    if (seen[b]++ % stride[b] == 0 && samples_.size() < config_.max_points) samples_.push_back(i);
  }
  const std::size_t n = samples_.size();
  r.samples = static_cast<std::uint32_t>(n);
  if (n < config_.min_points) {
    r.reason = "stage 1: too few ground points in the shrunk ROI";
    r.starved = true;
    return false;
  }
  const double c = std::cos(yaw), s = std::sin(yaw);
  for (std::size_t k = 0; k < n; ++k) {
    const std::uint32_t i = samples_[k];
    const double dx = static_cast<double>(pts.x[i]) - pivot.x(),
                 dy = static_cast<double>(pts.y[i]) - pivot.y();
    lx_[k] = static_cast<float>(c * dx + s * dy);
    ly_[k] = static_cast<float>(-s * dx + c * dy);
  }

  Eigen::Vector3d x = Eigen::Vector3d::Zero();  // tz, roll, pitch
  double lambda = 1e-3;
  float scale = config_.initial_gate;
  // Residuals and robust cost at a parameter vector; fills residuals_ (NaN: no ground there).
  auto evaluate = [&](const Eigen::Vector3d& p, float sc, Eigen::Matrix3d* h, Eigen::Vector3d* g,
                      std::size_t* used) {
    const Eigen::Matrix3d rot = tilt_rotation(p[1], p[2], yaw);
    const Eigen::Vector3d t = pivot - rot * pivot + Eigen::Vector3d(0, 0, p[0]);
    double cost = 0.0;
    if (h != nullptr) h->setZero();
    if (g != nullptr) g->setZero();
    std::size_t u = 0;
    const double cc = 4.685 * static_cast<double>(sc);
    const PriorMap::Lookup map_at = map.lookup();
    for (std::size_t k = 0; k < n; ++k) {
      const std::uint32_t i = samples_[k];
      const Eigen::Vector3d q =
          rot * Eigen::Vector3f(pts.x[i], pts.y[i], pts.z[i]).cast<double>() + t;
      const CellRef cell = map_at.cell(static_cast<float>(q.x()), static_cast<float>(q.y()));
      if (!cell.has_ground()) {
        residuals_[k] = std::numeric_limits<float>::quiet_NaN();
        continue;
      }
      const double res = q.z() - static_cast<double>(cell.ground_at(static_cast<float>(q.x()),
                                                                    static_cast<float>(q.y())));
      residuals_[k] = static_cast<float>(res);
      const double a = std::abs(res);
      // Tukey's biweight: points beyond c (obstacles) have no pull at all.
      double w = 0.0;
      if (a < cc) {
        const double v = 1.0 - (res / cc) * (res / cc);
        w = v * v;
        cost += cc * cc / 6.0 * (1.0 - v * v * v);
        ++u;
      } else {
        cost += cc * cc / 6.0;
      }
      if (h != nullptr && w > 0.0) {
        const Eigen::Vector3d j(1.0, static_cast<double>(ly_[k]), -static_cast<double>(lx_[k]));
        *h += w * j * j.transpose();
        *g += w * j * res;
      }
    }
    if (used != nullptr) *used = u;
    return cost;
  };
  // Robust scale from the median absolute deviation of residuals within the gate.
  float median = 0.0F;
  auto update_scale = [&]() {
    std::size_t m = 0;
    for (std::size_t k = 0; k < n; ++k) {
      if (!std::isnan(residuals_[k]) && std::abs(residuals_[k]) < config_.initial_gate) {
        abs_dev_[m++] = residuals_[k];
      }
    }
    if (m < config_.min_points) return false;
    const float med = median_inplace(abs_dev_, m);
    for (std::size_t k = 0; k < m; ++k) abs_dev_[k] = std::abs(abs_dev_[k] - med);
    const float mad = median_inplace(abs_dev_, m);
    scale = std::max(config_.min_scale, 1.4826F * mad);
    median = med;
    return true;
  };

  std::size_t used = 0;
  (void)evaluate(x, scale, nullptr, nullptr, nullptr);
  if (!update_scale()) {
    r.reason = "stage 1: the map has no ground under the sampled points";
    return false;
  }
  // Start from the median height offset: the robust weights are centred on zero residual.
  x[0] = -static_cast<double>(median);
  (void)evaluate(x, scale, nullptr, nullptr, nullptr);
  (void)update_scale();
  Eigen::Matrix3d h;
  Eigen::Vector3d g;
  double cost = evaluate(x, scale, &h, &g, &used);
  int it = 0;
  for (; it < config_.max_iterations; ++it) {
    if (used < 3) break;
    Eigen::Matrix3d a = h;
    a.diagonal() += lambda * h.diagonal() + Eigen::Vector3d::Constant(1e-9);
    const Eigen::Vector3d step = -a.ldlt().solve(g);
    if (!step.allFinite()) break;
    const Eigen::Vector3d trial = x + step;
    Eigen::Matrix3d h2;
    Eigen::Vector3d g2;
    std::size_t used2 = 0;
    const double cost2 = evaluate(trial, scale, &h2, &g2, &used2);
    if (cost2 <= cost) {
      x = trial;
      cost = cost2;
      h = h2;
      g = g2;
      used = used2;
      lambda = std::max(lambda * 0.3, 1e-7);
      // Re-estimate the scale twice as the fit improves (the tilt no longer inflates it).
      if ((it == 0 || it == 2) && update_scale()) cost = evaluate(x, scale, &h, &g, &used);
      if (step.norm() < static_cast<double>(config_.convergence)) break;
    } else {
      lambda *= 10.0;
      if (lambda > 1e6) break;
    }
  }
  r.iterations1 = it + 1;
  (void)evaluate(x, scale, nullptr, nullptr, nullptr);
  double ss = 0.0;
  std::size_t inl = 0;
  const float gate = 3.0F * scale;
  for (std::size_t k = 0; k < n; ++k) {
    if (!std::isnan(residuals_[k]) && std::abs(residuals_[k]) < gate) {
      ss += static_cast<double>(residuals_[k]) * static_cast<double>(residuals_[k]);
      ++inl;
    }
  }
  r.inliers = static_cast<std::uint32_t>(inl);
  r.rms = inl > 0 ? static_cast<float>(std::sqrt(ss / static_cast<double>(inl))) : 0.0F;
  r.scale = scale;
  r.tz = static_cast<float>(x[0]);
  r.roll_deg = static_cast<float>(x[1] / kDeg);
  r.pitch_deg = static_cast<float>(x[2] / kDeg);
  if (inl < config_.min_points ||
      static_cast<float>(inl) < config_.min_inlier_fraction * static_cast<float>(n)) {
    r.reason = "stage 1: too few inliers (the road is hidden or the map does not match)";
    return false;
  }
  if (std::abs(r.tz) > config_.max_tz || std::abs(r.roll_deg) > config_.max_tilt_deg ||
      std::abs(r.pitch_deg) > config_.max_tilt_deg || !x.allFinite()) {
    r.reason = "stage 1: correction beyond the sanity limits";
    return false;
  }
  r.stage1_ok = true;
  r.correction = about(tilt_rotation(x[1], x[2], yaw), pivot, Eigen::Vector3d(0, 0, x[0]));
  return true;
}

void Registration::stage2(const MapPoints& pts, std::span<const std::uint32_t> all_valid,
                          std::span<const BoundaryPoint> boundary, const PriorMap& map,
                          const Eigen::Vector3d& pivot, const Eigen::Vector3d& prior_xy_yaw,
                          double step_frames, RegistrationResult& r) noexcept {
  const float cell = map.metadata().cell_size;
  const float inv = 1.0F / cell;
  clear_cells();
  boundary_keys_.clear();
  auto gidx = [inv](double v) {
    const double f = v * static_cast<double>(inv);
    const auto i = static_cast<std::int64_t>(f);
    return static_cast<double>(i) > f ? i - 1 : i;  // floor without a libm call
  };
  if (!(std::abs(pivot.x()) < 1e8 && std::abs(pivot.y()) < 1e8)) {  // also NaN
    r.reason = "stage 2 skipped: vehicle position off any map";
    return;
  }
  gx0_ = gidx(pivot.x()) - kGridSide / 2;
  gy0_ = gidx(pivot.y()) - kGridSide / 2;
  // Boundary cells and their 5x5 neighbourhoods (the live height variance is taken there).
  for (const BoundaryPoint& b : boundary) {
    if (boundary_keys_.size() >= config_.max_boundary_cells) break;
    const std::int64_t gx = gidx(static_cast<double>(b.x)), gy = gidx(static_cast<double>(b.y));
    CellStats* c = find_or_add(pack(gx, gy));
    if (c == nullptr || c->boundary) continue;
    c->boundary = true;
    boundary_keys_.push_back(pack(gx, gy));
    for (std::int64_t dy = -2; dy <= 2; ++dy) {
      for (std::int64_t dx = -2; dx <= 2; ++dx) (void)find_or_add(pack(gx + dx, gy + dy));
    }
  }
  if (boundary_keys_.empty()) {
    r.reason = "stage 2 skipped: no boundary structure near the vehicle";
    return;
  }
  // A coarse occupancy grid (4 m cells) of the boundary neighbourhoods: a cheap first test.
  double bx0 = 1e300, by0 = 1e300, bx1 = -1e300, by1 = -1e300;
  for (std::int64_t key : boundary_keys_) {
    const auto gx = static_cast<double>(static_cast<std::int64_t>(static_cast<std::int32_t>(static_cast<std::uint64_t>(key) >> 32)));
    const auto gy = static_cast<double>(static_cast<std::int32_t>(key & 0xFFFFFFFF));
    bx0 = std::min(bx0, gx); by0 = std::min(by0, gy);
    bx1 = std::max(bx1, gx); by1 = std::max(by1, gy);
  }
  constexpr int kCoarse = 8;  // map cells per coarse cell
  const auto cgx0 = static_cast<std::int64_t>(bx0) / kCoarse - 1;
  const auto cgy0 = static_cast<std::int64_t>(by0) / kCoarse - 1;
  const std::int64_t cw = static_cast<std::int64_t>(bx1) / kCoarse + 2 - cgx0;
  const std::int64_t ch = static_cast<std::int64_t>(by1) / kCoarse + 2 - cgy0;
  const bool coarse_ok = cw > 0 && ch > 0 && cw * ch <= static_cast<std::int64_t>(coarse_.size());
  if (coarse_ok) {
    std::fill(coarse_.begin(), coarse_.begin() + cw * ch, std::uint8_t{0});
    for (std::int64_t key : boundary_keys_) {
      const auto gx = static_cast<std::int64_t>(static_cast<std::int32_t>(static_cast<std::uint64_t>(key) >> 32));
      const auto gy = static_cast<std::int64_t>(static_cast<std::int32_t>(key & 0xFFFFFFFF));
      for (std::int64_t dy = -2; dy <= 2; dy += 4) {
        for (std::int64_t dx = -2; dx <= 2; dx += 4) {
          const std::int64_t cx = (gx + dx) / kCoarse - cgx0, cy = (gy + dy) / kCoarse - cgy0;
          if (cx >= 0 && cy >= 0 && cx < cw && cy < ch) coarse_[static_cast<std::size_t>(cy * cw + cx)] = 1;
        }
      }
    }
  }
  auto near_boundary = [&](float x, float y) {
    if (!coarse_ok) return true;
    const std::int64_t cx = gidx(static_cast<double>(x)) / kCoarse - cgx0;
    const std::int64_t cy = gidx(static_cast<double>(y)) / kCoarse - cgy0;
    return cx >= 0 && cy >= 0 && cx < cw && cy < ch && coarse_[static_cast<std::size_t>(cy * cw + cx)] != 0;
  };
  const Eigen::Isometry3d t1 = r.correction;
  // The first pass (collect) bins the strided scan into every cell, fresh from find_or_add; the
  // later ones re-bin the candidates at the new estimate, and only the selected cells' statistics
  // are read after them: only those are cleared and filled.
  auto accumulate = [&](const Eigen::Isometry3d& t, bool collect) {
    if (!collect) {
      for (std::uint32_t s : selected_) {
        CellStats& c = cells_[s];
        c.n = 0;
        c.sx = c.sy = c.sz = c.sxx = c.sxy = c.sxz = c.syy = c.syz = c.szz = 0.0;
      }
    }
    const Eigen::Matrix3d rot = t.linear();
    const double o0 = t.translation().x(), o1 = t.translation().y(), o2 = t.translation().z();
    auto add = [&](float fx, float fy, float fz) {
      const auto px = static_cast<double>(fx), py = static_cast<double>(fy), pz = static_cast<double>(fz);
      const Eigen::Vector3d q(rot(0, 0) * px + rot(0, 1) * py + rot(0, 2) * pz + o0,
                              rot(1, 0) * px + rot(1, 1) * py + rot(1, 2) * pz + o1,
                              rot(2, 0) * px + rot(2, 1) * py + rot(2, 2) * pz + o2);
      CellStats* c = find(pack(gidx(q.x()), gidx(q.y())));
      if (c == nullptr || (!collect && !c->selected)) return false;
      ++c->n;
      c->sx += q.x();
      c->sy += q.y();
      c->sz += q.z();
      c->sxx += q.x() * q.x();
      c->sxy += q.x() * q.y();
      c->sxz += q.x() * q.z();
      c->syy += q.y() * q.y();
      c->syz += q.y() * q.z();
      c->szz += q.z() * q.z();
      return true;
    };
    if (collect) {
      ncand_ = 0;
      // Points far from every boundary cell cannot land in one: skip them cheaply by their
      // distance to the nearest boundary point's cell box before hashing.
      // A strided subset is plenty for cell statistics (tens of points per cell).
      const std::size_t stride = std::max<std::size_t>(1, all_valid.size() / config_.max_scan_points);
      for (std::size_t k = 0; k < all_valid.size(); k += stride) {
        const std::uint32_t i = all_valid[k];
        const float x = pts.x[i], y = pts.y[i], z = pts.z[i];
        if (!near_boundary(x, y)) continue;
        if (add(x, y, z) && ncand_ < config_.max_candidates) {
          // A copy of its coordinates, side by side: the later rounds stream through them.
          cand_x_[ncand_] = x;
          cand_y_[ncand_] = y;
          cand_z_[ncand_] = z;
          ++ncand_;
        }
      }
    } else {
      for (std::size_t k = 0; k < ncand_; ++k) (void)add(cand_x_[k], cand_y_[k], cand_z_[k]);
    }
  };
  accumulate(t1, true);

  // Boundary cells ranked by the live height variance of their 5x5 neighbourhood.
  struct Scored {
    double var;
    std::int64_t key;
  };
  std::size_t nscored = 0;
  // Reuse residual scratch is not possible (types differ); rank in place with a bounded list.
  Scored top[kMaxTopCells];
  const std::size_t keep = std::min(config_.top_cells, kMaxTopCells);
  for (std::int64_t key : boundary_keys_) {
    const auto gx = static_cast<std::int64_t>(static_cast<std::int32_t>(static_cast<std::uint64_t>(key) >> 32));
    const auto gy = static_cast<std::int64_t>(static_cast<std::int32_t>(key & 0xFFFFFFFF));
    double n = 0, sz = 0, szz = 0;
    for (std::int64_t dy = -2; dy <= 2; ++dy) {
      for (std::int64_t dx = -2; dx <= 2; ++dx) {
        const CellStats* c = find(pack(gx + dx, gy + dy));
        if (c == nullptr) continue;
        n += c->n;
        sz += c->sz;
        szz += c->szz;
      }
    }
    if (n < double(config_.min_cell_points)) continue;
    const double var = szz / n - (sz / n) * (sz / n);
    if (nscored < keep) {
      top[nscored++] = {var, key};
    } else {
      std::size_t worst = 0;
      for (std::size_t k = 1; k < nscored; ++k) {
        if (top[k].var < top[worst].var) worst = k;
      }
      if (var > top[worst].var) top[worst] = {var, key};
    }
  }
  selected_.clear();
  for (std::size_t k = 0; k < nscored; ++k) {
    const auto gx = static_cast<std::int64_t>(static_cast<std::int32_t>(static_cast<std::uint64_t>(top[k].key) >> 32));
    const auto gy = static_cast<std::int64_t>(static_cast<std::int32_t>(top[k].key & 0xFFFFFFFF));
    for (std::int64_t dy = -1; dy <= 1; ++dy) {
      for (std::int64_t dx = -1; dx <= 1; ++dx) {
        CellStats* c = find(pack(gx + dx, gy + dy));
        if (c == nullptr || c->selected) continue;
        c->selected = true;
        selected_.push_back(static_cast<std::uint32_t>(c - cells_.data()));
      }
    }
  }
  // In the cells' order, as a pass over all of them would meet them (the pairs' sums keep their order).
  std::sort(selected_.begin(), selected_.end());

  const double sxy2 = 1.0 / (static_cast<double>(config_.prior_sigma_xy) *
                             static_cast<double>(config_.prior_sigma_xy));
  const double syaw = static_cast<double>(config_.prior_sigma_yaw_deg) * kDeg;
  const double syaw2 = 1.0 / (syaw * syaw);
  // The step prior of a warm start: on the increment from the start, a random walk's variance.
  double wxy_step = 0.0, wyaw_step = 0.0;
  if (step_frames > 0.0) {
    const double sx = static_cast<double>(config_.step_sigma_xy);
    const double sy = static_cast<double>(config_.step_sigma_yaw_deg) * kDeg;
    wxy_step = 1.0 / (sx * sx * step_frames);
    wyaw_step = 1.0 / (sy * sy * step_frames);
  }
  Eigen::Vector3d xi = Eigen::Vector3d::Zero();  // tx, ty, yaw applied after stage 1
  auto build_pairs = [&]() {
    pairs_.clear();
    const PriorMap::Lookup map_at = map.lookup();
    for (std::uint32_t s : selected_) {
      const CellStats& c = cells_[s];
      if (c.n < config_.min_cell_points) continue;
      const auto gx = static_cast<std::int64_t>(static_cast<std::int32_t>(static_cast<std::uint64_t>(c.key) >> 32));
      const auto gy = static_cast<std::int64_t>(static_cast<std::int32_t>(c.key & 0xFFFFFFFF));
      const CellRef m = map_at.cell_at_index(gx, gy);
      if (!m.loaded() || m.tile->count[m.index] < 4 || std::isnan(m.tile->mean[3 * m.index])) continue;
      Pair p;
      const float* mu = &m.tile->mean[3 * m.index];
      const float* cv = &m.tile->cov[6 * m.index];
      p.mu_s = Eigen::Vector3f(mu[0], mu[1], mu[2]).cast<double>();
      Eigen::Matrix3f cs;
      cs << cv[0], cv[1], cv[2], cv[1], cv[3], cv[4], cv[2], cv[4], cv[5];
      p.c_s = cs.cast<double>();
      const double n = c.n;
      p.mu_g = Eigen::Vector3d(c.sx, c.sy, c.sz) / n;
      Eigen::Matrix3d ss;
      ss << c.sxx, c.sxy, c.sxz, c.sxy, c.syy, c.syz, c.sxz, c.syz, c.szz;
      p.c_g = ss / n - p.mu_g * p.mu_g.transpose();
      p.n = std::min(n, 50.0);
      if (pairs_.size() < pairs_.capacity()) pairs_.push_back(p);
    }
  };
  double scale2 = kMinLossScale2;
  // qs: when given, each pair's squared Mahalanobis distance at v.
  auto cost_at = [&](const Eigen::Vector3d& v, Eigen::Matrix3d* h, Eigen::Vector3d* g, double* qs = nullptr) {
    double cost = 0.0, wsum = 0.0;
    const double inv_s2 = 1.0 / scale2;
    std::size_t k = 0;
    if (h != nullptr) h->setZero();
    if (g != nullptr) g->setZero();
    const double fl = static_cast<double>(config_.covariance_floor);
    const double c = std::cos(v[2]), sn = std::sin(v[2]);
    const double cc2 = c * c, ss2 = sn * sn, cs = c * sn;
    for (const Pair& p : pairs_) {
      // Written out for a rotation about z and symmetric covariances: the same terms as
      // (c_s + Rz c_g Rzᵀ + floor)⁻¹ and Jᵀ M J with Eigen's general 3×3 products, in a third
      // of the arithmetic (this loop runs for every pair at every step).
      const Eigen::Vector3d d = p.mu_g - pivot;
      const double rdx = c * d.x() - sn * d.y(), rdy = sn * d.x() + c * d.y();
      const double e0 = p.mu_s.x() - (rdx + pivot.x() + v[0]);
      const double e1 = p.mu_s.y() - (rdy + pivot.y() + v[1]);
      const double e2 = p.mu_s.z() - (d.z() + pivot.z());
      const Eigen::Matrix3d& g3 = p.c_g;
      const Eigen::Matrix3d& s3 = p.c_s;
      const double a00 = s3(0, 0) + fl + cc2 * g3(0, 0) - 2.0 * cs * g3(0, 1) + ss2 * g3(1, 1);
      const double a11 = s3(1, 1) + fl + ss2 * g3(0, 0) + 2.0 * cs * g3(0, 1) + cc2 * g3(1, 1);
      const double a01 = s3(0, 1) + cs * (g3(0, 0) - g3(1, 1)) + (cc2 - ss2) * g3(0, 1);
      const double a02 = s3(0, 2) + c * g3(0, 2) - sn * g3(1, 2);
      const double a12 = s3(1, 2) + sn * g3(0, 2) + c * g3(1, 2);
      const double a22 = s3(2, 2) + fl + g3(2, 2);
      // Symmetric inverse by cofactors.
      const double k00 = a11 * a22 - a12 * a12, k01 = a02 * a12 - a01 * a22, k02 = a01 * a12 - a02 * a11;
      const double k11 = a00 * a22 - a02 * a02, k12 = a01 * a02 - a00 * a12, k22 = a00 * a11 - a01 * a01;
      const double det = a00 * k00 + a01 * k01 + a02 * k02;
      const double id = 1.0 / det;
      const double m00 = k00 * id, m01 = k01 * id, m02 = k02 * id, m11 = k11 * id, m12 = k12 * id,
                   m22 = k22 * id;
      const double me0 = m00 * e0 + m01 * e1 + m02 * e2;
      const double me1 = m01 * e0 + m11 * e1 + m12 * e2;
      const double me2 = m02 * e0 + m12 * e1 + m22 * e2;
      // Robust loss on the squared Mahalanobis distance: a pair whose distributions cannot be
      // made to agree (structure seen from elsewhere in the survey, cut off at the map's edge,
      // moved since) pulls little and, far off, nothing; Gauss–Newton on the reweighted pairs.
      const double q = e0 * me0 + e1 * me1 + e2 * me2;
      if (qs != nullptr) qs[k++] = q;
      const double u = 1.0 / (1.0 + q * inv_s2);
      const double wq = u * u;
      cost += p.n * q * u;
      wsum += p.n;
      if (h != nullptr) {
        const double pw = p.n * wq;
        // J = [-x̂, -ŷ, -w] with w = dRz/dyaw · d (no z part).
        const double w0 = -sn * d.x() - c * d.y(), w1 = c * d.x() - sn * d.y();
        const double mw0 = m00 * w0 + m01 * w1, mw1 = m01 * w0 + m11 * w1;
        (*h)(0, 0) += pw * m00;
        (*h)(0, 1) += pw * m01;
        (*h)(1, 1) += pw * m11;
        (*h)(0, 2) += pw * mw0;
        (*h)(1, 2) += pw * mw1;
        (*h)(2, 2) += pw * (w0 * mw0 + w1 * mw1);
        (*g)[0] -= pw * me0;
        (*g)[1] -= pw * me1;
        (*g)[2] -= pw * (w0 * me0 + w1 * me1);
      }
    }
    if (h != nullptr) {
      (*h)(1, 0) = (*h)(0, 1);
      (*h)(2, 0) = (*h)(0, 2);
      (*h)(2, 1) = (*h)(1, 2);
    }
    const Eigen::Vector3d tot = prior_ + v;  // the prior acts on the total correction
    const Eigen::Vector3d inc = tot - prior_xy_yaw;  // the step prior on what this frame adds
    cost += tot[0] * tot[0] * sxy2 + tot[1] * tot[1] * sxy2 + tot[2] * tot[2] * syaw2;
    cost += inc[0] * inc[0] * wxy_step + inc[1] * inc[1] * wxy_step + inc[2] * inc[2] * wyaw_step;
    if (h != nullptr) {
      (*h)(0, 0) += sxy2 + wxy_step;
      (*h)(1, 1) += sxy2 + wxy_step;
      (*h)(2, 2) += syaw2 + wyaw_step;
      (*g)[0] += tot[0] * sxy2 + inc[0] * wxy_step;
      (*g)[1] += tot[1] * sxy2 + inc[1] * wxy_step;
      (*g)[2] += tot[2] * syaw2 + inc[2] * wyaw_step;
    }
    return wsum > 0 ? cost / wsum : cost;
  };
  build_pairs();
  if (pairs_.size() < config_.min_cells) {
    r.reason = "stage 2 skipped: too few boundary cells with live points";
    r.cells = static_cast<std::uint32_t>(pairs_.size());
    return;
  }
  // Each round: re-bin the live points at the current estimate, then solve for an increment
  // (the cell means are anchored to their cells, so the increment is re-linearised every round).
  auto transform_of = [&](const Eigen::Vector3d& v) {
    const Eigen::Matrix3d rz = Eigen::AngleAxisd(v[2], Eigen::Vector3d::UnitZ()).toRotationMatrix();
    return about(rz, pivot, Eigen::Vector3d(v[0], v[1], 0));
  };
  // The loss scale from the pairs' median distance at the current estimate.
  auto rescale = [&]() {
    const std::size_t m = pairs_.size();
    (void)cost_at(Eigen::Vector3d::Zero(), nullptr, nullptr, pair_q_.data());
    std::nth_element(pair_q_.begin(), pair_q_.begin() + static_cast<std::ptrdiff_t>(m / 2),
                     pair_q_.begin() + static_cast<std::ptrdiff_t>(m));
    scale2 = std::max(kMinLossScale2, kLossScalePerMedian * pair_q_[m / 2]);
  };
  prior_ = prior_xy_yaw;
  rescale();
  r.cost_before = static_cast<float>(cost_at(Eigen::Vector3d::Zero(), nullptr, nullptr));
  int iters = 0;
  Eigen::Vector3d pending = Eigen::Vector3d::Zero();  // taken since the pairs were last built
  for (int outer = 0; outer < config_.outer_iterations; ++outer) {
    Eigen::Vector3d delta = Eigen::Vector3d::Zero();
    prior_ = prior_xy_yaw + xi;
    if (outer > 0) rescale();
    for (int inner = 0; inner < config_.inner_iterations; ++inner, ++iters) {
      Eigen::Matrix3d h;
      Eigen::Vector3d g;
      const double c0 = cost_at(delta, &h, &g);
      const Eigen::Vector3d step = -h.ldlt().solve(g);
      if (!step.allFinite()) break;
      const double c1 = cost_at(delta + step, nullptr, nullptr);
      if (c1 > c0) break;
      delta += step;
      if (step.head<2>().norm() < 1e-3 && std::abs(step[2]) < 1e-5) break;  // 1 mm, 0.0006°
    }
    // Compose: increments are small, so adding the parameters composes the rotations about the
    // same pivot to first order; the transform itself is rebuilt exactly from xi.
    xi += delta;
    pending += delta;
    if (delta.head<2>().norm() < 1e-3 && std::abs(delta[2]) < 2e-5) break;
    if (outer + 1 < config_.outer_iterations) {
      accumulate(transform_of(xi) * t1, false);
      build_pairs();
      pending.setZero();
      if (pairs_.size() < config_.min_cells) break;
    }
  }
  r.iterations2 = iters;
  r.cells = static_cast<std::uint32_t>(pairs_.size());
  // At the result: the pairs were built before the last step(s) taken, so those are applied.
  prior_ = prior_xy_yaw + xi - pending;
  r.cost_after = static_cast<float>(cost_at(pending, nullptr, nullptr, pair_q_.data()));
  prior_ = prior_xy_yaw + xi;
  {
    // The same pairs' loss at one fixed scale and without the priors: comparable between two
    // runs on one frame from different starts (each run sets its own scale).
    double num = 0.0, den = 0.0;
    for (std::size_t k = 0; k < pairs_.size(); ++k) {
      const double q = pair_q_[k];
      num += pairs_[k].n * q / (1.0 + q / kMinLossScale2);
      den += pairs_[k].n;
    }
    r.fit = den > 0.0 ? static_cast<float>(num / den) : std::numeric_limits<float>::infinity();
  }
  r.tx = static_cast<float>(xi[0]);
  r.ty = static_cast<float>(xi[1]);
  r.yaw_deg = static_cast<float>(xi[2] / kDeg);
  if (!xi.allFinite() || std::hypot(r.tx, r.ty) > config_.max_txy ||
      std::abs(r.yaw_deg) > config_.max_yaw_deg) {
    r.reason = "stage 2 rejected: correction beyond the sanity limits";
    r.tx = r.ty = r.yaw_deg = 0;
    return;
  }
  r.stage2_ok = true;
  r.correction = transform_of(xi) * t1;
}

}  // namespace pitseg::core
