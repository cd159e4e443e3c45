#include "pitseg/sim/object_scene.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>

#include "pitseg/sim/models.hpp"
#include "pitseg/sim/random.hpp"
#include "pitseg/sim/vehicle_motion.hpp"

namespace pitseg::sim {

namespace {
constexpr double kDeg = std::numbers::pi / 180.0;
constexpr double kInf = std::numeric_limits<double>::infinity();

double distance_to_paths(const std::vector<const Path*>& paths, double x, double y) {
  double best = kInf;
  for (const Path* p : paths) {
    const auto& xs = p->xs();
    const auto& ys = p->ys();
    for (std::size_t i = 0; i < xs.size(); i += 4) {  // every metre
      best = std::min(best, std::hypot(xs[i] - x, ys[i] - y));
    }
  }
  return best;
}
}  // namespace

ObjectScene::ObjectScene(const Scenario& scenario, const RoadNetwork& roads,
                         const Heightfield& terrain, std::uint64_t seed,
                         const std::vector<const Path*>& keep_out, double clearance)
    : roads_(roads), terrain_(terrain) {
  for (std::size_t oi = 0; oi < scenario.objects.size(); ++oi) {
    const ObjectSpec& spec = scenario.objects[oi];
    Rng rng(hash_seed(seed, 0x0B1EC7, oi));
    for (int copy = 0; copy < spec.count; ++copy) {
      double size = spec.size_m > 0.0 ? spec.size_m
                                      : rng.uniform(spec.size_range_m[0], spec.size_range_m[1]);
      ObjectInstance inst;
      inst.type = spec.type;
      inst.in_survey = spec.in_survey;
      inst.speed = spec.speed_mps;
      double x = 0.0;
      double y = 0.0;
      double yaw = spec.heading_deg * kDeg;
      if (!spec.road.empty()) {
        const Road& road = roads.road(spec.road);
        double s = spec.at_m + spec.spacing_m * copy;
        double d = spec.offset_m;
        if (spec.scatter) {
          for (int attempt = 0; attempt < 20; ++attempt) {
            s = rng.uniform(spec.at_m, std::min(spec.to_m, road.length()));
            d = rng.uniform(-road.half_width(s, -1) + 0.4, road.half_width(s, 1) - 0.4);
            road.to_world(s, d, x, y);
            if (distance_to_paths(keep_out, x, y) > clearance + size / 2.0) break;
          }
          yaw = rng.uniform(0.0, 2.0 * std::numbers::pi);
        }
        road.to_world(s, d, x, y);
        inst.road = road.index();
        inst.s0 = s;
        inst.offset = d;
        inst.dir = std::abs(std::remainder(spec.heading_deg, 360.0)) > 90.0 ? -1.0 : 1.0;
        inst.yaw_offset = spec.scatter ? yaw : spec.heading_deg * kDeg;
        if (!spec.scatter) yaw = road.heading(s) + inst.yaw_offset;
        if (spec.speed_mps > 0.0) inst.motion = ObjectInstance::Motion::kRoad;
      } else {
        x = (*spec.at_xy)[0] + std::cos(yaw) * spec.spacing_m * copy;
        y = (*spec.at_xy)[1] + std::sin(yaw) * spec.spacing_m * copy;
        inst.x0 = x;
        inst.y0 = y;
        inst.heading = yaw;
        if (spec.speed_mps > 0.0) inst.motion = ObjectInstance::Motion::kLine;
      }
      Model m = make_model(spec.type, size, rng);
      inst.model = models_.size();
      models_.push_back(std::move(m));
      // Static pose now; moving objects are posed on demand.
      inst.x0 = x;
      inst.y0 = y;
      inst.heading = yaw;
      pose(inst, 0.0, inst.rot, inst.pos);
      instances_.push_back(inst);
    }
  }
}

void ObjectScene::pose(const ObjectInstance& inst, double t, Eigen::Matrix3d& rot,
                       Eigen::Vector3d& pos) const {
  if (inst.motion == ObjectInstance::Motion::kStatic && t != 0.0) {
    rot = inst.rot;
    pos = inst.pos;
    return;
  }
  double x = inst.x0;
  double y = inst.y0;
  double yaw = inst.heading;
  if (inst.motion == ObjectInstance::Motion::kRoad) {
    const Road& road = roads_.roads()[inst.road];
    const double s = std::clamp(inst.s0 + inst.dir * inst.speed * t, 0.0, road.length());
    road.to_world(s, inst.offset, x, y);
    yaw = road.heading(s) + inst.yaw_offset;
  } else if (inst.motion == ObjectInstance::Motion::kLine) {
    x = inst.x0 + std::cos(inst.heading) * inst.speed * t;
    y = inst.y0 + std::sin(inst.heading) * inst.speed * t;
  }
  const Model& m = models_[inst.model];
  double z = 0.0;
  if (inst.type == ObjectType::kPerson) {
    rot = Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()).toRotationMatrix();
    z = terrain_.height(x, y);
  } else if (m.wheelbase > 0.0) {
    rest_on_terrain(terrain_, x, y, yaw, m.wheelbase, m.track, false, rot, z);
  } else {
    const double len = std::max(0.2, 0.8 * (m.hi.x() - m.lo.x()));
    const double wid = std::max(0.2, 0.8 * (m.hi.y() - m.lo.y()));
    rest_on_terrain(terrain_, x, y, yaw, len, wid, false, rot, z);
  }
  pos = Eigen::Vector3d(x, y, z);
}

void ObjectScene::prepare(double t0, double t1, bool survey, FrameObjects& out) const {
  out.t0 = t0;
  out.t1 = t1;
  out.active.clear();
  for (std::size_t i = 0; i < instances_.size(); ++i) {
    const ObjectInstance& inst = instances_[i];
    if (survey && !inst.in_survey) continue;
    FrameObjects::Active a;
    a.instance = static_cast<std::uint32_t>(i);
    pose(inst, t0, a.r0, a.p0);
    pose(inst, t1, a.r1, a.p1);
    const Model& m = models_[inst.model];
    a.lo = Eigen::Vector3d::Constant(kInf);
    a.hi = Eigen::Vector3d::Constant(-kInf);
    for (int k = 0; k < 16; ++k) {
      const Eigen::Vector3d c((k & 1) != 0 ? m.hi.x() : m.lo.x(), (k & 2) != 0 ? m.hi.y() : m.lo.y(),
                              (k & 4) != 0 ? m.hi.z() : m.lo.z());
      const Eigen::Vector3d w = (k & 8) != 0 ? a.r1 * c + a.p1 : a.r0 * c + a.p0;
      a.lo = a.lo.cwiseMin(w);
      a.hi = a.hi.cwiseMax(w);
    }
    a.lo -= Eigen::Vector3d::Constant(0.01);
    a.hi += Eigen::Vector3d::Constant(0.01);
    out.active.push_back(a);
  }
  out.gx0 = terrain_.x0();
  out.gy0 = terrain_.y0();
  const double wx = terrain_.cell() * static_cast<double>(terrain_.nodes_x() - 1);
  const double wy = terrain_.cell() * static_cast<double>(terrain_.nodes_y() - 1);
  out.gw = static_cast<std::size_t>(wx / kGridCell) + 1;
  out.gh = static_cast<std::size_t>(wy / kGridCell) + 1;
  out.offsets.assign(out.gw * out.gh + 1, 0);
  auto cells = [&](const FrameObjects::Active& a, auto&& fn) {
    const auto clampi = [](double v, std::size_t n) {
      return static_cast<std::size_t>(std::clamp(v, 0.0, static_cast<double>(n - 1)));
    };
    const std::size_t i0 = clampi((a.lo.x() - out.gx0) / kGridCell, out.gw);
    const std::size_t i1 = clampi((a.hi.x() - out.gx0) / kGridCell, out.gw);
    const std::size_t j0 = clampi((a.lo.y() - out.gy0) / kGridCell, out.gh);
    const std::size_t j1 = clampi((a.hi.y() - out.gy0) / kGridCell, out.gh);
    for (std::size_t j = j0; j <= j1; ++j) {
      for (std::size_t i = i0; i <= i1; ++i) fn(j * out.gw + i);
    }
  };
  for (const auto& a : out.active) cells(a, [&](std::size_t c) { ++out.offsets[c + 1]; });
  for (std::size_t c = 0; c < out.gw * out.gh; ++c) out.offsets[c + 1] += out.offsets[c];
  out.items.assign(out.offsets.back(), 0);
  std::vector<std::uint32_t> fill(out.offsets.begin(), out.offsets.end() - 1);
  for (std::size_t k = 0; k < out.active.size(); ++k) {
    cells(out.active[k], [&](std::size_t c) { out.items[fill[c]++] = static_cast<std::uint32_t>(k); });
  }
  out.stamp.assign(out.active.size(), 0);
  out.ray = 0;
}

bool ObjectScene::cast(const FrameObjects& f, const Eigen::Vector3d& o, const Eigen::Vector3d& d,
                       double tmin, double tmax, double tf, ObjectHit& hit) const noexcept {
  if (f.active.empty()) return false;
  if (++f.ray == 0) {
    std::fill(f.stamp.begin(), f.stamp.end(), 0U);
    f.ray = 1;
  }
  const double span = f.t1 - f.t0;
  const double alpha = span > 0.0 ? std::clamp((tf - f.t0) / span, 0.0, 1.0) : 0.0;
  const Eigen::Vector3d inv(1.0 / d.x(), 1.0 / d.y(), 1.0 / d.z());
  double best = tmax;
  bool any = false;
  auto test_cell = [&](std::size_t cell) {
    for (std::uint32_t k = f.offsets[cell]; k < f.offsets[cell + 1]; ++k) {
      const std::uint32_t ai = f.items[k];
      if (f.stamp[ai] == f.ray) continue;
      f.stamp[ai] = f.ray;
      const FrameObjects::Active& a = f.active[ai];
      double enter = 0.0;
      if (!ray_box(o, inv, a.lo, a.hi, tmin, best, enter)) continue;
      const Eigen::Matrix3d r = a.r0 + (a.r1 - a.r0) * alpha;
      const Eigen::Vector3d p = a.p0 + (a.p1 - a.p0) * alpha;
      const Eigen::Vector3d ol = r.transpose() * (o - p);
      const Eigen::Vector3d dl = r.transpose() * d;
      const ObjectInstance& inst = instances_[a.instance];
      ShapeHit sh;
      if (models_[inst.model].intersect(ol, dl, tmin, best, sh)) {
        best = sh.t;
        hit.t = sh.t;
        hit.normal = (r * sh.normal).normalized();
        hit.reflectivity = sh.reflectivity;
        hit.retro = sh.retro;
        hit.semantic = models_[inst.model].semantic;
        hit.instance = a.instance;
        any = true;
      }
    }
  };
  // 2-D DDA over the grid from tmin until the best hit so far.
  const double gx = (o.x() - f.gx0) / kGridCell;
  const double gy = (o.y() - f.gy0) / kGridCell;
  const double dx = d.x() / kGridCell;
  const double dy = d.y() / kGridCell;
  double t0 = tmin;
  double t1 = tmax;
  const double lim[2] = {static_cast<double>(f.gw), static_cast<double>(f.gh)};
  const double og[2] = {gx, gy};
  const double dg[2] = {dx, dy};
  for (int k = 0; k < 2; ++k) {
    if (dg[k] == 0.0) {
      if (og[k] < 0.0 || og[k] >= lim[k]) return false;
      continue;
    }
    double ta = (0.0 - og[k]) / dg[k];
    double tb = (lim[k] - og[k]) / dg[k];
    if (ta > tb) std::swap(ta, tb);
    t0 = std::max(t0, ta);
    t1 = std::min(t1, tb);
  }
  if (t0 >= t1) return false;
  const double px = gx + t0 * dx;
  const double py = gy + t0 * dy;
  auto i = static_cast<std::ptrdiff_t>(std::clamp(std::floor(px), 0.0, lim[0] - 1.0));
  auto j = static_cast<std::ptrdiff_t>(std::clamp(std::floor(py), 0.0, lim[1] - 1.0));
  const std::ptrdiff_t si = dx > 0.0 ? 1 : -1;
  const std::ptrdiff_t sj = dy > 0.0 ? 1 : -1;
  const double tdx = dx != 0.0 ? std::abs(1.0 / dx) : kInf;
  const double tdy = dy != 0.0 ? std::abs(1.0 / dy) : kInf;
  double tnx = dx != 0.0 ? ((static_cast<double>(i) + (dx > 0.0 ? 1.0 : 0.0)) - gx) / dx : kInf;
  double tny = dy != 0.0 ? ((static_cast<double>(j) + (dy > 0.0 ? 1.0 : 0.0)) - gy) / dy : kInf;
  const auto gw = static_cast<std::ptrdiff_t>(f.gw);
  const auto gh = static_cast<std::ptrdiff_t>(f.gh);
  double tcell = t0;
  while (i >= 0 && j >= 0 && i < gw && j < gh && tcell < std::min(t1, best)) {
    test_cell(static_cast<std::size_t>(j * gw + i));
    if (tnx < tny) {
      tcell = tnx;
      tnx += tdx;
      i += si;
    } else {
      tcell = tny;
      tny += tdy;
      j += sj;
    }
  }
  return any;
}

}  // namespace pitseg::sim
