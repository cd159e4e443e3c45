#include "pitseg/sim/primitives.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

namespace pitseg::sim {

namespace {
constexpr double kInf = std::numeric_limits<double>::infinity();

// Smallest root of a t^2 + b t + c = 0 in (tmin, tmax), or -1.
double first_root(double a, double b, double c, double tmin, double tmax) {
  if (std::abs(a) < 1e-14) {
    if (std::abs(b) < 1e-14) return -1.0;
    const double t = -c / b;
    return (t > tmin && t < tmax) ? t : -1.0;
  }
  const double disc = b * b - 4.0 * a * c;
  if (disc < 0.0) return -1.0;
  const double sq = std::sqrt(disc);
  const double q = -0.5 * (b + (b >= 0.0 ? sq : -sq));
  double r1 = q / a;
  double r2 = q != 0.0 ? c / q : r1;
  if (r1 > r2) std::swap(r1, r2);
  if (r1 > tmin && r1 < tmax) return r1;
  if (r2 > tmin && r2 < tmax) return r2;
  return -1.0;
}

// Shape-frame corners for the bounding box.
void shape_bounds(const Shape& s, Eigen::Vector3d& lo, Eigen::Vector3d& hi) {
  Eigen::Vector3d a;
  Eigen::Vector3d b;
  switch (s.kind) {
    case ShapeKind::kBox:
    case ShapeKind::kEllipsoid:
      a = -s.size;
      b = s.size;
      break;
    case ShapeKind::kCylinder:
      a = Eigen::Vector3d(-s.size.x(), -s.size.x(), -s.size.z());
      b = Eigen::Vector3d(s.size.x(), s.size.x(), s.size.z());
      break;
    case ShapeKind::kCone: {
      const double r = std::max(s.size.x(), s.size.y());
      a = Eigen::Vector3d(-r, -r, 0.0);
      b = Eigen::Vector3d(r, r, s.size.z());
      break;
    }
    case ShapeKind::kPolytope:
      a = s.lo;  // set by the builder in the shape frame
      b = s.hi;
      break;
  }
  lo = Eigen::Vector3d::Constant(kInf);
  hi = Eigen::Vector3d::Constant(-kInf);
  for (int k = 0; k < 8; ++k) {
    const Eigen::Vector3d c((k & 1) != 0 ? b.x() : a.x(), (k & 2) != 0 ? b.y() : a.y(),
                            (k & 4) != 0 ? b.z() : a.z());
    const Eigen::Vector3d w = s.rot * c + s.pos;
    lo = lo.cwiseMin(w);
    hi = hi.cwiseMax(w);
  }
}
}  // namespace

bool ray_box(const Eigen::Vector3d& o, const Eigen::Vector3d& inv_d, const Eigen::Vector3d& lo,
             const Eigen::Vector3d& hi, double tmin, double tmax, double& t_enter) noexcept {
  double t0 = tmin;
  double t1 = tmax;
  for (int k = 0; k < 3; ++k) {
    double ta = (lo[k] - o[k]) * inv_d[k];
    double tb = (hi[k] - o[k]) * inv_d[k];
    if (std::isnan(ta) || std::isnan(tb)) {  // parallel ray exactly on a slab plane
      if (o[k] < lo[k] || o[k] > hi[k]) return false;
      continue;
    }
    if (ta > tb) std::swap(ta, tb);
    t0 = std::max(t0, ta);
    t1 = std::min(t1, tb);
    if (t0 > t1) return false;
  }
  t_enter = t0;
  return true;
}

bool intersect_shape(const Shape& s, const Eigen::Vector3d& ow, const Eigen::Vector3d& dw,
                     double tmin, double tmax, ShapeHit& hit) noexcept {
  const Eigen::Vector3d o = s.rot.transpose() * (ow - s.pos);
  const Eigen::Vector3d d = s.rot.transpose() * dw;
  double t = -1.0;
  Eigen::Vector3d n = Eigen::Vector3d::UnitZ();
  switch (s.kind) {
    case ShapeKind::kBox: {
      double t0 = -kInf;
      double t1 = kInf;
      int axis = -1;
      double sign = 1.0;
      for (int k = 0; k < 3; ++k) {
        if (d[k] == 0.0) {
          if (std::abs(o[k]) > s.size[k]) return false;
          continue;
        }
        const double inv = 1.0 / d[k];
        double ta = (-s.size[k] - o[k]) * inv;
        double tb = (s.size[k] - o[k]) * inv;
        double sg = -1.0;
        if (ta > tb) {
          std::swap(ta, tb);
          sg = 1.0;
        }
        if (ta > t0) {
          t0 = ta;
          axis = k;
          sign = sg;
        }
        t1 = std::min(t1, tb);
      }
      if (t0 > t1 || axis < 0 || t0 <= tmin || t0 >= tmax) return false;
      t = t0;
      n = Eigen::Vector3d::Zero();
      n[axis] = sign;
      break;
    }
    case ShapeKind::kPolytope: {
      double t0 = -kInf;
      double t1 = kInf;
      Eigen::Vector3d n0 = Eigen::Vector3d::UnitZ();
      for (const Plane& p : s.planes) {
        const double denom = p.n.dot(d);
        const double dist = p.c - p.n.dot(o);
        if (denom == 0.0) {
          if (dist < 0.0) return false;
          continue;
        }
        const double tp = dist / denom;
        if (denom < 0.0) {
          if (tp > t0) {
            t0 = tp;
            n0 = p.n;
          }
        } else {
          t1 = std::min(t1, tp);
        }
        if (t0 > t1) return false;
      }
      if (t0 <= tmin || t0 >= tmax) return false;
      t = t0;
      n = n0;
      break;
    }
    case ShapeKind::kCylinder: {
      const double r = s.size.x();
      const double h = s.size.z();
      double best = kInf;
      const double a = d.x() * d.x() + d.y() * d.y();
      if (a > 1e-14) {
        const double b = 2.0 * (o.x() * d.x() + o.y() * d.y());
        const double c = o.x() * o.x() + o.y() * o.y() - r * r;
        const double tr = first_root(a, b, c, tmin, tmax);
        if (tr > 0.0) {
          const double z = o.z() + tr * d.z();
          if (z >= -h && z <= h) {
            best = tr;
            n = Eigen::Vector3d(o.x() + tr * d.x(), o.y() + tr * d.y(), 0.0).normalized();
          }
        }
      }
      if (d.z() != 0.0) {
        for (const double zc : {-h, h}) {
          const double tc = (zc - o.z()) / d.z();
          if (tc <= tmin || tc >= tmax || tc >= best) continue;
          const double x = o.x() + tc * d.x();
          const double y = o.y() + tc * d.y();
          if (x * x + y * y <= r * r) {
            best = tc;
            n = Eigen::Vector3d(0.0, 0.0, zc > 0.0 ? 1.0 : -1.0);
          }
        }
      }
      if (best == kInf) return false;
      t = best;
      break;
    }
    case ShapeKind::kEllipsoid: {
      const Eigen::Vector3d inv = s.size.cwiseInverse();
      const Eigen::Vector3d os = o.cwiseProduct(inv);
      const Eigen::Vector3d ds = d.cwiseProduct(inv);
      const double tr = first_root(ds.squaredNorm(), 2.0 * os.dot(ds), os.squaredNorm() - 1.0, tmin, tmax);
      if (tr < 0.0) return false;
      // Only the entering root counts (ignore hits from inside).
      if (os.squaredNorm() < 1.0) return false;
      t = tr;
      const Eigen::Vector3d p = o + tr * d;
      n = p.cwiseProduct(inv).cwiseProduct(inv).normalized();
      break;
    }
    case ShapeKind::kCone: {
      const double r0 = s.size.x();
      const double h = s.size.z();
      const double k = (s.size.y() - r0) / h;
      double best = kInf;
      const double rz = r0 + k * o.z();
      const double a = d.x() * d.x() + d.y() * d.y() - k * k * d.z() * d.z();
      const double b = 2.0 * (o.x() * d.x() + o.y() * d.y() - k * rz * d.z());
      const double c = o.x() * o.x() + o.y() * o.y() - rz * rz;
      // Both roots can lie on the double cone; keep the first one within 0 <= z <= h.
      double tr = first_root(a, b, c, tmin, tmax);
      if (tr > 0.0) {
        const double z = o.z() + tr * d.z();
        if (z < 0.0 || z > h) tr = first_root(a, b, c, tr + 1e-9, tmax);
      }
      if (tr > 0.0) {
        const Eigen::Vector3d p = o + tr * d;
        if (p.z() >= 0.0 && p.z() <= h) {
          best = tr;
          n = Eigen::Vector3d(p.x(), p.y(), -k * (r0 + k * p.z())).normalized();
        }
      }
      if (d.z() != 0.0) {  // base disc
        const double tc = -o.z() / d.z();
        if (tc > tmin && tc < tmax && tc < best) {
          const double x = o.x() + tc * d.x();
          const double y = o.y() + tc * d.y();
          if (x * x + y * y <= r0 * r0) {
            best = tc;
            n = -Eigen::Vector3d::UnitZ();
          }
        }
      }
      if (best == kInf) return false;
      t = best;
      break;
    }
  }
  hit.t = t;
  hit.normal = s.rot * n;
  hit.reflectivity = s.reflectivity;
  hit.retro = s.retro;
  return true;
}

void Model::add(Shape s) {
  shape_bounds(s, s.lo, s.hi);
  if (shapes.empty()) {
    lo = s.lo;
    hi = s.hi;
  } else {
    lo = lo.cwiseMin(s.lo);
    hi = hi.cwiseMax(s.hi);
  }
  shapes.push_back(std::move(s));
}

bool Model::intersect(const Eigen::Vector3d& o, const Eigen::Vector3d& d, double tmin,
                      double tmax, ShapeHit& hit) const noexcept {
  const Eigen::Vector3d inv(1.0 / d.x(), 1.0 / d.y(), 1.0 / d.z());
  double enter = 0.0;
  if (!ray_box(o, inv, lo, hi, tmin, tmax, enter)) return false;
  bool any = false;
  double best = tmax;
  for (const Shape& s : shapes) {
    if (!ray_box(o, inv, s.lo, s.hi, tmin, best, enter)) continue;
    ShapeHit h;
    if (intersect_shape(s, o, d, tmin, best, h)) {
      best = h.t;
      hit = h;
      any = true;
    }
  }
  return any;
}

Shape make_box(const Eigen::Vector3d& lo, const Eigen::Vector3d& hi, float refl, bool retro) {
  Shape s;
  s.kind = ShapeKind::kBox;
  s.pos = 0.5 * (lo + hi);
  s.size = 0.5 * (hi - lo);
  s.reflectivity = refl;
  s.retro = retro;
  return s;
}

Shape make_oriented_box(const Eigen::Vector3d& centre, const Eigen::Matrix3d& rot,
                        const Eigen::Vector3d& half, float refl) {
  Shape s;
  s.kind = ShapeKind::kBox;
  s.pos = centre;
  s.rot = rot;
  s.size = half;
  s.reflectivity = refl;
  return s;
}

Shape make_cylinder(const Eigen::Vector3d& centre, const Eigen::Matrix3d& rot, double radius,
                    double half_len, float refl) {
  Shape s;
  s.kind = ShapeKind::kCylinder;
  s.pos = centre;
  s.rot = rot;
  s.size = Eigen::Vector3d(radius, radius, half_len);
  s.reflectivity = refl;
  return s;
}

Shape make_ellipsoid(const Eigen::Vector3d& centre, const Eigen::Matrix3d& rot,
                     const Eigen::Vector3d& radii, float refl) {
  Shape s;
  s.kind = ShapeKind::kEllipsoid;
  s.pos = centre;
  s.rot = rot;
  s.size = radii;
  s.reflectivity = refl;
  return s;
}

Shape make_cone(const Eigen::Vector3d& base, double r0, double r1, double height, float refl,
                bool retro) {
  Shape s;
  s.kind = ShapeKind::kCone;
  s.pos = base;
  s.size = Eigen::Vector3d(r0, r1, height);
  s.reflectivity = refl;
  s.retro = retro;
  return s;
}

Shape make_prism_x(const std::vector<std::array<double, 2>>& yz, double x0, double x1,
                   float refl) {
  Shape s;
  s.kind = ShapeKind::kPolytope;
  s.reflectivity = refl;
  s.planes.push_back({Eigen::Vector3d::UnitX(), x1});
  s.planes.push_back({-Eigen::Vector3d::UnitX(), -x0});
  double ylo = kInf, yhi = -kInf, zlo = kInf, zhi = -kInf;
  for (std::size_t k = 0; k < yz.size(); ++k) {
    const auto& a = yz[k];
    const auto& b = yz[(k + 1) % yz.size()];
    // Counter-clockwise in (y, z): the outward normal of edge a->b is (dz, -dy).
    Eigen::Vector3d n(0.0, b[1] - a[1], -(b[0] - a[0]));
    n.normalize();
    s.planes.push_back({n, n.y() * a[0] + n.z() * a[1]});
    ylo = std::min(ylo, a[0]);
    yhi = std::max(yhi, a[0]);
    zlo = std::min(zlo, a[1]);
    zhi = std::max(zhi, a[1]);
  }
  s.lo = Eigen::Vector3d(x0, ylo, zlo);
  s.hi = Eigen::Vector3d(x1, yhi, zhi);
  return s;
}

}  // namespace pitseg::sim
