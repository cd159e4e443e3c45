#include "pitseg/sim/path.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <stdexcept>

#include "pitseg/sim/random.hpp"

namespace pitseg::sim {

namespace {
constexpr double kJoinBlendM = 30.0;   // smoothing reaches this far from a join
constexpr double kJoinWindowM = 14.0;  // half window of the moving average at a join
constexpr double kCurvWindowM = 4.0;   // curvature smoothing half window
}  // namespace

Path::Path(const RoadNetwork& roads, const std::vector<RouteLeg>& route, double lane_offset) {
  if (route.empty()) throw std::invalid_argument("Path: empty route");
  std::vector<double> joins;  // sample index of each join
  for (const RouteLeg& leg : route) {
    const Road& road = roads.road(leg.road);
    const double from = std::clamp(leg.from_m, 0.0, road.length());
    const double to = leg.to_m < 0.0 ? road.length() : std::clamp(leg.to_m, 0.0, road.length());
    const double dir = to >= from ? 1.0 : -1.0;
    const double d = dir * lane_offset;
    const auto n = static_cast<std::size_t>(std::abs(to - from) / kStep);
    if (!x_.empty()) joins.push_back(static_cast<double>(x_.size()));
    for (std::size_t i = 0; i <= n; ++i) {
      double x = 0.0;
      double y = 0.0;
      road.to_world(from + dir * kStep * static_cast<double>(i), d, x, y);
      // Skip points that double back at a join (the next leg starts inside the last one).
      if (!x_.empty() && std::hypot(x - x_.back(), y - y_.back()) < 0.5 * kStep) continue;
      x_.push_back(x);
      y_.push_back(y);
    }
  }
  // Resample at a uniform spacing (joins may leave uneven gaps).
  std::vector<double> cum(x_.size(), 0.0);
  for (std::size_t i = 1; i < x_.size(); ++i) {
    cum[i] = cum[i - 1] + std::hypot(x_[i] - x_[i - 1], y_[i] - y_[i - 1]);
  }
  std::vector<double> jarc;
  jarc.reserve(joins.size());
  for (const double j : joins) jarc.push_back(cum[static_cast<std::size_t>(j)]);
  const double total = cum.back();
  const auto m = static_cast<std::size_t>(total / kStep) + 1;
  std::vector<double> rx(m), ry(m);
  std::size_t seg = 0;
  for (std::size_t i = 0; i < m; ++i) {
    const double s = std::min(static_cast<double>(i) * kStep, total);
    while (seg + 2 < cum.size() && cum[seg + 1] < s) ++seg;
    const double span = std::max(cum[seg + 1] - cum[seg], 1e-9);
    const double t = std::clamp((s - cum[seg]) / span, 0.0, 1.0);
    rx[i] = x_[seg] + (x_[seg + 1] - x_[seg]) * t;
    ry[i] = y_[seg] + (y_[seg + 1] - y_[seg]) * t;
  }
  // Cut corners at joins: blend towards a moving average near each join.
  x_ = rx;
  y_ = ry;
  if (!jarc.empty()) {
    const auto w = static_cast<std::ptrdiff_t>(kJoinWindowM / kStep);
    for (std::size_t i = 0; i < m; ++i) {
      const double s = static_cast<double>(i) * kStep;
      double dist = 1e9;
      for (const double j : jarc) dist = std::min(dist, std::abs(s - j));
      if (dist > kJoinBlendM) continue;
      double ax = 0.0, ay = 0.0;
      int cnt = 0;
      for (std::ptrdiff_t k = -w; k <= w; ++k) {
        const auto q = std::clamp<std::ptrdiff_t>(static_cast<std::ptrdiff_t>(i) + k, 0,
                                                  static_cast<std::ptrdiff_t>(m) - 1);
        ax += rx[static_cast<std::size_t>(q)];
        ay += ry[static_cast<std::size_t>(q)];
        ++cnt;
      }
      const double b = 1.0 - smoothstep(kJoinBlendM * 0.5, kJoinBlendM, dist);
      x_[i] = rx[i] + (ax / cnt - rx[i]) * b;
      y_[i] = ry[i] + (ay / cnt - ry[i]) * b;
    }
  }
  finish();
}

Path::Path(double x, double y, double heading, double length) {
  const auto n = static_cast<std::size_t>(std::max(length, kStep) / kStep) + 1;
  for (std::size_t i = 0; i < n; ++i) {
    x_.push_back(x + std::cos(heading) * kStep * static_cast<double>(i));
    y_.push_back(y + std::sin(heading) * kStep * static_cast<double>(i));
  }
  finish();
}

void Path::finish() {
  const std::size_t n = x_.size();
  if (n < 2) throw std::invalid_argument("Path: route shorter than one sample");
  h_.assign(n, 0.0);
  k_.assign(n, 0.0);
  for (std::size_t i = 0; i < n; ++i) {
    const std::size_t a = i == 0 ? 0 : i - 1;
    const std::size_t b = std::min(i + 1, n - 1);
    h_[i] = std::atan2(y_[b] - y_[a], x_[b] - x_[a]);
  }
  // Unwrap, then curvature from the heading slope over a window.
  for (std::size_t i = 1; i < n; ++i) {
    while (h_[i] - h_[i - 1] > std::numbers::pi) h_[i] -= 2.0 * std::numbers::pi;
    while (h_[i] - h_[i - 1] < -std::numbers::pi) h_[i] += 2.0 * std::numbers::pi;
  }
  const auto w = static_cast<std::size_t>(kCurvWindowM / kStep);
  for (std::size_t i = 0; i < n; ++i) {
    const std::size_t a = i >= w ? i - w : 0;
    const std::size_t b = std::min(i + w, n - 1);
    k_[i] = b > a ? (h_[b] - h_[a]) / (kStep * static_cast<double>(b - a)) : 0.0;
  }
  length_ = kStep * static_cast<double>(n - 1);
}

void Path::at(double s, double& x, double& y, double& heading) const noexcept {
  const double u = std::clamp(s / kStep, 0.0, static_cast<double>(x_.size() - 1));
  const auto i = std::min(static_cast<std::size_t>(u), x_.size() - 2);
  const double t = u - static_cast<double>(i);
  x = x_[i] + (x_[i + 1] - x_[i]) * t;
  y = y_[i] + (y_[i + 1] - y_[i]) * t;
  heading = h_[i] + (h_[i + 1] - h_[i]) * t;
}

double Path::curvature(double s) const noexcept {
  const double u = std::clamp(s / kStep, 0.0, static_cast<double>(k_.size() - 1));
  return k_[static_cast<std::size_t>(u)];
}

std::vector<double> Path::speed_profile(double cruise, double start, double lat_acc,
                                        double accel) const {
  const std::size_t n = x_.size();
  std::vector<double> v(n);
  for (std::size_t i = 0; i < n; ++i) {
    const double k = std::abs(k_[i]);
    v[i] = k > 1e-6 ? std::min(cruise, std::sqrt(lat_acc / k)) : cruise;
  }
  v.back() = 0.0;
  for (std::size_t i = n - 1; i-- > 0;) {
    v[i] = std::min(v[i], std::sqrt(v[i + 1] * v[i + 1] + 2.0 * accel * kStep));
  }
  v[0] = std::min(v[0], start);
  for (std::size_t i = 1; i < n; ++i) {
    v[i] = std::min(v[i], std::sqrt(v[i - 1] * v[i - 1] + 2.0 * accel * kStep));
  }
  return v;
}

}  // namespace pitseg::sim
