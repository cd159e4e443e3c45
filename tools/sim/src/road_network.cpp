#include "pitseg/sim/road_network.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>
#include <stdexcept>

#include "pitseg/sim/random.hpp"

namespace pitseg::sim {

namespace {
constexpr double kDeg = std::numbers::pi / 180.0;
constexpr double kVerticalCurveM = 30.0;  // grade changes are spread over this length

// Irregular edge offset in [-1, 1]: several octaves from 60 m down to ~4 m.
double wander(std::uint64_t seed, double s) {
  return std::clamp(2.6 * fbm(seed, s, 60.0, 4, 0.55), -1.0, 1.0);
}
}  // namespace

double side_extent(const SideSpec& s) noexcept {
  const double berm_run = s.berm.height_m > 0.0
                              ? 2.0 * s.berm.height_m * (1.0 + s.berm.height_jitter) /
                                        std::tan(s.berm.slope_deg * kDeg) +
                                    s.berm.crest_m
                              : 0.0;
  double e = s.shoulder_m + berm_run + s.setback_m;
  if (s.beyond != Beyond::kFlat) {
    // With an absolute level the bench count is not known here; allow for three.
    const int benches = s.level_m ? std::max(s.benches, 3) : s.benches;
    e += benches * (s.face_height_m / std::tan(s.face_deg * kDeg) + s.bench_width_m);
  }
  return e;
}

Road::Road(const RoadSpec& spec, std::size_t index, std::uint64_t seed, const Road* parent)
    : spec_(spec), parent_(spec.branch ? parent : nullptr), index_(index), seed_(hash_seed(seed, 0x0AD, index)) {
  double x = spec.start_xy[0];
  double y = spec.start_xy[1];
  double h = spec.heading_deg * kDeg;
  double z0 = spec.elevation_m;
  double mouth = 0.0;  // where a branch leaves its parent's running surface
  if (parent != nullptr && spec.branch) {
    const double at = std::clamp(spec.branch->at_m, 0.0, parent->length());
    parent->point(at, x, y);
    h = parent->heading(at) + spec.branch->angle_deg * kDeg;
    z0 = parent->elevation(at);
    const int side = spec.branch->angle_deg >= 0.0 ? 1 : -1;
    const double sin_a = std::max(0.2, std::abs(std::sin(spec.branch->angle_deg * kDeg)));
    mouth = parent->half_width(at, side) / sin_a;
    mouth_ = mouth;
    parent_hint_ = static_cast<std::size_t>(at / kStep);
  }
  for (const auto& seg : spec.segments) length_ += seg.length_m;
  const auto n = static_cast<std::size_t>(std::ceil(length_ / kStep)) + 1;
  x_.resize(n);
  y_.resize(n);
  heading_.resize(n);
  z_.resize(n);
  grade_.resize(n);
  curv_.resize(n);
  // Heading and raw grade by integrating the segments.
  std::vector<double> raw_grade(n);
  std::size_t seg_i = 0;
  double seg_start = 0.0;
  for (std::size_t i = 0; i < n; ++i) {
    const double s = static_cast<double>(i) * kStep;
    while (seg_i + 1 < spec.segments.size() && s >= seg_start + spec.segments[seg_i].length_m) {
      seg_start += spec.segments[seg_i].length_m;
      ++seg_i;
    }
    const SegmentSpec& seg = spec.segments[seg_i];
    const double k = seg.radius_m == 0.0 ? 0.0 : 1.0 / seg.radius_m;
    x_[i] = x;
    y_[i] = y;
    heading_[i] = h;
    curv_[i] = k;
    raw_grade[i] = seg.grade_pct / 100.0;
    // Midpoint rule keeps arcs accurate at 0.5 m steps.
    const double hm = h + 0.5 * k * kStep;
    x += kStep * std::cos(hm);
    y += kStep * std::sin(hm);
    h += k * kStep;
  }
  // Vertical curves: a moving average of the grade, then integrate.
  const auto half = static_cast<std::ptrdiff_t>(kVerticalCurveM / kStep / 2.0);
  for (std::size_t i = 0; i < n; ++i) {
    double sum = 0.0;
    int cnt = 0;
    for (std::ptrdiff_t j = -half; j <= half; ++j) {
      const std::ptrdiff_t k = std::clamp<std::ptrdiff_t>(static_cast<std::ptrdiff_t>(i) + j, 0,
                                                          static_cast<std::ptrdiff_t>(n) - 1);
      sum += raw_grade[static_cast<std::size_t>(k)];
      ++cnt;
    }
    grade_[i] = sum / cnt;
  }
  // A branch leaves its parent level: no grade until it is clear of the parent's surface.
  for (std::size_t i = 0; i < n && mouth > 0.0; ++i) {
    const double s = static_cast<double>(i) * kStep;
    grade_[i] *= smoothstep(mouth * 0.8, mouth + kVerticalCurveM * 0.5, s);
  }
  cos_.resize(n);
  sin_.resize(n);
  for (std::size_t i = 0; i < n; ++i) {
    cos_[i] = std::cos(heading_[i]);
    sin_[i] = std::sin(heading_[i]);
  }
  cot_ = {1.0 / std::tan(spec.left.berm.slope_deg * kDeg), 1.0 / std::tan(spec.right.berm.slope_deg * kDeg),
          1.0 / std::tan(spec.left.face_deg * kDeg), 1.0 / std::tan(spec.right.face_deg * kDeg)};
  z_[0] = z0;
  for (std::size_t i = 1; i < n; ++i) z_[i] = z_[i - 1] + 0.5 * (grade_[i - 1] + grade_[i]) * kStep;

  // Edges, berms, corrugation zones.
  hw_left_.resize(n);
  hw_right_.resize(n);
  berm_left_.resize(n);
  berm_right_.resize(n);
  washboard_.resize(n);
  const std::uint64_t sl = hash_seed(seed_, 1);
  const std::uint64_t sr = hash_seed(seed_, 2);
  const std::uint64_t bl = hash_seed(seed_, 3);
  const std::uint64_t br = hash_seed(seed_, 4);
  const std::uint64_t wb = hash_seed(seed_, 5);
  for (std::size_t i = 0; i < n; ++i) {
    const double s = static_cast<double>(i) * kStep;
    const double flare =
        mouth > 0.0 ? spec.flare_m * (1.0 - smoothstep(mouth, mouth + spec.flare_length_m, s)) : 0.0;
    hw_left_[i] = std::max(1.0, spec.width_m / 2.0 + spec.edge_wander_m * wander(sl, s) + flare);
    hw_right_[i] = std::max(1.0, spec.width_m / 2.0 + spec.edge_wander_m * wander(sr, s) + flare);
    berm_left_[i] = spec.left.berm.height_m *
                    (1.0 + spec.left.berm.height_jitter * std::clamp(1.7 * fbm(bl, s, 25.0, 3), -1.0, 1.0));
    berm_right_[i] = spec.right.berm.height_m *
                     (1.0 + spec.right.berm.height_jitter * std::clamp(1.7 * fbm(br, s, 25.0, 3), -1.0, 1.0));
    // Corrugated stretches: the top washboard_fraction of a slow noise.
    const double f = spec.surface.washboard_fraction;
    if (f <= 0.0) {
      washboard_[i] = 0.0;
    } else {
      const double u = 0.5 + 0.5 * std::clamp(1.7 * fbm(wb, s, 80.0, 2), -1.0, 1.0);  // ~uniform
      washboard_[i] = smoothstep(1.0 - f, std::min(1.0, 1.0 - f + 0.1), u);
    }
  }
  if (spec.lanes_m.empty()) {
    lanes_ = {spec.width_m / 4.0, -spec.width_m / 4.0};
    if (spec.width_m < 14.0) lanes_ = {0.0};
  } else {
    lanes_ = spec.lanes_m;
  }
}

double Road::lerp(const std::vector<double>& v, double s) const noexcept {
  const double u = std::clamp(s / kStep, 0.0, static_cast<double>(v.size() - 1));
  const auto i = std::min(static_cast<std::size_t>(u), v.size() - 2);
  const double t = u - static_cast<double>(i);
  return v[i] + (v[i + 1] - v[i]) * t;
}

void Road::frame(double s, double& x, double& y, double& cos_h, double& sin_h) const noexcept {
  const double sc = std::clamp(s, 0.0, length_);
  const auto i = std::min(static_cast<std::size_t>(sc / kStep), x_.size() - 2);
  const double ds = sc - static_cast<double>(i) * kStep;
  const double c0 = cos_[i];
  const double s0 = sin_[i];
  // Rotations by small angles (<= 0.025 rad at the tightest radius): second-order series.
  const double a = curv_[i] * ds;
  const double ca = 1.0 - 0.5 * a * a;
  cos_h = c0 * ca - s0 * a;
  sin_h = s0 * ca + c0 * a;
  const double hm = 0.5 * a;
  const double cm = 1.0 - 0.5 * hm * hm;
  x = x_[i] + ds * (c0 * cm - s0 * hm);
  y = y_[i] + ds * (s0 * cm + c0 * hm);
}

void Road::point(double s, double& x, double& y) const noexcept {
  double c = 0.0;
  double sn = 0.0;
  frame(s, x, y, c, sn);
  if (s < 0.0 || s > length_) {  // straight extension beyond the ends
    const double ex = s < 0.0 ? s : s - length_;
    x += ex * c;
    y += ex * sn;
  }
}

void Road::to_world(double s, double d, double& x, double& y) const noexcept {
  double c = 0.0;
  double sn = 0.0;
  frame(s, x, y, c, sn);
  if (s < 0.0 || s > length_) {
    const double ex = s < 0.0 ? s : s - length_;
    x += ex * c;
    y += ex * sn;
  }
  x -= d * sn;
  y += d * c;
}

double Road::heading(double s) const noexcept {
  const double sc = std::clamp(s, 0.0, length_);
  const auto i = std::min(static_cast<std::size_t>(sc / kStep), x_.size() - 2);
  return heading_[i] + curv_[i] * (sc - static_cast<double>(i) * kStep);
}
double Road::elevation(double s) const noexcept { return lerp(z_, s); }
double Road::grade(double s) const noexcept { return lerp(grade_, s); }
double Road::curvature(double s) const noexcept { return lerp(curv_, s); }
double Road::half_width(double s, int side) const noexcept {
  return lerp(side > 0 ? hw_left_ : hw_right_, s);
}
double Road::berm_height(double s, int side) const noexcept {
  return lerp(side > 0 ? berm_left_ : berm_right_, s);
}
double Road::washboard_mask(double s) const noexcept { return lerp(washboard_, s); }

double Road::own_design_z(double s, double d) const noexcept {
  return elevation(s) + spec_.crossfall_pct / 100.0 * d - spec_.crown_pct / 100.0 * std::abs(d);
}

double Road::design_z(double s, double d, double x, double y) const noexcept {
  const double own = own_design_z(s, d);
  if (parent_ == nullptr) return own;
  // Intersections are graded to the through road: follow the parent's surface at the mouth.
  const double w = smoothstep(mouth_, mouth_ + kVerticalCurveM * 0.5, s);
  if (w >= 1.0) return own;
  const RoadCoord pc = parent_->project(x, y, parent_hint_);
  const double sp = std::clamp(pc.s, 0.0, parent_->length());
  double xp = 0.0;
  double yp = 0.0;
  parent_->to_world(sp, pc.d, xp, yp);
  const double par = parent_->design_z(sp, pc.d, xp, yp);
  return par + (own - par) * w;
}

RoadCoord Road::project(double x, double y, std::size_t hint) const noexcept {
  // Newton on f(s) = (p - P(s)).T(s) = 0, f'(s) = -(1 - kappa d): exact for arcs, and it
  // converges from any nearby start, so neighbouring points agree on their station.
  double s = static_cast<double>(std::min(hint, x_.size() - 1)) * kStep;
  for (int it = 0; it < 12; ++it) {
    const double sc = std::clamp(s, 0.0, length_);
    double px = 0.0;
    double py = 0.0;
    double c = 0.0;
    double sn = 0.0;
    frame(sc, px, py, c, sn);
    const double t = (x - px) * c + (y - py) * sn;
    const double d = -(x - px) * sn + (y - py) * c;
    const double k = curvature(sc);
    const double step = t / std::max(0.2, 1.0 - k * d);
    s = sc + step;
    if (std::abs(step) < 1e-4 || s < 0.0 || s > length_) break;
  }
  RoadCoord out;
  out.on_span = s >= 0.0 && s <= length_;
  out.s = s;
  double px = 0.0;
  double py = 0.0;
  double c = 0.0;
  double sn = 0.0;
  frame(s, px, py, c, sn);
  if (!out.on_span) {  // along the straight extension beyond the end
    const double ex = s < 0.0 ? s : s - length_;
    px += ex * c;
    py += ex * sn;
  }
  out.d = -(x - px) * sn + (y - py) * c;
  return out;
}

void Road::local_minima(double x, double y, double within, std::size_t max_count,
                        std::vector<std::pair<double, std::size_t>>& out) const {
  out.clear();
  const std::size_t n = x_.size();
  auto d2 = [&](std::size_t i) { return (x - x_[i]) * (x - x_[i]) + (y - y_[i]) * (y - y_[i]); };
  double dmin = std::numeric_limits<double>::max();
  for (std::size_t i = 0; i < n; ++i) dmin = std::min(dmin, d2(i));
  const double lim = (std::sqrt(dmin) + within) * (std::sqrt(dmin) + within);
  double prev = std::numeric_limits<double>::max();
  double cur = d2(0);
  for (std::size_t i = 0; i < n; ++i) {
    const double next = i + 1 < n ? d2(i + 1) : std::numeric_limits<double>::max();
    if (cur <= lim && cur <= prev && cur < next) out.emplace_back(std::sqrt(cur), i);
    prev = cur;
    cur = next;
  }
  std::sort(out.begin(), out.end());
  if (out.size() > max_count) out.resize(max_count);
}

std::size_t Road::nearest_station(double x, double y) const noexcept {
  std::size_t best = 0;
  double bd = std::numeric_limits<double>::max();
  for (std::size_t i = 0; i < x_.size(); ++i) {
    const double d2 = (x - x_[i]) * (x - x_[i]) + (y - y_[i]) * (y - y_[i]);
    if (d2 < bd) {
      bd = d2;
      best = i;
    }
  }
  return best;
}

RoadNetwork::RoadNetwork(const std::vector<RoadSpec>& specs, std::uint64_t seed) {
  roads_.reserve(specs.size());
  for (std::size_t i = 0; i < specs.size(); ++i) {
    const Road* parent = nullptr;
    if (specs[i].branch) parent = &roads_[index_of(specs[i].branch->road)];
    roads_.emplace_back(specs[i], i, seed, parent);
    const RoadSpec& r = specs[i];
    const double hw = r.width_m / 2.0 + r.edge_wander_m + r.flare_m;
    max_extent_ = std::max({max_extent_, hw + side_extent(r.left), hw + side_extent(r.right)});
  }
}

std::size_t RoadNetwork::index_of(const std::string& id) const {
  for (std::size_t i = 0; i < roads_.size(); ++i) {
    if (roads_[i].spec().id == id) return i;
  }
  throw std::out_of_range("unknown road '" + id + "'");
}

}  // namespace pitseg::sim
