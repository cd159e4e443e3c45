#include <yaml-cpp/yaml.h>

#include <cmath>
#include <ctime>
#include <fstream>
#include <set>
#include <sstream>
#include <stdexcept>
#include <utility>

#include "pitseg/sim/scenario.hpp"

namespace pitseg::sim {

namespace {

[[noreturn]] void fail(const std::string& file, const YAML::Node& n, const std::string& field,
                       const std::string& what) {
  const int line = n.IsDefined() ? n.Mark().line + 1 : 0;
  throw std::runtime_error(file + ":" + std::to_string(line) + ": " + field + ": " + what);
}

// Reads one YAML mapping. Every get() registers its key; done() rejects keys nobody asked for.
class MapReader {
 public:
  MapReader(const std::string& file, const YAML::Node& node, std::string path)
      : file_(file), node_(node), path_(std::move(path)) {
    if (!node_.IsMap()) fail(file_, node_, path_, "expected a mapping");
  }
  MapReader(const MapReader&) = delete;
  MapReader& operator=(const MapReader&) = delete;
  ~MapReader() = default;

  [[nodiscard]] std::string field(const std::string& key) const {
    return path_.empty() ? key : path_ + "." + key;
  }
  [[nodiscard]] const std::string& file() const { return file_; }

  YAML::Node child(const std::string& key) {
    known_.insert(key);
    return node_[key];
  }

  void get(const std::string& key, double& v, double lo, double hi) {
    const YAML::Node n = child(key);
    if (!n) return;
    double x = 0.0;
    try {
      x = n.as<double>();
    } catch (const YAML::Exception&) {
      fail(file_, n, field(key), "expected a number");
    }
    if (!std::isfinite(x)) fail(file_, n, field(key), "not a finite number");
    if (x < lo || x > hi) {
      std::ostringstream o;
      o << "value " << x << " outside " << lo << " .. " << hi;
      fail(file_, n, field(key), o.str());
    }
    v = x;
  }
  void get(const std::string& key, int& v, int lo, int hi) {
    double x = v;
    const YAML::Node n = node_[key];
    get(key, x, lo, hi);
    if (n && x != std::floor(x)) fail(file_, n, field(key), "expected a whole number");
    v = static_cast<int>(x);
  }
  void get(const std::string& key, std::uint64_t& v) {
    const YAML::Node n = child(key);
    if (!n) return;
    try {
      v = n.as<std::uint64_t>();
    } catch (const YAML::Exception&) {
      fail(file_, n, field(key), "expected a non-negative whole number");
    }
  }
  void get(const std::string& key, bool& v) {
    const YAML::Node n = child(key);
    if (!n) return;
    try {
      v = n.as<bool>();
    } catch (const YAML::Exception&) {
      fail(file_, n, field(key), "expected true or false");
    }
  }
  void get(const std::string& key, std::string& v) {
    const YAML::Node n = child(key);
    if (!n) return;
    if (!n.IsScalar()) fail(file_, n, field(key), "expected a string");
    v = n.as<std::string>();
    if (v.empty()) fail(file_, n, field(key), "empty string");
  }
  template <std::size_t N>
  void get(const std::string& key, std::array<double, N>& v, double lo, double hi) {
    const YAML::Node n = child(key);
    if (!n) return;
    if (!n.IsSequence() || n.size() != N) {
      fail(file_, n, field(key), "expected a list of " + std::to_string(N) + " numbers");
    }
    for (std::size_t i = 0; i < N; ++i) {
      double x = 0.0;
      try {
        x = n[i].as<double>();
      } catch (const YAML::Exception&) {
        fail(file_, n[i], field(key), "expected a number");
      }
      if (!std::isfinite(x) || x < lo || x > hi) {
        std::ostringstream o;
        o << "element " << i << " (" << x << ") outside " << lo << " .. " << hi;
        fail(file_, n[i], field(key), o.str());
      }
      v[i] = x;
    }
  }
  void get(const std::string& key, std::vector<double>& v, double lo, double hi) {
    const YAML::Node n = child(key);
    if (!n) return;
    if (!n.IsSequence()) fail(file_, n, field(key), "expected a list of numbers");
    v.clear();
    for (std::size_t i = 0; i < n.size(); ++i) {
      double x = 0.0;
      try {
        x = n[i].as<double>();
      } catch (const YAML::Exception&) {
        fail(file_, n[i], field(key), "expected a number");
      }
      if (!std::isfinite(x) || x < lo || x > hi) fail(file_, n[i], field(key), "value out of range");
      v.push_back(x);
    }
  }
  template <class E>
  void get_enum(const std::string& key, E& v,
                std::initializer_list<std::pair<const char*, E>> names) {
    const YAML::Node n = child(key);
    if (!n) return;
    const std::string s = n.IsScalar() ? n.as<std::string>() : std::string();
    std::string allowed;
    for (const auto& [name, value] : names) {
      if (s == name) {
        v = value;
        return;
      }
      allowed += allowed.empty() ? name : std::string(" | ") + name;
    }
    fail(file_, n, field(key), "expected " + allowed + ", got '" + s + "'");
  }
  void done() const {
    std::set<std::string> seen;
    for (const auto& kv : node_) {
      const auto key = kv.first.as<std::string>();
      if (known_.count(key) == 0) fail(file_, kv.first, field(key), "unknown field");
      if (!seen.insert(key).second) fail(file_, kv.first, field(key), "given twice");
    }
  }

 private:
  const std::string& file_;
  YAML::Node node_;
  std::string path_;
  std::set<std::string> known_;
};

template <class F>
void each(MapReader& parent, const std::string& key, F&& f) {
  const YAML::Node n = parent.child(key);
  if (!n) return;
  if (!n.IsSequence()) fail(parent.file(), n, parent.field(key), "expected a list");
  for (std::size_t i = 0; i < n.size(); ++i) {
    MapReader r(parent.file(), n[i], parent.field(key) + "[" + std::to_string(i) + "]");
    f(r);
    r.done();
  }
}

template <class F>
void sub(MapReader& parent, const std::string& key, F&& f) {
  const YAML::Node n = parent.child(key);
  if (!n) return;
  MapReader r(parent.file(), n, parent.field(key));
  f(r);
  r.done();
}

void read_berm(MapReader& r, BermSpec& b) {
  r.get("height_m", b.height_m, 0.0, 6.0);
  r.get("height_jitter", b.height_jitter, 0.0, 0.5);
  r.get("slope_deg", b.slope_deg, 15.0, 60.0);
  r.get("crest_m", b.crest_m, 0.0, 5.0);
}

void read_side(MapReader& r, SideSpec& s) {
  r.get("shoulder_m", s.shoulder_m, 0.0, 10.0);
  sub(r, "berm", [&](MapReader& b) { read_berm(b, s.berm); });
  r.get_enum("beyond", s.beyond,
             {{"flat", Beyond::kFlat}, {"wall", Beyond::kWall}, {"drop", Beyond::kDrop}});
  r.get("setback_m", s.setback_m, 0.0, 100.0);
  r.get("face_height_m", s.face_height_m, 0.5, 40.0);
  r.get("face_deg", s.face_deg, 30.0, 85.0);
  r.get("bench_width_m", s.bench_width_m, 1.0, 100.0);
  r.get("benches", s.benches, 1, 6);
  r.get("face_roughness_m", s.face_roughness_m, 0.0, 3.0);
  if (r.child("level_m")) {
    double level = 0.0;
    r.get("level_m", level, -2000.0, 5000.0);
    s.level_m = level;
  }
}

void read_surface(MapReader& r, SurfaceSpec& s) {
  r.get("undulation_m", s.undulation_m, 0.0, 0.5);
  r.get("undulation_wavelength_m", s.undulation_wavelength_m, 1.0, 100.0);
  r.get("rut_depth_m", s.rut_depth_m, 0.0, 0.3);
  r.get("rut_width_m", s.rut_width_m, 0.2, 3.0);
  r.get("rut_spacing_m", s.rut_spacing_m, 1.0, 8.0);
  r.get("pothole_density", s.pothole_density, 0.0, 20.0);
  r.get("pothole_radius_min_m", s.pothole_radius_min_m, 0.05, 2.0);
  r.get("pothole_radius_max_m", s.pothole_radius_max_m, 0.05, 3.0);
  r.get("pothole_depth_m", s.pothole_depth_m, 0.0, 0.5);
  r.get("washboard_amplitude_m", s.washboard_amplitude_m, 0.0, 0.1);
  r.get("washboard_wavelength_m", s.washboard_wavelength_m, 0.2, 3.0);
  r.get("washboard_fraction", s.washboard_fraction, 0.0, 1.0);
  r.get("roughness_m", s.roughness_m, 0.0, 0.1);
  r.get("puddle_density", s.puddle_density, 0.0, 50.0);
  r.get("reflectivity", s.reflectivity, 0.02, 1.0);
}

void read_road(MapReader& r, RoadSpec& road) {
  r.get("id", road.id);
  r.get("start_xy", road.start_xy, -1e5, 1e5);
  r.get("heading_deg", road.heading_deg, -360.0, 360.0);
  r.get("elevation_m", road.elevation_m, -2000.0, 5000.0);
  sub(r, "branch", [&](MapReader& b) {
    BranchSpec br;
    b.get("road", br.road);
    b.get("at_m", br.at_m, 0.0, 1e5);
    b.get("angle_deg", br.angle_deg, -170.0, 170.0);
    if (br.road.empty()) fail(b.file(), b.child("road"), b.field("road"), "required");
    road.branch = br;
  });
  r.get("width_m", road.width_m, 4.0, 60.0);
  r.get("crossfall_pct", road.crossfall_pct, -10.0, 10.0);
  r.get("crown_pct", road.crown_pct, 0.0, 10.0);
  r.get("edge_wander_m", road.edge_wander_m, 0.0, 3.0);
  r.get("flare_m", road.flare_m, 0.0, 40.0);
  r.get("flare_length_m", road.flare_length_m, 1.0, 200.0);
  r.get("lanes_m", road.lanes_m, -30.0, 30.0);
  each(r, "segments", [&](MapReader& s) {
    SegmentSpec seg;
    s.get("length_m", seg.length_m, 1.0, 1e5);
    s.get("radius_m", seg.radius_m, -1e5, 1e5);
    s.get("grade_pct", seg.grade_pct, -20.0, 20.0);
    if (seg.radius_m != 0.0 && std::abs(seg.radius_m) < 20.0) {
      fail(s.file(), s.child("radius_m"), s.field("radius_m"), "|radius| must be 0 or >= 20 m");
    }
    road.segments.push_back(seg);
  });
  sub(r, "sides", [&](MapReader& s) {  // both sides at once; left / right override it
    SideSpec both;
    read_side(s, both);
    road.left = both;
    road.right = both;
  });
  sub(r, "left", [&](MapReader& s) { read_side(s, road.left); });
  sub(r, "right", [&](MapReader& s) { read_side(s, road.right); });
  sub(r, "surface", [&](MapReader& s) { read_surface(s, road.surface); });
}

void read_object(MapReader& r, ObjectSpec& o) {
  r.get_enum("type", o.type,
             {{"haul_truck_large", ObjectType::kHaulTruckLarge},
              {"haul_truck_small", ObjectType::kHaulTruckSmall},
              {"shovel", ObjectType::kShovel},
              {"pickup", ObjectType::kPickup},
              {"cone", ObjectType::kCone},
              {"barrier", ObjectType::kBarrier},
              {"rock", ObjectType::kRock},
              {"person", ObjectType::kPerson}});
  r.get("road", o.road);
  r.get("at_m", o.at_m, 0.0, 1e5);
  r.get("offset_m", o.offset_m, -100.0, 100.0);
  if (r.child("at_xy")) {
    std::array<double, 2> xy{};
    r.get("at_xy", xy, -1e5, 1e5);
    o.at_xy = xy;
  }
  r.get("heading_deg", o.heading_deg, -360.0, 360.0);
  r.get("speed_mps", o.speed_mps, 0.0, 25.0);
  r.get("size_m", o.size_m, 0.0, 5.0);
  r.get("size_range_m", o.size_range_m, 0.05, 5.0);
  r.get("count", o.count, 1, 10000);
  r.get("spacing_m", o.spacing_m, 0.1, 1000.0);
  r.get("scatter", o.scatter);
  r.get("to_m", o.to_m, 0.0, 1e5);
  r.get("in_survey", o.in_survey);
}

void read_shake(MapReader& r, ShakeSpec& s) {
  r.get("roll_deg", s.roll_deg, 0.0, 5.0);
  r.get("pitch_deg", s.pitch_deg, 0.0, 5.0);
  r.get("freq_min_hz", s.freq_min_hz, 0.05, 10.0);
  r.get("freq_max_hz", s.freq_max_hz, 0.05, 10.0);
  r.get("bounce_m", s.bounce_m, 0.0, 0.3);
  r.get("bounce_min_hz", s.bounce_min_hz, 0.05, 10.0);
  r.get("bounce_max_hz", s.bounce_max_hz, 0.05, 10.0);
  r.get("jitter_deg", s.jitter_deg, 0.0, 1.0);
  r.get("jitter_hz", s.jitter_hz, 2.0, 50.0);
  r.get("suspension_hz", s.suspension_hz, 0.3, 10.0);
  r.get("suspension_damping", s.suspension_damping, 0.05, 2.0);
}

void read_nav(MapReader& r, NavSpec& n, bool errors_given_reset) {
  r.get("rate_hz", n.rate_hz, 1.0, 100.0);
  r.get("xy_sigma_m", n.xy_sigma_m, 0.0, 1.0);
  r.get("z_sigma_m", n.z_sigma_m, 0.0, 1.0);
  r.get("att_sigma_deg", n.att_sigma_deg, 0.0, 2.0);
  r.get("yaw_sigma_deg", n.yaw_sigma_deg, 0.0, 5.0);
  r.get("wander_tau_s", n.wander_tau_s, 0.5, 1000.0);
  r.get("float_sigma_m", n.float_sigma_m, 0.0, 5.0);
  r.get("single_sigma_m", n.single_sigma_m, 0.0, 20.0);
  r.get("gyro_sigma_dps", n.gyro_sigma_dps, 0.0, 5.0);
  r.get("acc_sigma_g", n.acc_sigma_g, 0.0, 0.5);
  r.get("serial_latency_s", n.serial_latency_s, 0.0, 2.0);
  r.get("can_latency_s", n.can_latency_s, 0.0, 2.0);
  r.get("write_can", n.write_can);
  if (errors_given_reset && r.child("errors")) n.errors.clear();
  each(r, "errors", [&](MapReader& e) {
    NavErrorSpec err;
    e.get_enum("kind", err.kind,
               {{"bias", NavErrorKind::kBias},
                {"drift", NavErrorKind::kDrift},
                {"float", NavErrorKind::kFloat},
                {"single", NavErrorKind::kSingle},
                {"dropout", NavErrorKind::kDropout}});
    e.get_enum("axis", err.axis,
               {{"x", NavAxis::kX},
                {"y", NavAxis::kY},
                {"z", NavAxis::kZ},
                {"roll", NavAxis::kRoll},
                {"pitch", NavAxis::kPitch},
                {"yaw", NavAxis::kYaw}});
    e.get("value", err.value, -100.0, 100.0);
    e.get("from_s", err.from_s, 0.0, 1e6);
    e.get("to_s", err.to_s, 0.0, 1e9);
    e.get("ramp_s", err.ramp_s, 0.0, 100.0);
    const bool needs_axis = err.kind == NavErrorKind::kBias || err.kind == NavErrorKind::kDrift;
    if (needs_axis && err.axis == NavAxis::kNone) {
      fail(e.file(), e.child("kind"), e.field("axis"), "bias and drift need an axis");
    }
    if (err.to_s <= err.from_s) fail(e.file(), e.child("to_s"), e.field("to_s"), "must be > from_s");
    n.errors.push_back(err);
  });
}

void read_drive(MapReader& r, DriveSpec& d, bool survey) {
  if (r.child("route")) d.route.clear();
  each(r, "route", [&](MapReader& l) {
    RouteLeg leg;
    l.get("road", leg.road);
    l.get("from_m", leg.from_m, 0.0, 1e5);
    l.get("to_m", leg.to_m, -1.0, 1e5);
    if (leg.road.empty()) fail(l.file(), l.child("road"), l.field("road"), "required");
    d.route.push_back(leg);
  });
  r.get("lane_offset_m", d.lane_offset_m, -30.0, 30.0);
  r.get("speed_kmh", d.speed_kmh, 0.0, 80.0);
  r.get("max_lateral_accel", d.max_lateral_accel, 0.2, 8.0);
  r.get("accel", d.accel, 0.05, 5.0);
  r.get("start_speed_kmh", d.start_speed_kmh, -1.0, 80.0);
  sub(r, "shake", [&](MapReader& s) { read_shake(s, d.shake); });
  sub(r, "vehicle", [&](MapReader& v) {
    v.get("wheelbase_m", d.vehicle.wheelbase_m, 1.5, 12.0);
    v.get("track_m", d.vehicle.track_m, 1.0, 8.0);
    v.get("tyre_footprint_m", d.vehicle.tyre_footprint_m, 0.05, 2.0);
  });
  sub(r, "nav", [&](MapReader& n) { read_nav(n, d.nav, survey); });
}

void read_lidar(MapReader& r, LidarSpec& l) {
  r.get("zone_azimuth_deg", l.zone_azimuth_deg, -70.0, 70.0);
  r.get("zone_elevation_deg", l.zone_elevation_deg, -10.0, 10.0);
  r.get("zone_width_deg", l.zone_width_deg, 5.0, 30.0);
  r.get("zone_height_deg", l.zone_height_deg, 5.0, 30.0);
  r.get("scan_curvature_deg", l.scan_curvature_deg, -3.0, 3.0);
  r.get("mems_nonlinearity", l.mems_nonlinearity, 0.0, 1.4);
  r.get("range_sigma_m", l.range_sigma_m, 0.0, 0.5);
  r.get("range_sigma_per_100m", l.range_sigma_per_100m, 0.0, 0.5);
  r.get("max_range_10pct_m", l.max_range_10pct_m, 5.0, 400.0);
  r.get("max_range_m", l.max_range_m, 5.0, 327.0);
  r.get("min_range_m", l.min_range_m, 0.0, 5.0);
  r.get("dropout", l.dropout, 0.0, 1.0);
  r.get("temperature_c", l.temperature_c, -40.0, 120.0);
  r.get("temperature_drift_c_per_min", l.temperature_drift_c_per_min, -10.0, 10.0);
  r.get("dust_density", l.dust_density, 0.0, 2.0);
  r.get("dust_max_range_m", l.dust_max_range_m, 0.5, 100.0);
}

void read_world(MapReader& r, WorldSpec& w) {
  r.get("cell_m", w.cell_m, 0.05, 0.5);
  r.get("view_margin_m", w.view_margin_m, 10.0, 400.0);
  r.get("ground_slope_deg", w.ground_slope_deg, 2.0, 45.0);
  r.get("toe_band_m", w.toe_band_m, 0.0, 2.0);
  r.get("truth_raster_m", w.truth_raster_m, 0.05, 5.0);
  r.get("terrain_undulation_m", w.terrain_undulation_m, 0.0, 2.0);
}

}  // namespace

std::optional<std::int64_t> parse_utc(const std::string& text) {
  int y = 0, mo = 0, d = 0, h = 0, mi = 0;
  double sec = 0.0;
  char z = 0;
  if (std::sscanf(text.c_str(), "%4d-%2d-%2dT%2d:%2d:%lf%c", &y, &mo, &d, &h, &mi, &sec, &z) != 7 ||
      z != 'Z') {
    return std::nullopt;
  }
  if (y < 1980 || y > 2200 || mo < 1 || mo > 12 || d < 1 || d > 31 || h > 23 || mi > 59 ||
      sec < 0.0 || sec >= 60.0) {
    return std::nullopt;
  }
  std::tm tm{};
  tm.tm_year = y - 1900;
  tm.tm_mon = mo - 1;
  tm.tm_mday = d;
  tm.tm_hour = h;
  tm.tm_min = mi;
  tm.tm_sec = 0;
  const std::time_t t = timegm(&tm);
  return static_cast<std::int64_t>(t) * 1'000'000 + std::llround(sec * 1e6);
}

const char* to_string(ObjectType t) noexcept {
  switch (t) {
    case ObjectType::kHaulTruckLarge: return "haul_truck_large";
    case ObjectType::kHaulTruckSmall: return "haul_truck_small";
    case ObjectType::kShovel: return "shovel";
    case ObjectType::kPickup: return "pickup";
    case ObjectType::kCone: return "cone";
    case ObjectType::kBarrier: return "barrier";
    case ObjectType::kRock: return "rock";
    case ObjectType::kPerson: return "person";
  }
  return "unknown";
}

std::vector<std::string> validate(const Scenario& s) {
  std::vector<std::string> errors;
  std::set<std::string> ids;
  for (std::size_t i = 0; i < s.roads.size(); ++i) {
    const RoadSpec& r = s.roads[i];
    const std::string where = "roads[" + std::to_string(i) + "]";
    if (r.id.empty()) errors.push_back(where + ".id: required");
    if (!ids.insert(r.id).second) errors.push_back(where + ".id: duplicate id '" + r.id + "'");
    if (r.segments.empty()) errors.push_back(where + ".segments: at least one segment");
    if (r.branch && ids.count(r.branch->road) == 0) {
      errors.push_back(where + ".branch.road: '" + r.branch->road +
                       "' is not a road defined earlier in the file");
    }
    if (r.surface.pothole_radius_max_m < r.surface.pothole_radius_min_m) {
      errors.push_back(where + ".surface.pothole_radius_max_m: below pothole_radius_min_m");
    }
  }
  if (s.roads.empty()) errors.emplace_back("roads: at least one road");
  auto check_drive = [&](const DriveSpec& d, const std::string& where) {
    if (d.route.empty()) errors.push_back(where + ".route: at least one leg");
    for (std::size_t i = 0; i < d.route.size(); ++i) {
      if (ids.count(d.route[i].road) == 0) {
        errors.push_back(where + ".route[" + std::to_string(i) + "].road: unknown road '" +
                         d.route[i].road + "'");
      }
    }
    if (d.shake.freq_max_hz < d.shake.freq_min_hz) {
      errors.push_back(where + ".shake.freq_max_hz: below freq_min_hz");
    }
    if (d.shake.bounce_max_hz < d.shake.bounce_min_hz) {
      errors.push_back(where + ".shake.bounce_max_hz: below bounce_min_hz");
    }
  };
  check_drive(s.live, "live");
  check_drive(s.survey, "survey");
  for (std::size_t i = 0; i < s.puddles.size(); ++i) {
    if (ids.count(s.puddles[i].road) == 0) {
      errors.push_back("puddles[" + std::to_string(i) + "].road: unknown road '" +
                       s.puddles[i].road + "'");
    }
  }
  for (std::size_t i = 0; i < s.objects.size(); ++i) {
    const ObjectSpec& o = s.objects[i];
    const std::string where = "objects[" + std::to_string(i) + "]";
    if (!o.at_xy && o.road.empty()) errors.push_back(where + ": needs road or at_xy");
    if (!o.road.empty() && ids.count(o.road) == 0) {
      errors.push_back(where + ".road: unknown road '" + o.road + "'");
    }
    if (o.scatter && o.road.empty()) errors.push_back(where + ".scatter: needs a road");
    if (o.scatter && o.to_m <= o.at_m) errors.push_back(where + ".to_m: must be > at_m");
    if (o.size_range_m[1] < o.size_range_m[0]) {
      errors.push_back(where + ".size_range_m: max below min");
    }
  }
  if (s.lidar.max_range_m > 200.0 + 1e-9 && s.lidar.max_range_m > 327.0) {
    errors.emplace_back("lidar.max_range_m: above the 16-bit range field");
  }
  return errors;
}

Scenario parse_scenario(const std::string& text, const std::string& file) {
  YAML::Node root;
  try {
    root = YAML::Load(text);
  } catch (const YAML::ParserException& e) {
    throw std::runtime_error(file + ":" + std::to_string(e.mark.line + 1) + ": " + e.msg);
  }
  Scenario s;
  if (root.IsNull()) throw std::runtime_error(file + ":1: scenario: empty file");
  MapReader r(file, root, "");
  r.get("name", s.name);
  r.get("seed", s.seed);
  r.get("start_utc", s.start_utc);
  if (const auto t = parse_utc(s.start_utc)) {
    s.start_utc_us = *t;
  } else {
    fail(file, r.child("start_utc"), "start_utc", "expected YYYY-MM-DDTHH:MM:SS[.f]Z");
  }
  r.get("duration_s", s.duration_s, 0.1, 3600.0);
  r.get("survey_duration_s", s.survey_duration_s, -1.0, 3600.0);
  if (s.survey_duration_s != -1.0 && s.survey_duration_s < 0.1) {
    fail(file, r.child("survey_duration_s"), "survey_duration_s", "-1 or at least 0.1 s");
  }
  sub(r, "world", [&](MapReader& w) { read_world(w, s.world); });
  each(r, "roads", [&](MapReader& rr) {
    RoadSpec road;
    read_road(rr, road);
    if (road.id.empty()) fail(file, rr.child("id"), rr.field("id"), "required");
    s.roads.push_back(std::move(road));
  });
  each(r, "puddles", [&](MapReader& p) {
    PuddleSpec pu;
    p.get("road", pu.road);
    p.get("at_m", pu.at_m, 0.0, 1e5);
    p.get("offset_m", pu.offset_m, -50.0, 50.0);
    p.get("length_m", pu.length_m, 0.3, 50.0);
    p.get("width_m", pu.width_m, 0.3, 50.0);
    s.puddles.push_back(pu);
  });
  each(r, "piles", [&](MapReader& p) {
    PileSpec pi;
    p.get("at_xy", pi.at_xy, -1e5, 1e5);
    p.get("radius_m", pi.radius_m, 1.0, 100.0);
    p.get("height_m", pi.height_m, 0.3, 50.0);
    s.piles.push_back(pi);
  });
  each(r, "objects", [&](MapReader& o) {
    ObjectSpec obj;
    read_object(o, obj);
    s.objects.push_back(obj);
  });
  sub(r, "live", [&](MapReader& d) { read_drive(d, s.live, false); });
  // The survey starts as a copy of the live drive without its injected nav errors.
  s.survey = s.live;
  s.survey.nav.errors.clear();
  sub(r, "survey", [&](MapReader& d) { read_drive(d, s.survey, true); });
  sub(r, "lidar", [&](MapReader& l) { read_lidar(l, s.lidar); });
  r.done();

  const auto errors = validate(s);
  if (!errors.empty()) {
    std::string msg = file + ": invalid scenario:";
    for (const auto& e : errors) msg += "\n  " + e;
    throw std::runtime_error(msg);
  }
  return s;
}

Scenario load_scenario(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw std::runtime_error(path + ": cannot open scenario file");
  std::stringstream ss;
  ss << in.rdbuf();
  return parse_scenario(ss.str(), path);
}

}  // namespace pitseg::sim
