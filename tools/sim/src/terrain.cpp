#include "pitseg/sim/terrain.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>
#include <thread>

#include "pitseg/sim/random.hpp"

namespace pitseg::sim {

namespace {
constexpr double kDeg = std::numbers::pi / 180.0;
constexpr double kBucket = 4.0;        // pothole hash bucket, m
constexpr double kHintCell = 4.0;      // coarse station-hint grid, m
constexpr std::uint8_t kToeBit = 0x40; // temporary flag during the build
constexpr double kMicroWavelength = 0.15;
constexpr double kBlendTau = 2.0;      // m: off-road profiles of roads this much farther fade out
constexpr double kEdgeOwnership = 1e-3; // at its own edge a profile outweighs others ~1000:1
constexpr double kLegWindow = 40.0;    // m: road legs this much farther than the nearest are kept

enum Stream : std::uint64_t {
  kUndulation = 11,
  kMicro,
  kRuts,
  kWashPhase,
  kBermNoise,
  kFaceNoise,
  kFloorNoise,
  kPotholes,
  kPuddles,
  kPileNoise,
};
}  // namespace

// Noise fields of one point, evaluated once however many road profiles use them.
struct TerrainModel::NodeNoise {
  double rock_v = 0.0, floor_v = 0.0, jitter_v = 0.0;
  bool has_rock = false, has_floor = false, has_jitter = false;
  double rock(std::uint64_t seed, double x, double y) {
    if (!has_rock) rock_v = fbm(hash_seed(seed, kBermNoise), x, y, 0.8, 2);
    has_rock = true;
    return rock_v;
  }
  double floor(std::uint64_t seed, double x, double y) {
    if (!has_floor) floor_v = fbm(hash_seed(seed, kFloorNoise), x, y, 1.5, 2);
    has_floor = true;
    return floor_v;
  }
  double jitter(std::uint64_t seed, double x, double y) {
    if (!has_jitter) jitter_v = std::clamp(1.6 * fbm(hash_seed(seed, kFaceNoise), x, y, 6.0, 3), -1.0, 1.0);
    has_jitter = true;
    return jitter_v;
  }
};

TerrainModel::TerrainModel(const Scenario& scenario, const RoadNetwork& roads, std::uint64_t seed)
    : scenario_(scenario), roads_(roads), seed_(hash_seed(seed, 0x7E44A1)) {
  // Potholes: most of them in the wheel tracks.
  for (const Road& road : roads_.roads()) {
    const SurfaceSpec& sf = road.spec().surface;
    Rng rng(hash_seed(seed_, kPotholes, road.index()));
    const double area = road.length() * road.spec().width_m;
    const double lambda = sf.pothole_density * area / 100.0;
    const auto n = static_cast<std::size_t>(std::floor(lambda + rng.uniform()));
    for (std::size_t k = 0; k < n; ++k) {
      const double s = rng.uniform(0.0, road.length());
      double d = 0.0;
      if (rng.uniform() < 0.6) {
        const auto& lanes = road.lanes();
        const double lane = lanes[rng.below(lanes.size())];
        const double wheel = (rng.uniform() < 0.5 ? -0.5 : 0.5) * sf.rut_spacing_m;
        d = lane + wheel + rng.normal(0.0, 0.3);
      } else {
        d = rng.uniform(-road.half_width(s, -1) + 0.5, road.half_width(s, 1) - 0.5);
      }
      Pothole p{};
      road.to_world(s, d, p.x, p.y);
      p.r = rng.uniform(sf.pothole_radius_min_m, sf.pothole_radius_max_m);
      p.depth = sf.pothole_depth_m * rng.uniform(0.5, 1.5);
      potholes_.push_back(p);
    }
  }
  if (!potholes_.empty()) {
    double x0 = std::numeric_limits<double>::max(), y0 = x0, x1 = -x0, y1 = -x0;
    for (const auto& p : potholes_) {
      x0 = std::min(x0, p.x - p.r);
      y0 = std::min(y0, p.y - p.r);
      x1 = std::max(x1, p.x + p.r);
      y1 = std::max(y1, p.y + p.r);
    }
    hash_x0_ = x0;
    hash_y0_ = y0;
    hash_w_ = static_cast<std::size_t>((x1 - x0) / kBucket) + 1;
    hash_h_ = static_cast<std::size_t>((y1 - y0) / kBucket) + 1;
    buckets_.assign(hash_w_ * hash_h_, {});
    for (std::size_t k = 0; k < potholes_.size(); ++k) {
      const auto& p = potholes_[k];
      const auto i0 = static_cast<std::size_t>((p.x - p.r - x0) / kBucket);
      const auto i1 = static_cast<std::size_t>((p.x + p.r - x0) / kBucket);
      const auto j0 = static_cast<std::size_t>((p.y - p.r - y0) / kBucket);
      const auto j1 = static_cast<std::size_t>((p.y + p.r - y0) / kBucket);
      for (std::size_t j = j0; j <= std::min(j1, hash_h_ - 1); ++j) {
        for (std::size_t i = i0; i <= std::min(i1, hash_w_ - 1); ++i) {
          buckets_[j * hash_w_ + i].push_back(static_cast<std::uint32_t>(k));
        }
      }
    }
  }
  // Puddles: the listed ones, then random ones (often in the ruts).
  auto add_puddle = [&](const Road& road, double s, double d, double len, double wid) {
    Puddle p{};
    road.to_world(s, d, p.x, p.y);
    const double h = road.heading(s);
    p.c = std::cos(h);
    p.s = std::sin(h);
    p.a = len / 2.0;
    p.b = wid / 2.0;
    p.level = road.design_z(s, d, p.x, p.y) +
              road.spec().surface.undulation_m *
                  fbm(hash_seed(seed_, kUndulation), p.x, p.y,
                      road.spec().surface.undulation_wavelength_m, 3) -
              0.02;
    puddles_.push_back(p);
  };
  for (const auto& ps : scenario.puddles) {
    const Road& road = roads_.road(ps.road);
    add_puddle(road, ps.at_m, ps.offset_m, ps.length_m, ps.width_m);
  }
  for (const Road& road : roads_.roads()) {
    const SurfaceSpec& sf = road.spec().surface;
    Rng rng(hash_seed(seed_, kPuddles, road.index()));
    const double lambda = sf.puddle_density * road.length() * road.spec().width_m / 1000.0;
    const auto n = static_cast<std::size_t>(std::floor(lambda + rng.uniform()));
    for (std::size_t k = 0; k < n; ++k) {
      const double s = rng.uniform(0.0, road.length());
      const double d = rng.uniform(-road.half_width(s, -1) + 1.5, road.half_width(s, 1) - 1.5);
      add_puddle(road, s, d, rng.uniform(1.5, 6.0), rng.uniform(1.0, 3.0));
    }
  }
  // Piles sit on whatever terrain is at their centre.
  StationHints hints;
  for (const auto& ps : scenario.piles) {
    station_hints(ps.at_xy[0], ps.at_xy[1], hints);
    const TerrainSample base = sample_no_piles(ps.at_xy[0], ps.at_xy[1], hints);
    piles_.push_back({ps.at_xy[0], ps.at_xy[1], ps.radius_m, ps.height_m, base.z});
  }
}

void TerrainModel::station_hints(double x, double y, StationHints& hints) const {
  const auto& rs = roads_.roads();
  hints.resize(rs.size());
  std::vector<std::pair<double, std::size_t>> minima;
  for (std::size_t r = 0; r < rs.size(); ++r) {
    rs[r].local_minima(x, y, kLegWindow, StationHints::kPerRoad, minima);
    hints.count[r] = minima.size();
    for (std::size_t k = 0; k < minima.size(); ++k) hints.station[r][k] = minima[k].second;
    hints.dist[r] = minima.empty() ? 1e9 : minima.front().first;
  }
}

TerrainSample TerrainModel::sample(double x, double y) const {
  StationHints h;
  station_hints(x, y, h);
  return sample(x, y, h);
}

double TerrainModel::pothole_depth(double x, double y) const noexcept {
  if (buckets_.empty()) return 0.0;
  const double gx = (x - hash_x0_) / kBucket;
  const double gy = (y - hash_y0_) / kBucket;
  if (gx < 0.0 || gy < 0.0) return 0.0;
  const auto i = static_cast<std::size_t>(gx);
  const auto j = static_cast<std::size_t>(gy);
  if (i >= hash_w_ || j >= hash_h_) return 0.0;
  double depth = 0.0;
  for (const std::uint32_t k : buckets_[j * hash_w_ + i]) {
    const Pothole& p = potholes_[k];
    const double r2 = ((x - p.x) * (x - p.x) + (y - p.y) * (y - p.y)) / (p.r * p.r);
    if (r2 < 1.0) depth = std::max(depth, p.depth * (1.0 - r2) * (1.0 - r2) * (1.0 + 0.6 * r2));
  }
  return depth;
}

const TerrainModel::Puddle* TerrainModel::puddle_at(double x, double y) const noexcept {
  for (const Puddle& p : puddles_) {
    const double dx = x - p.x;
    const double dy = y - p.y;
    const double u = (dx * p.c + dy * p.s) / p.a;
    const double v = (-dx * p.s + dy * p.c) / p.b;
    if (u * u + v * v < 1.0) return &p;
  }
  return nullptr;
}

double TerrainModel::side_profile(const Road& road, int side, double s, double e, double x,
                                  double y, double z_edge, NodeNoise& noise, Semantic& sem,
                                  bool& toe) const noexcept {
  const SideSpec& sp = road.side(side);
  const double band = scenario_.world.toe_band_m;
  const double hb = road.berm_height(s, side);
  const double e_toe = sp.shoulder_m;
  toe = false;
  const bool berm = hb > 0.05;
  if (e < e_toe) {
    sem = Semantic::kShoulder;
    if (berm && e > e_toe - band) toe = true;
    return -0.01 * e;  // slight fall to the berm toe (drainage)
  }
  double e_after = e_toe;
  if (berm) {
    const double run = hb * road.berm_cot(side);
    const double b3 = e_toe + 2.0 * run + sp.berm.crest_m;
    if (e < b3) {
      const double f = std::clamp(std::min((e - e_toe) / run, (b3 - e) / run), 0.0, 1.0);
      sem = Semantic::kBerm;
      // Both toes: behind the berm its material meets the floor as it does the road in front.
      toe = e < e_toe + band || e > b3 - band;
      // Dumped material: rocky surface, more on the crest than at the toe.
      const double rock = 0.06 * noise.rock(seed_, x, y);
      return -0.01 * e_toe + hb * f + rock * f;
    }
    e_after = b3;
  }
  const double floor_noise = 0.05 * noise.floor(seed_, x, y);
  const double e_face = e_after + sp.setback_m;
  const bool back_toe = berm && e < e_after + band;  // the floor at the berm's back toe
  if (sp.beyond == Beyond::kFlat) {
    sem = Semantic::kBenchFloor;
    toe = back_toe;
    return floor_noise;
  }
  const double sign = sp.beyond == Beyond::kWall ? 1.0 : -1.0;
  double face_h = sp.face_height_m;
  int benches = sp.benches;
  if (sp.level_m) {
    // Faces from road level to an absolute level, in as few benches as the face height allows.
    const double total = sign * (*sp.level_m - (z_edge - 0.01 * e_toe));
    if (total < 0.3) {
      sem = Semantic::kBenchFloor;
      toe = back_toe;
      return floor_noise;
    }
    benches = static_cast<int>(std::ceil(total / sp.face_height_m));
    face_h = total / benches;
  }
  const double jitter = sp.face_roughness_m * noise.jitter(seed_, x, y);
  const double u = e + jitter - e_face;
  if (u < 0.0) {
    sem = Semantic::kBenchFloor;
    if ((sign > 0.0 && u > -band) || back_toe) toe = true;
    return floor_noise;
  }
  const double run = face_h * road.face_cot(side);
  const double period = run + sp.bench_width_m;
  const double k = std::floor(u / period);
  if (k >= benches) {
    sem = Semantic::kBenchFloor;
    return sign * benches * face_h + floor_noise;
  }
  const double w = u - k * period;
  if (w < run) {
    sem = Semantic::kWall;
    if (sign > 0.0 ? w < band : w > run - band) toe = true;
    return sign * (k * face_h + face_h * w / run);
  }
  sem = Semantic::kBenchFloor;
  if (sign > 0.0 ? (period - w) < band : (w - run) < band) toe = true;
  return sign * (k + 1.0) * face_h + floor_noise;
}

TerrainSample TerrainModel::sample_no_piles(double x, double y, const StationHints& hints) const {
  const auto& rs = roads_.roads();
  struct Cand {
    int road;
    double s, d, inside;
    int side;
    double side_weight;  // < 1 only for the two halves of a dead end's cap
  };
  std::array<Cand, 24> cands{};
  std::size_t nc = 0;
  double min_hd = std::numeric_limits<double>::max();
  for (const double hd : hints.dist) min_hd = std::min(min_hd, hd);
  int best = -1;
  double best_inside = -std::numeric_limits<double>::max();
  auto add = [&](const Cand& c) {
    if (nc == cands.size()) return;
    cands[nc++] = c;
    if (c.inside > best_inside && c.side_weight >= 0.5) {
      best_inside = c.inside;
      best = static_cast<int>(nc - 1);
    }
  };
  for (std::size_t r = 0; r < rs.size(); ++r) {
    const Road& road = rs[r];
    if (hints.dist[r] > min_hd + road.spec().width_m + 30.0) continue;
    // Distinct projections of this road (more than one only near a medial axis).
    std::array<double, StationHints::kPerRoad> seen{};
    std::size_t nseen = 0;
    for (std::size_t h = 0; h < hints.count[r]; ++h) {
      const RoadCoord c = road.project(x, y, hints.station[r][h]);
      bool dup = false;
      for (std::size_t q = 0; q < nseen; ++q) dup = dup || std::abs(seen[q] - c.s) < 2.0;
      if (dup) continue;
      seen[nseen++] = c.s;
      const int side = c.d >= 0.0 ? 1 : -1;
      if (c.on_span) {
        add({static_cast<int>(r), c.s, c.d, road.half_width(c.s, side) - std::abs(c.d), side, 1.0});
        continue;
      }
      if (c.s < 0.0 && road.spec().branch) continue;  // a branch does not exist behind its start
      // A rounded dead end: both sides' profiles, blended across the road's axis.
      const double s = std::clamp(c.s, 0.0, road.length());
      const double wl = smoothstep(-2.0 * kBlendTau, 2.0 * kBlendTau, c.d);
      for (const int sd : {1, -1}) {
        const double wside = sd > 0 ? wl : 1.0 - wl;
        if (wside < 1e-3) continue;
        add({static_cast<int>(r), s, c.d, road.half_width(s, sd) - std::hypot(c.d, c.s - s), sd, wside});
      }
    }
  }
  TerrainSample out;
  if (best < 0) {
    out.z = rs.front().elevation(0.0);
    return out;
  }
  const Cand& b = cands[static_cast<std::size_t>(best)];
  const Road& road = rs[static_cast<std::size_t>(b.road)];
  const SurfaceSpec& sf = road.spec().surface;
  out.road = b.road;
  out.s = b.s;
  out.d = b.d;
  out.beyond_edge = -b.inside;
  const double undulation =
      fbm(hash_seed(seed_, kUndulation), x, y, sf.undulation_wavelength_m, 3);
  const double micro =
      sf.roughness_m * value_noise(hash_seed(seed_, kMicro), x / kMicroWavelength, y / kMicroWavelength);
  if (b.inside > 0.0) {
    double zsum = 0.0;
    double wsum = 0.0;
    for (std::size_t k = 0; k < nc; ++k) {
      if (cands[k].inside <= 0.0) continue;
      const double w = smoothstep(0.0, 4.0, cands[k].inside) + 1e-6;
      zsum += w * rs[static_cast<std::size_t>(cands[k].road)].design_z(cands[k].s, cands[k].d, x, y);
      wsum += w;
    }
    double z = zsum / wsum + sf.undulation_m * undulation + micro;
    // Ruts in the wheel tracks of each lane.
    if (sf.rut_depth_m > 0.0) {
      const std::uint64_t rs_seed = hash_seed(seed_, kRuts, road.index());
      const double wobble = 0.3 * fbm(rs_seed, b.s, 30.0, 2);
      const double depth = sf.rut_depth_m * (0.7 + 0.3 * fbm(rs_seed + 1, b.s, 15.0, 2));
      const double hw = 0.5 * sf.rut_width_m;
      for (const double lane : road.lanes()) {
        for (const double wheel : {-0.5, 0.5}) {
          const double q = (b.d - (lane + wheel * sf.rut_spacing_m + wobble)) / hw;
          if (std::abs(q) < 3.0) z -= depth * std::exp(-q * q);
        }
      }
    }
    if (sf.washboard_amplitude_m > 0.0) {
      const double mask = road.washboard_mask(b.s);
      if (mask > 0.0) {
        const double phase = 2.0 * fbm(hash_seed(seed_, kWashPhase, road.index()), b.s, 20.0, 2);
        z += sf.washboard_amplitude_m * mask * smoothstep(0.0, 1.0, b.inside) *
             std::sin(2.0 * std::numbers::pi * b.s / sf.washboard_wavelength_m + phase);
      }
    }
    z -= pothole_depth(x, y);
    out.sem = Semantic::kRoad;
    out.drivable = true;
    if (const Puddle* p = puddle_at(x, y)) {
      z = p->level;
      out.sem = Semantic::kPuddle;
    }
    out.z = z;
    return out;
  }
  // Off every road: each nearby road's side profile, blended by how near its edge is, so that
  // walls and berms of neighbouring roads merge instead of meeting at a cliff.
  double zsum = 0.0;
  double wsum = 0.0;
  NodeNoise noise;
  for (std::size_t k = 0; k < nc; ++k) {
    const Cand& ck = cands[k];
    const double ek = -ck.inside;
    const double rel = ek + b.inside;  // >= 0: how much farther than the nearest edge
    if (rel > 6.0 * kBlendTau) continue;
    const Road& rk = rs[static_cast<std::size_t>(ck.road)];
    const double hwk = rk.half_width(ck.s, ck.side);
    double xe = 0.0;
    double ye = 0.0;
    rk.to_world(ck.s, ck.side * hwk, xe, ye);
    const double z_edge = rk.design_z(ck.s, ck.side * hwk, xe, ye);
    Semantic sem = Semantic::kBenchFloor;
    bool toe = false;
    const double dz = side_profile(rk, ck.side, ck.s, ek, x, y, z_edge, noise, sem, toe);
    const double shoulder = rk.side(ck.side).shoulder_m;
    const double und_road = rk.spec().surface.undulation_m;
    const double amp = und_road + (scenario_.world.terrain_undulation_m - und_road) *
                                      smoothstep(shoulder, shoulder + 5.0, ek);
    // Each profile owns the ground at its own road's edge (its weight grows without bound
    // there), so the blend meets every running surface without a step; with the distance weight
    // alone a neighbour's berm lifted the whole shoulder at a junction, a cliff at the road edge.
    const double own = smoothstep(0.0, kBlendTau, ek) + kEdgeOwnership;
    const double w = ck.side_weight * std::exp(-rel / kBlendTau) / own;
    zsum += w * (z_edge + dz + amp * undulation);
    wsum += w;
    if (k == static_cast<std::size_t>(best)) {
      out.sem = sem;
      out.toe_band = toe;
      out.drivable = sem == Semantic::kShoulder;
    }
  }
  out.z = zsum / wsum + micro;
  return out;
}

TerrainSample TerrainModel::sample(double x, double y, const StationHints& hints) const {
  TerrainSample out = sample_no_piles(x, y, hints);
  for (const Pile& p : piles_) {
    const double r = std::hypot(x - p.x, y - p.y);
    if (r >= p.r) continue;
    const double q = 1.0 - r / p.r;
    // Cone at the angle of repose with a rounded top and lumpy dumped material.
    const double shape = q < 0.85 ? q / 0.85 * 0.95 : 0.95 + 0.05 * smoothstep(0.85, 1.0, q);
    const double noise = 0.25 * q * fbm(hash_seed(seed_, kPileNoise), x, y, 2.0, 3);
    const double z = p.base + p.h * shape + noise;
    if (z > out.z + 0.02) {
      out.z = z;
      out.sem = Semantic::kPile;
      out.drivable = false;
      out.toe_band = shape * p.h < scenario_.world.toe_band_m * std::tan(37.0 * kDeg);
    }
  }
  return out;
}

namespace {
double node_gradient(const Heightfield& hf, std::size_t i, std::size_t j) {
  const std::size_t nx = hf.nodes_x();
  const std::size_t ny = hf.nodes_y();
  const std::size_t i0 = i >= 2 ? i - 2 : 0;
  const std::size_t i1 = std::min(i + 2, nx - 1);
  const std::size_t j0 = j >= 2 ? j - 2 : 0;
  const std::size_t j1 = std::min(j + 2, ny - 1);
  const auto& h = hf.heights();
  const double gx = static_cast<double>(h[hf.index(i1, j)] - h[hf.index(i0, j)]) /
                    (hf.cell() * static_cast<double>(i1 - i0));
  const double gy = static_cast<double>(h[hf.index(i, j1)] - h[hf.index(i, j0)]) /
                    (hf.cell() * static_cast<double>(j1 - j0));
  return std::hypot(gx, gy);
}
}  // namespace

double node_slope_deg(const Heightfield& hf, std::size_t i, std::size_t j) {
  return std::atan(node_gradient(hf, i, j)) / kDeg;
}

std::unique_ptr<Heightfield> TerrainModel::build(const Bounds& bounds, double cell,
                                                 int threads) const {
  const auto cx = static_cast<std::size_t>(std::ceil((bounds.xmax - bounds.xmin) / cell));
  const auto cy = static_cast<std::size_t>(std::ceil((bounds.ymax - bounds.ymin) / cell));
  auto hf = std::make_unique<Heightfield>(bounds.xmin, bounds.ymin, cell, cx, cy);
  // Coarse station hints so that each node only refines locally.
  const auto hw = static_cast<std::size_t>((bounds.xmax - bounds.xmin) / kHintCell) + 2;
  const auto hh = static_cast<std::size_t>((bounds.ymax - bounds.ymin) / kHintCell) + 2;
  std::vector<StationHints> coarse(hw * hh);
  const auto nthreads = static_cast<std::size_t>(std::max(1, threads));
  auto parallel_rows = [&](std::size_t rows, auto&& body) {
    std::vector<std::thread> pool;
    for (std::size_t t = 0; t < nthreads; ++t) {
      pool.emplace_back([&, t] {
        for (std::size_t j = t; j < rows; j += nthreads) body(j);
      });
    }
    for (auto& th : pool) th.join();
  };
  parallel_rows(hh, [&](std::size_t j) {
    for (std::size_t i = 0; i < hw; ++i) {
      station_hints(bounds.xmin + kHintCell * static_cast<double>(i),
                    bounds.ymin + kHintCell * static_cast<double>(j), coarse[j * hw + i]);
    }
  });
  auto& hs = hf->heights();
  auto& ss = hf->semantics();
  auto& fs = hf->flags();
  parallel_rows(hf->nodes_y(), [&](std::size_t j) {
    const double y = hf->node_y(j);
    const auto hj = std::min(static_cast<std::size_t>(std::lround((y - bounds.ymin) / kHintCell)), hh - 1);
    for (std::size_t i = 0; i < hf->nodes_x(); ++i) {
      const double x = hf->node_x(i);
      const auto hi = std::min(static_cast<std::size_t>(std::lround((x - bounds.xmin) / kHintCell)), hw - 1);
      const TerrainSample s = sample(x, y, coarse[hj * hw + hi]);
      const std::size_t k = hf->index(i, j);
      hs[k] = static_cast<float>(s.z);
      ss[k] = static_cast<std::uint8_t>(s.sem);
      fs[k] = static_cast<std::uint8_t>((s.drivable ? kFlagDrivable : 0) | (s.toe_band ? kToeBit : 0));
    }
  });
  // Truth classes need the final heights (local slope).
  const double max_grad = std::tan(scenario_.world.ground_slope_deg * kDeg);
  parallel_rows(hf->nodes_y(), [&](std::size_t j) {
    for (std::size_t i = 0; i < hf->nodes_x(); ++i) {
      const std::size_t k = hf->index(i, j);
      const auto sem = static_cast<Semantic>(ss[k]);
      std::uint8_t cls = 2;
      if (is_running_surface(sem)) {
        cls = 1;
      } else if (is_flat_terrain(sem)) {
        cls = node_gradient(*hf, i, j) < max_grad ? 1 : 2;
      }
      if ((fs[k] & kToeBit) != 0) cls = 3;
      fs[k] = static_cast<std::uint8_t>((fs[k] & kFlagDrivable) | cls);
    }
  });
  hf->build_mips();
  return hf;
}

}  // namespace pitseg::sim
