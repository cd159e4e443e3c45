// The generated world measured like a surveyor would, against what each scenario file asks for:
// road width, berm height and flank angle, face height and angle, grade and crossfall, taken
// from cross-sections of the discretised terrain (the height field the rays are cast against).
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <numbers>
#include <vector>

#include "pitseg/sim/object_scene.hpp"
#include "pitseg/sim/random.hpp"
#include "pitseg/sim/road_network.hpp"
#include "pitseg/sim/terrain.hpp"
#include "pitseg/sim/world.hpp"
#include "support/sim_fixture.hpp"

namespace pitseg::sim {
namespace {

constexpr double kDeg = std::numbers::pi / 180.0;
constexpr double kStep = 0.05;  // cross-section sampling, m

struct Fit {
  double slope = 0.0;
  double intercept = 0.0;
};
Fit line_fit(const std::vector<double>& x, const std::vector<double>& y) {
  double sx = 0, sy = 0, sxx = 0, sxy = 0;
  const auto n = static_cast<double>(x.size());
  for (std::size_t i = 0; i < x.size(); ++i) {
    sx += x[i];
    sy += y[i];
    sxx += x[i] * x[i];
    sxy += x[i] * y[i];
  }
  const double b = (n * sxy - sx * sy) / (n * sxx - sx * sx);
  return {b, (sy - b * sx) / n};
}

double mean(const std::vector<double>& v) {
  double s = 0;
  for (const double x : v) s += x;
  return v.empty() ? 0.0 : s / static_cast<double>(v.size());
}

bool running_surface(Semantic s) { return s == Semantic::kRoad || s == Semantic::kPuddle; }

// One side of a cross-section: samples at distance e beyond the road edge.
struct SideSection {
  double edge_d = 0.0;  // measured edge offset (|d| of the last running-surface sample)
  std::vector<double> e, z;
  std::vector<Semantic> sem;
};

struct Measured {
  std::vector<double> width, berm_h[2], berm_deg[2], face_h[2], face_deg[2], crossfall, crown;
  std::vector<double> s_centre, z_centre;
};

// Measures a stretch [s0, s1] of a road on a freshly built crop of the height field.
Measured measure(const Scenario& sc, const TerrainModel& tm, const Road& road, double s0, double s1) {
  const double reach = road.spec().width_m / 2.0 + road.spec().edge_wander_m + 26.0;
  Bounds b{1e9, 1e9, -1e9, -1e9};
  for (double s = s0; s <= s1; s += 5.0) {
    for (const double d : {-reach, reach, 0.0}) {
      double x = 0, y = 0;
      road.to_world(s, d, x, y);
      b = {std::min(b.xmin, x - 3), std::min(b.ymin, y - 3), std::max(b.xmax, x + 3), std::max(b.ymax, y + 3)};
    }
  }
  const auto hf = tm.build(b, sc.world.cell_m, 2);
  Measured m;
  for (double s = s0; s <= s1; s += 4.0) {
    double xc = 0, yc = 0;
    road.to_world(s, 0.0, xc, yc);
    m.s_centre.push_back(s);
    m.z_centre.push_back(hf->height(xc, yc));
    std::array<SideSection, 2> sides;
    std::vector<double> dd, zz;
    for (int k = 0; k < 2; ++k) {
      const int side = k == 0 ? 1 : -1;
      bool on_road = true;
      for (double a = 0.0; a < reach; a += kStep) {
        double x = 0, y = 0;
        road.to_world(s, side * a, x, y);
        const Semantic sem = hf->semantic_at(x, y);
        const double z = hf->height(x, y);
        if (on_road && running_surface(sem)) {
          sides[static_cast<std::size_t>(k)].edge_d = a;
          if (a < road.half_width(s, side) - 1.0 && sem == Semantic::kRoad) {
            dd.push_back(side * a);
            zz.push_back(z);
          }
          continue;
        }
        on_road = false;
        auto& ss = sides[static_cast<std::size_t>(k)];
        ss.e.push_back(a - ss.edge_d);
        ss.z.push_back(z);
        ss.sem.push_back(sem);
      }
    }
    m.width.push_back(sides[0].edge_d + sides[1].edge_d);
    // Crossfall and crown: z = a + b d + c |d| over the running surface.
    {
      double s11 = 0, s12 = 0, s13 = 0, s22 = 0, s23 = 0, s33 = 0, t1 = 0, t2 = 0, t3 = 0;
      for (std::size_t i = 0; i < dd.size(); ++i) {
        const double f[3] = {1.0, dd[i], std::abs(dd[i])};
        s11 += f[0] * f[0]; s12 += f[0] * f[1]; s13 += f[0] * f[2];
        s22 += f[1] * f[1]; s23 += f[1] * f[2]; s33 += f[2] * f[2];
        t1 += f[0] * zz[i]; t2 += f[1] * zz[i]; t3 += f[2] * zz[i];
      }
      Eigen::Matrix3d ata;
      ata << s11, s12, s13, s12, s22, s23, s13, s23, s33;
      const Eigen::Vector3d x = ata.ldlt().solve(Eigen::Vector3d(t1, t2, t3));
      m.crossfall.push_back(100.0 * x[1]);
      m.crown.push_back(-100.0 * x[2]);
    }
    for (int k = 0; k < 2; ++k) {
      const int side = k == 0 ? 1 : -1;
      const SideSpec& spec = road.side(side);
      const SideSection& ss = sides[static_cast<std::size_t>(k)];
      // Berm: the first run of berm samples.
      std::size_t i0 = 0;
      while (i0 < ss.sem.size() && ss.sem[i0] != Semantic::kBerm) ++i0;
      std::size_t i1 = i0;
      while (i1 < ss.sem.size() && ss.sem[i1] == Semantic::kBerm) ++i1;
      if (spec.berm.height_m > 0.0 && i1 > i0 + 4) {
        const double toe = ss.z[i0];
        double crest = toe;
        std::size_t ic = i0;
        for (std::size_t i = i0; i < i1; ++i) {
          if (ss.z[i] > crest) {
            crest = ss.z[i];
            ic = i;
          }
        }
        const double h = crest - toe;
        m.berm_h[k].push_back(h);
        std::vector<double> fe, fz;
        for (std::size_t i = i0; i < ic; ++i) {
          if (ss.z[i] > toe + 0.25 * h && ss.z[i] < toe + 0.75 * h) {
            fe.push_back(ss.e[i]);
            fz.push_back(ss.z[i]);
          }
        }
        if (fe.size() > 4) m.berm_deg[k].push_back(std::atan(line_fit(fe, fz).slope) / kDeg);
      }
      // First face (wall up / drop down).
      std::size_t f0 = i1;
      while (f0 < ss.sem.size() && ss.sem[f0] != Semantic::kWall) ++f0;
      std::size_t f1 = f0;
      while (f1 < ss.sem.size() && ss.sem[f1] == Semantic::kWall) ++f1;
      if (spec.beyond != Beyond::kFlat && !spec.level_m && f1 > f0 + 10 && f1 < ss.sem.size()) {
        // Height between the floors either side (median of a metre of each floor).
        auto floor_z = [&](std::size_t from, int dir) {
          std::vector<double> v;
          for (int q = 2; q < 22; ++q) {
            const auto i = static_cast<std::ptrdiff_t>(from) + dir * q;
            if (i >= 0 && static_cast<std::size_t>(i) < ss.z.size()) v.push_back(ss.z[static_cast<std::size_t>(i)]);
          }
          std::sort(v.begin(), v.end());
          return v.empty() ? 0.0 : v[v.size() / 2];
        };
        m.face_h[k].push_back(std::abs(floor_z(f1, 1) - floor_z(f0, -1)));
        std::vector<double> fe, fz;
        const std::size_t n = f1 - f0;
        for (std::size_t i = f0 + n / 5; i < f1 - n / 5; ++i) {
          fe.push_back(ss.e[i]);
          fz.push_back(ss.z[i]);
        }
        m.face_deg[k].push_back(std::atan(std::abs(line_fit(fe, fz).slope)) / kDeg);
      }
    }
  }
  return m;
}

void check_road(const Scenario& sc, const TerrainModel& tm, const Road& road) {
  const RoadSpec& spec = road.spec();
  // The longest segment, away from its ends (vertical curves, flares).
  double start = 0.0, best_start = 0.0, best_len = 0.0;
  const SegmentSpec* seg = &spec.segments.front();
  for (const auto& sg : spec.segments) {
    if (sg.length_m > best_len) {
      best_len = sg.length_m;
      best_start = start;
      seg = &sg;
    }
    start += sg.length_m;
  }
  const double lead = spec.branch ? road.mouth() + spec.flare_length_m + 20.0 : 20.0;
  const double s0 = std::max(best_start + 20.0, lead);
  const double s1 = std::min(best_start + best_len - 20.0, s0 + 90.0);
  ASSERT_GT(s1, s0 + 30.0) << spec.id;
  const Measured m = measure(sc, tm, road, s0, s1);
  const std::string who = sc.name + "/" + spec.id;
  // Width: every section within the irregular-edge band, the mean near the nominal width.
  for (const double w : m.width) {
    EXPECT_NEAR(w, spec.width_m, 2.0 * spec.edge_wander_m + 0.3) << who;
  }
  // Both edges wander with ~60 m features, so a 90 m stretch need not average out.
  EXPECT_NEAR(mean(m.width), spec.width_m, 1.5 * spec.edge_wander_m + 0.3) << who;
  // Grade from the centreline profile.
  const Fit g = line_fit(m.s_centre, m.z_centre);
  EXPECT_NEAR(100.0 * g.slope, seg->grade_pct, 0.35) << who;
  // Undulation over a narrow section tilts single sections: the tolerance grows with it.
  const double tol = 0.3 + 40.0 * spec.surface.undulation_m / spec.width_m;
  EXPECT_NEAR(mean(m.crossfall), spec.crossfall_pct, tol) << who;
  EXPECT_NEAR(mean(m.crown), spec.crown_pct, tol) << who;
  std::printf("  %-24s width %5.2f m (file %5.2f)  grade %5.2f %% (%5.2f)  crossfall %5.2f %% (%5.2f)  crown %4.2f %% (%4.2f)\n",
              who.c_str(), mean(m.width), spec.width_m, 100.0 * g.slope, seg->grade_pct,
              mean(m.crossfall), spec.crossfall_pct, mean(m.crown), spec.crown_pct);
  for (int k = 0; k < 2; ++k) {
    const SideSpec& side = road.side(k == 0 ? 1 : -1);
    const char* name = k == 0 ? "left" : "right";
    if (side.berm.height_m > 0.0) {
      ASSERT_GT(m.berm_h[k].size(), m.width.size() / 2) << who << " " << name << " berm seen";
      const double h = side.berm.height_m;
      for (const double v : m.berm_h[k]) {
        EXPECT_GT(v, h * (1.0 - side.berm.height_jitter) - 0.12) << who << " " << name;
        EXPECT_LT(v, h * (1.0 + side.berm.height_jitter) + 0.15) << who << " " << name;
      }
      EXPECT_NEAR(mean(m.berm_h[k]), h, 0.5 * side.berm.height_jitter * h + 0.1) << who << " " << name;
      EXPECT_NEAR(mean(m.berm_deg[k]), side.berm.slope_deg, 3.0) << who << " " << name;
      std::printf("  %-24s %-5s berm %4.2f m (file %4.2f), flank %4.1f deg (%4.1f)", who.c_str(), name,
                  mean(m.berm_h[k]), h, mean(m.berm_deg[k]), side.berm.slope_deg);
    }
    if (!m.face_h[k].empty()) {
      EXPECT_NEAR(mean(m.face_h[k]), side.face_height_m, 0.12 * side.face_height_m) << who << " " << name;
      EXPECT_NEAR(mean(m.face_deg[k]), side.face_deg, 6.0) << who << " " << name;
      std::printf("  face %5.2f m (%5.2f) at %4.1f deg (%4.1f)", mean(m.face_h[k]), side.face_height_m,
                  mean(m.face_deg[k]), side.face_deg);
    }
    std::printf("\n");
  }
}

TEST(SimWorld, GeometryOfEveryScenarioMatchesItsFile) {
  for (const char* name : {"straight_haul", "intersection_ramp", "narrow_curves", "perturbed_nav"}) {
    const Scenario sc = load_scenario(test::scenario_path(name));
    const RoadNetwork net(sc.roads, hash_seed(sc.seed, 0x5011D));
    const TerrainModel tm(sc, net, hash_seed(sc.seed, 0x5011D));
    for (const Road& road : net.roads()) check_road(sc, tm, road);
  }
}

TEST(SimWorld, BranchesOpenTheirParentsBermAndPuddlesAreWater) {
  const Scenario sc = load_scenario(test::scenario_path("intersection_ramp"));
  const RoadNetwork net(sc.roads, 3);
  const TerrainModel tm(sc, net, 3);
  const Road& main = net.road("main");
  // Where the ramp leaves (station 150, left side) the edge is road all the way through.
  for (const double ds : {-4.0, 0.0, 4.0}) {
    double x = 0, y = 0;
    main.to_world(150.0 + ds, main.half_width(150.0 + ds, 1) + 3.0, x, y);
    EXPECT_EQ(tm.sample(x, y).sem, Semantic::kRoad) << "berm gap at the T, offset " << ds;
  }
  // Away from the junction the berm is there.
  double x = 0, y = 0;
  const double e = main.half_width(60.0, 1) + sc.roads[0].left.shoulder_m + 0.3 +
                   0.5 * main.berm_height(60.0, 1) / std::tan(35.0 * kDeg);
  main.to_world(60.0, e, x, y);
  EXPECT_EQ(tm.sample(x, y).sem, Semantic::kBerm);
  // The listed puddle is water; it is on the drivable road.
  main.to_world(120.0, -6.0, x, y);
  const TerrainSample p = tm.sample(x, y);
  EXPECT_EQ(p.sem, Semantic::kPuddle);
  EXPECT_TRUE(p.drivable);
  // The ramp climbs about 9 % x 220 m above the floor by its top.
  const Road& ramp = net.road("ramp");
  EXPECT_NEAR(ramp.elevation(ramp.length()) - ramp.elevation(0.0), 0.09 * 380.0 + 0.06 * 120.0, 1.5);
  // Its outer side falls to the pit floor (level 0) once the ramp is above it.
  ramp.to_world(300.0, ramp.half_width(300.0, 1) + 38.0, x, y);
  const double floor_z = tm.sample(x, y).z;
  EXPECT_LT(floor_z, 2.0) << "outer side down at the pit floor";
  EXPECT_GT(ramp.elevation(300.0), 20.0);
}

// Where roads meet, the off-road ground blends the side profiles of both roads; it must still
// meet each running surface without a step. The ramp's berm used to lift main's shoulder by its
// share of the blend: a 0.2 m cliff at the road edge in the T's corners.
TEST(SimWorld, GroundMeetsTheRoadEdgeWithoutAStepAtJunctions) {
  const Scenario sc = load_scenario(test::scenario_path("intersection_ramp"));
  const RoadNetwork net(sc.roads, hash_seed(sc.seed, 0x5011D));
  const TerrainModel tm(sc, net, hash_seed(sc.seed, 0x5011D));
  const Road& main = net.road("main");
  const Road& ramp = net.road("ramp");
  double worst = 0.0;
  int edges = 0;
  auto probe = [&](const Road& road, double s, int side) {
    // From the centre line outwards to the first sample off the running surface.
    constexpr double kDe = 0.01;
    double prev_z = 0.0;
    bool prev_road = false;
    for (double e = road.half_width(s, side) - 1.0; e < road.half_width(s, side) + 3.0; e += kDe) {
      double x = 0, y = 0;
      road.to_world(s, side * e, x, y);
      const TerrainSample t = tm.sample(x, y);
      const bool on_road = running_surface(t.sem);
      if (prev_road && !on_road) {
        worst = std::max(worst, std::abs(t.z - prev_z));
        ++edges;
        return;
      }
      prev_road = on_road;
      prev_z = t.z;
    }
  };
  for (double s = 130.0; s <= 175.0; s += 1.0) probe(main, s, 1);  // main, where the ramp leaves
  for (double s = 0.0; s <= 30.0; s += 1.0) {                       // the ramp's flared mouth
    probe(ramp, s, 1);
    probe(ramp, s, -1);
  }
  EXPECT_GT(edges, 25);  // both corners of the T, on both roads
  // 1 cm apart on a road of a few % grade and mm roughness: anything over 2 cm is a step.
  EXPECT_LT(worst, 0.02) << "height step at a road edge near the T, m";
}

// A wall rising straight from the road edge within one 0.1 m cell: the rays that hit its face
// nearer the road node than the wall node used to take the road's semantic and class, and on
// narrow_curves a 9 m face read as truth road. A hit steeper than any running surface, next to a
// node that is not road and a cliff's rise away, is the face: non-ground, the wall's semantic,
// not drivable. The road, a pothole's 45° walls and a 0.5 m step between road nodes (where two
// roads' profiles blend) stay road ground.
TEST(SimWorld, ACliffAtTheRoadEdgeIsNonGroundOnItsWholeFace) {
  const Scenario sc;  // no roads, no objects
  const RoadNetwork net(sc.roads, 1);
  Heightfield hf(0.0, 0.0, 0.1, 40, 20);
  for (std::size_t j = 0; j < hf.nodes_y(); ++j) {
    for (std::size_t i = 0; i < hf.nodes_x(); ++i) {
      const std::size_t k = hf.index(i, j);
      const bool wall = i >= 30;
      float z = i == 10 || i == 11 ? -0.1F : 0.0F;  // a pothole, 45° walls
      if (i >= 20) z = 0.5F;                         // a step between road nodes
      hf.heights()[k] = wall ? 9.0F : z;
      hf.semantics()[k] = static_cast<std::uint8_t>(wall ? Semantic::kWall : Semantic::kRoad);
      hf.flags()[k] = wall ? std::uint8_t{2} : static_cast<std::uint8_t>(1 | kFlagDrivable);
    }
  }
  hf.build_mips();
  const ObjectScene objects(sc, net, hf, 1, {}, 0.0);
  const World world(sc, hf, objects, 1);
  FrameObjects fo;
  objects.prepare(0.0, 0.0, false, fo);
  auto cast = [&](double x, double z, double dx, double dz) {
    const double o[3] = {x, 1.0, z};
    const double n = std::hypot(dx, dz);
    const double d[3] = {dx / n, 0.0, dz / n};
    WorldHit hit;
    EXPECT_TRUE(world.cast(fo, o, d, 0.0, 100.0, 0.0, hit));
    return hit;
  };
  int face = 0;
  for (double z = 1.0; z < 8.6; z += 0.5) {  // horizontal rays onto the face between x 2.9 and 3.0
    const WorldHit h = cast(2.5, z, 1.0, 0.0);
    const double x = 2.5 + h.t;
    ASSERT_GT(x, 2.9);
    ASSERT_LT(x, 3.0 + 1e-9);
    EXPECT_EQ(h.cls, 2) << "face at z " << z << ", x " << x;
    EXPECT_EQ(h.semantic, Semantic::kWall) << "face at z " << z << ", x " << x;
    EXPECT_FALSE(h.drivable) << "face at z " << z << ", x " << x;
    face += x < 2.95 ? 1 : 0;  // nearer the road node
  }
  EXPECT_GT(face, 3) << "rays that hit the face's road half";
  // Straight down: the road, the pothole (walls and floor), the step between road nodes.
  for (const double x : {0.5, 0.93, 0.97, 1.05, 1.13, 1.17, 1.93, 1.97, 2.5, 2.85}) {
    const WorldHit h = cast(x, 5.0, 0.0, -1.0);
    EXPECT_EQ(h.cls, 1) << "road at x " << x;
    EXPECT_EQ(h.semantic, Semantic::kRoad) << "road at x " << x;
    EXPECT_TRUE(h.drivable) << "road at x " << x;
  }
  EXPECT_LT(cast(1.95, 5.0, 0.0, -1.0).nz, 0.5) << "the step's surface is steeper than 60°";
}

// A berm's material meets the ground at both its toes: the road's shoulder in front, the floor
// behind it (a setback before a wall or a drop). Within toe_band_m of either toe a point is
// neither clearly ground nor clearly berm, and the truth ignores it; before, only the front toe
// was ignored, and behind the berm the map's cells were judged on points 2 cm up its back.
TEST(SimWorld, ABermIsIgnoredWithinTheToeBandAtBothItsToes) {
  const Scenario sc = load_scenario(test::scenario_path("narrow_curves"));
  const RoadNetwork net(sc.roads, hash_seed(sc.seed, 0x5011D));
  const TerrainModel tm(sc, net, hash_seed(sc.seed, 0x5011D));
  const Road& road = net.roads().front();
  const double band = sc.world.toe_band_m;
  int sections = 0;
  for (const double s : {60.0, 140.0, 220.0}) {
    Bounds b{1e9, 1e9, -1e9, -1e9};
    for (const double d : {-20.0, 20.0}) {
      double x = 0, y = 0;
      road.to_world(s, d, x, y);
      b = {std::min(b.xmin, x - 3), std::min(b.ymin, y - 3), std::max(b.xmax, x + 3), std::max(b.ymax, y + 3)};
    }
    const auto hf = tm.build(b, sc.world.cell_m, 2);
    for (const int side : {1, -1}) {
      std::vector<double> a;
      std::vector<Semantic> sem;
      std::vector<std::uint8_t> cls;
      for (double d = 0.0; d < 15.0; d += kStep) {
        double x = 0, y = 0;
        road.to_world(s, side * d, x, y);
        a.push_back(d);
        sem.push_back(hf->semantic_at(x, y));
        cls.push_back(hf->flags_at(x, y) & kFlagClassMask);
      }
      std::size_t i0 = 0;
      while (i0 < sem.size() && sem[i0] != Semantic::kBerm) ++i0;
      std::size_t i1 = i0;
      while (i1 < sem.size() && sem[i1] == Semantic::kBerm) ++i1;
      ASSERT_LT(i1, sem.size()) << "station " << s << " side " << side << ": no berm with ground behind it";
      ASSERT_GT(i1 - i0, 20U);
      const double front = a[i0], back = a[i1 - 1];
      SCOPED_TRACE(testing::Message() << "station " << s << " side " << side << ", berm " << front << " .. "
                                      << back << " m from the centre line");
      EXPECT_EQ(sem[i1], Semantic::kBenchFloor) << "the floor behind the berm";
      // The toes are found from the nearest nodes' semantics, one sample step apart, and a
      // sample's flags are its nearest node's: each is off by up to half a node's diagonal. The
      // checks keep that far clear of each band's ends.
      const double margin = sc.world.cell_m * std::sqrt(2.0) + kStep;
      for (std::size_t i = 0; i < a.size(); ++i) {
        const double to_front = std::abs(a[i] - front), to_back = std::abs(a[i] - back);
        if (std::min(to_front, to_back) < band - margin) {
          EXPECT_EQ(cls[i], 3) << "at " << a[i] << " m, a toe";
        } else if (to_front > band + margin && to_back > band + margin && a[i] > front && a[i] < back) {
          EXPECT_EQ(cls[i], 2) << "at " << a[i] << " m, the berm";
        } else if (a[i] > back + band + margin && a[i] < back + band + margin + 0.1) {
          // (Farther out, the drop side's 0.8 m setback ends in a crest, non-ground by its slope.)
          EXPECT_EQ(cls[i], 1) << "at " << a[i] << " m, the floor behind the berm";
        }
      }
      ++sections;
    }
  }
  EXPECT_EQ(sections, 6);
}

TEST(SimWorld, TerrainBuildIsThreadCountIndependent) {
  const Scenario sc = load_scenario(test::scenario_path("narrow_curves"));
  const RoadNetwork net(sc.roads, 9);
  const TerrainModel tm(sc, net, 9);
  const Bounds b{-30.0, -20.0, 50.0, 60.0};
  const auto a = tm.build(b, 0.2, 1);
  const auto c = tm.build(b, 0.2, 2);
  EXPECT_EQ(a->heights(), c->heights());
  EXPECT_EQ(a->semantics(), c->semantics());
  EXPECT_EQ(a->flags(), c->flags());
}

}  // namespace
}  // namespace pitseg::sim
