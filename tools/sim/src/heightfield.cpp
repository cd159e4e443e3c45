#include "pitseg/sim/heightfield.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>

namespace pitseg::sim {

namespace {
constexpr double kInf = std::numeric_limits<double>::infinity();
constexpr double kStepEps = 1e-7;  // metres past a node boundary
constexpr int kMaxLevel = 8;
}  // namespace

Heightfield::Heightfield(double x0, double y0, double cell, std::size_t cells_x,
                         std::size_t cells_y)
    : x0_(x0), y0_(y0), cell_(cell), nx_(cells_x), ny_(cells_y) {
  if (cells_x < 2 || cells_y < 2 || !(cell > 0.0)) {
    throw std::invalid_argument("Heightfield: need at least 2 x 2 cells and a positive cell size");
  }
  const std::size_t n = (nx_ + 1) * (ny_ + 1);
  h_.assign(n, 0.0F);
  sem_.assign(n, 0);
  flags_.assign(n, 0);
}

void Heightfield::build_mips() {
  mips_.assign(1, {});
  mip_w_.assign(1, 0);
  mip_h_.assign(1, 0);
  // Level 1 straight from the nodes: cell block [2I, 2I+2] x [2J, 2J+2] (nodes inclusive).
  std::size_t w = (nx_ + 1) / 2;
  std::size_t hgt = (ny_ + 1) / 2;
  std::vector<float> m(w * hgt);
  for (std::size_t cj = 0; cj < hgt; ++cj) {
    for (std::size_t ci = 0; ci < w; ++ci) {
      float v = -std::numeric_limits<float>::max();
      for (std::size_t j = 2 * cj; j <= std::min(2 * cj + 2, ny_); ++j) {
        for (std::size_t i = 2 * ci; i <= std::min(2 * ci + 2, nx_); ++i) v = std::max(v, h_[index(i, j)]);
      }
      m[cj * w + ci] = v;
    }
  }
  mips_.push_back(std::move(m));
  mip_w_.push_back(w);
  mip_h_.push_back(hgt);
  int level = 1;
  while (level < kMaxLevel && (w > 4 || hgt > 4)) {
    const std::size_t w2 = (w + 1) / 2;
    const std::size_t h2 = (hgt + 1) / 2;
    std::vector<float> m2(w2 * h2);
    const std::vector<float>& prev = mips_.back();
    for (std::size_t cj = 0; cj < h2; ++cj) {
      for (std::size_t ci = 0; ci < w2; ++ci) {
        float v = -std::numeric_limits<float>::max();
        for (std::size_t j = 2 * cj; j < std::min(2 * cj + 2, hgt); ++j) {
          for (std::size_t i = 2 * ci; i < std::min(2 * ci + 2, w); ++i) v = std::max(v, prev[j * w + i]);
        }
        m2[cj * w2 + ci] = v;
      }
    }
    mips_.push_back(std::move(m2));
    mip_w_.push_back(w2);
    mip_h_.push_back(h2);
    w = w2;
    hgt = h2;
    ++level;
  }
  top_ = level;
  max_h_ = static_cast<double>(*std::max_element(h_.begin(), h_.end()));
}

bool Heightfield::contains(double x, double y) const noexcept {
  const double gx = (x - x0_) / cell_;
  const double gy = (y - y0_) / cell_;
  return gx >= 0.0 && gy >= 0.0 && gx <= static_cast<double>(nx_) && gy <= static_cast<double>(ny_);
}

double Heightfield::height(double x, double y) const noexcept {
  const double gx = std::clamp((x - x0_) / cell_, 0.0, static_cast<double>(nx_));
  const double gy = std::clamp((y - y0_) / cell_, 0.0, static_cast<double>(ny_));
  const auto i = std::min(static_cast<std::size_t>(gx), nx_ - 1);
  const auto j = std::min(static_cast<std::size_t>(gy), ny_ - 1);
  const double u = gx - static_cast<double>(i);
  const double v = gy - static_cast<double>(j);
  const double h00 = static_cast<double>(h_[index(i, j)]);
  const double h10 = static_cast<double>(h_[index(i + 1, j)]);
  const double h01 = static_cast<double>(h_[index(i, j + 1)]);
  const double h11 = static_cast<double>(h_[index(i + 1, j + 1)]);
  return h00 * (1 - u) * (1 - v) + h10 * u * (1 - v) + h01 * (1 - u) * v + h11 * u * v;
}

std::size_t Heightfield::nearest_node(double x, double y) const noexcept {
  const double gx = std::clamp((x - x0_) / cell_ + 0.5, 0.0, static_cast<double>(nx_));
  const double gy = std::clamp((y - y0_) / cell_ + 0.5, 0.0, static_cast<double>(ny_));
  return index(static_cast<std::size_t>(gx), static_cast<std::size_t>(gy));
}

bool Heightfield::cell_hit(std::size_t i, std::size_t j, const double og[3], const double dg[3],
                           double ta, double tb, TerrainHit& hit) const noexcept {
  const double h00 = static_cast<double>(h_[index(i, j)]);
  const double h10 = static_cast<double>(h_[index(i + 1, j)]);
  const double h01 = static_cast<double>(h_[index(i, j + 1)]);
  const double h11 = static_cast<double>(h_[index(i + 1, j + 1)]);
  const double za = og[2] + ta * dg[2];
  const double zb = og[2] + tb * dg[2];
  if (std::min(za, zb) > std::max({h00, h10, h01, h11})) return false;
  const double ua = og[0] + ta * dg[0] - static_cast<double>(i);
  const double va = og[1] + ta * dg[1] - static_cast<double>(j);
  const double a = h10 - h00;
  const double b = h01 - h00;
  const double c = h00 - h10 - h01 + h11;
  // f(tau) = z(tau) - h(u(tau), v(tau)) = qc + qb tau + qa tau^2
  const double qc = za - (h00 + a * ua + b * va + c * ua * va);
  const double qb = dg[2] - (a * dg[0] + b * dg[1] + c * (ua * dg[1] + va * dg[0]));
  const double qa = -c * dg[0] * dg[1];
  const double tau_max = tb - ta;
  double tau = -1.0;
  if (qc <= 0.0) {
    tau = 0.0;
  } else if (std::abs(qa) < 1e-12) {
    if (qb < 0.0) tau = -qc / qb;
  } else {
    const double disc = qb * qb - 4.0 * qa * qc;
    if (disc >= 0.0) {
      const double sq = std::sqrt(disc);
      const double q = -0.5 * (qb + (qb >= 0.0 ? sq : -sq));
      double r1 = q / qa;
      double r2 = q != 0.0 ? qc / q : kInf;
      if (r1 > r2) std::swap(r1, r2);
      if (r1 >= 0.0) {
        tau = r1;
      } else if (r2 >= 0.0) {
        tau = r2;
      }
    }
  }
  if (tau < 0.0 || tau > tau_max) return false;
  const double u = std::clamp(ua + dg[0] * tau, 0.0, 1.0);
  const double v = std::clamp(va + dg[1] * tau, 0.0, 1.0);
  const double hx = (a + c * v) / cell_;
  const double hy = (b + c * u) / cell_;
  const double inv = 1.0 / std::sqrt(hx * hx + hy * hy + 1.0);
  hit.t = ta + tau;
  hit.nx = -hx * inv;
  hit.ny = -hy * inv;
  hit.nz = inv;
  hit.node = index(i + (u >= 0.5 ? 1 : 0), j + (v >= 0.5 ? 1 : 0));
  return true;
}

bool Heightfield::cast(const double o[3], const double d[3], double tmin, double tmax,
                       TerrainHit& hit) const noexcept {
  const double inv_c = 1.0 / cell_;
  const double og[3] = {(o[0] - x0_) * inv_c, (o[1] - y0_) * inv_c, o[2]};
  const double dg[3] = {d[0] * inv_c, d[1] * inv_c, d[2]};
  double t0 = tmin;
  double t1 = tmax;
  // Clip to the grid rectangle.
  const double lim[2] = {static_cast<double>(nx_), static_cast<double>(ny_)};
  for (int k = 0; k < 2; ++k) {
    if (dg[k] == 0.0) {
      if (og[k] < 0.0 || og[k] > lim[k]) return false;
      continue;
    }
    double ta = (0.0 - og[k]) / dg[k];
    double tb = (lim[k] - og[k]) / dg[k];
    if (ta > tb) std::swap(ta, tb);
    t0 = std::max(t0, ta);
    t1 = std::min(t1, tb);
  }
  // Nothing to hit above the highest point.
  if (dg[2] >= 0.0) {
    if (og[2] + t0 * dg[2] > max_h_) return false;
  } else {
    const double tz = (max_h_ - og[2]) / dg[2];
    t0 = std::max(t0, tz);
  }
  if (t0 >= t1) return false;

  const double inv_dx = dg[0] != 0.0 ? 1.0 / dg[0] : kInf;
  const double inv_dy = dg[1] != 0.0 ? 1.0 / dg[1] : kInf;
  int level = top_;
  double t = t0;
  while (t < t1) {
    const double px = og[0] + t * dg[0];
    const double py = og[1] + t * dg[1];
    const auto lu = static_cast<std::size_t>(level);
    const double size = static_cast<double>(std::size_t{1} << lu);
    const auto ci = static_cast<std::size_t>(
        std::clamp(std::floor(px / size), 0.0, static_cast<double>(mip_w_[lu] - 1)));
    const auto cj = static_cast<std::size_t>(
        std::clamp(std::floor(py / size), 0.0, static_cast<double>(mip_h_[lu] - 1)));
    const double bx = dg[0] > 0.0 ? static_cast<double>(ci + 1) * size : static_cast<double>(ci) * size;
    const double by = dg[1] > 0.0 ? static_cast<double>(cj + 1) * size : static_cast<double>(cj) * size;
    const double tx = dg[0] != 0.0 ? (bx - og[0]) * inv_dx : kInf;
    const double ty = dg[1] != 0.0 ? (by - og[1]) * inv_dy : kInf;
    const double te = std::min({tx, ty, t1});
    const double zlo = dg[2] < 0.0 ? og[2] + te * dg[2] : og[2] + t * dg[2];
    if (zlo > static_cast<double>(mip(level, ci, cj))) {
      t = std::max(te, t) + kStepEps;
      if (level < top_) ++level;
      continue;
    }
    if (level > 1) {
      --level;
      continue;
    }
    // Level 1 node: walk its cells (at most 3 or 4) with a DDA.
    auto i = static_cast<std::size_t>(std::clamp(std::floor(px), 0.0, static_cast<double>(nx_ - 1)));
    auto j = static_cast<std::size_t>(std::clamp(std::floor(py), 0.0, static_cast<double>(ny_ - 1)));
    double tc0 = t;
    for (int guard = 0; guard < 8; ++guard) {
      const double cx = dg[0] > 0.0 ? static_cast<double>(i + 1) : static_cast<double>(i);
      const double cy = dg[1] > 0.0 ? static_cast<double>(j + 1) : static_cast<double>(j);
      const double tcx = dg[0] != 0.0 ? (cx - og[0]) * inv_dx : kInf;
      const double tcy = dg[1] != 0.0 ? (cy - og[1]) * inv_dy : kInf;
      const double tc = std::min({tcx, tcy, te});
      if (cell_hit(i, j, og, dg, tc0, std::max(tc, tc0), hit)) return true;
      if (tc >= te) break;
      if (tcx < tcy) {
        if (dg[0] > 0.0) {
          if (i + 1 >= nx_) break;
          ++i;
        } else {
          if (i == 0) break;
          --i;
        }
      } else {
        if (dg[1] > 0.0) {
          if (j + 1 >= ny_) break;
          ++j;
        } else {
          if (j == 0) break;
          --j;
        }
      }
      tc0 = tc;
    }
    t = std::max(te, t) + kStepEps;
  }
  return false;
}

}  // namespace pitseg::sim
