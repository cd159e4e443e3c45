#include "pitseg/config/rig_yaml.hpp"

#include <yaml-cpp/yaml.h>

#include <cmath>
#include <fstream>
#include <iomanip>
#include <set>
#include <sstream>
#include <stdexcept>

namespace pitseg::config {

namespace {

[[noreturn]] void fail(const std::string& name, const YAML::Node& n, const std::string& field,
                       const std::string& what) {
  const int line = n.IsDefined() ? n.Mark().line + 1 : 0;
  throw std::runtime_error(name + ":" + std::to_string(line) + ": " + field + ": " + what);
}

void check_keys(const std::string& name, const YAML::Node& map, const std::string& where,
                const std::set<std::string>& allowed) {
  if (!map.IsMap()) fail(name, map, where, "expected a mapping");
  for (const auto& kv : map) {
    if (!kv.first.IsScalar()) fail(name, kv.first, where, "expected a field name");
    const auto key = kv.first.as<std::string>();
    if (allowed.count(key) == 0) fail(name, kv.first, where + "." + key, "unknown field");
  }
}

double get_double(const std::string& name, const YAML::Node& parent, const std::string& where,
                  const std::string& key, double fallback) {
  const YAML::Node n = parent[key];
  if (!n) return fallback;
  try {
    const double v = n.as<double>();
    if (!std::isfinite(v)) fail(name, n, where + "." + key, "not a finite number");
    return v;
  } catch (const YAML::Exception&) {
    fail(name, n, where + "." + key, "expected a number");
  }
}

Eigen::Vector3d get_vec3(const std::string& name, const YAML::Node& parent,
                         const std::string& where, const std::string& key) {
  const YAML::Node n = parent[key];
  if (!n) return Eigen::Vector3d::Zero();
  if (!n.IsSequence() || n.size() != 3) fail(name, n, where + "." + key, "expected [x, y, z]");
  Eigen::Vector3d v;
  for (std::size_t i = 0; i < 3; ++i) {
    try {
      v[static_cast<Eigen::Index>(i)] = n[i].as<double>();
    } catch (const YAML::Exception&) {
      fail(name, n[i], where + "." + key, "expected a number");
    }
  }
  if (!v.allFinite()) fail(name, n, where + "." + key, "not finite");
  return v;
}

Eigen::Isometry3d get_mount(const std::string& name, const YAML::Node& root,
                            const std::string& key) {
  Eigen::Isometry3d t = Eigen::Isometry3d::Identity();
  const YAML::Node n = root[key];
  if (!n) return t;
  check_keys(name, n, key, {"translation_m", "rotation_rpy_deg"});
  const Eigen::Vector3d rpy = get_vec3(name, n, key, "rotation_rpy_deg");
  t.linear() = core::rotation_from_rpy_deg(rpy.x(), rpy.y(), rpy.z());
  t.translation() = get_vec3(name, n, key, "translation_m");
  return t;
}

}  // namespace

core::Rig parse_rig(const std::string& text, const std::string& name) {
  YAML::Node root;
  try {
    root = YAML::Load(text);
  } catch (const YAML::ParserException& e) {
    throw std::runtime_error(name + ":" + std::to_string(e.mark.line + 1) + ": " + e.msg);
  }
  core::Rig rig;
  if (root.IsNull()) return rig;
  check_keys(name, root, "rig", {"origin", "lidar", "ins", "nav"});
  if (const YAML::Node o = root["origin"]) {
    check_keys(name, o, "origin", {"latitude_deg", "longitude_deg", "height_m"});
    rig.origin.latitude_deg = get_double(name, o, "origin", "latitude_deg", 0.0);
    rig.origin.longitude_deg = get_double(name, o, "origin", "longitude_deg", 0.0);
    rig.origin.height_m = get_double(name, o, "origin", "height_m", 0.0);
    if (std::abs(rig.origin.latitude_deg) > 90.0) {
      fail(name, o["latitude_deg"], "origin.latitude_deg", "outside -90..90");
    }
    if (std::abs(rig.origin.longitude_deg) > 180.0) {
      fail(name, o["longitude_deg"], "origin.longitude_deg", "outside -180..180");
    }
  }
  rig.vehicle_from_lidar = get_mount(name, root, "lidar");
  const Eigen::Isometry3d ins = get_mount(name, root, "ins");
  rig.vehicle_from_ins = ins;
  rig.vehicle_from_ins.linear() = ins.linear() * core::vehicle_from_ins_nominal();
  if (const YAML::Node n = root["nav"]) {
    check_keys(name, n, "nav", {"leap_seconds", "altitude_datum", "geoid_separation_m"});
    const double leap = get_double(name, n, "nav", "leap_seconds", 18.0);
    if (leap < 0 || leap > 100 || leap != std::floor(leap)) {
      fail(name, n["leap_seconds"], "nav.leap_seconds", "expected a whole number 0..100");
    }
    rig.leap_seconds = static_cast<int>(leap);
    if (const YAML::Node d = n["altitude_datum"]) {
      if (!d.IsScalar()) fail(name, d, "nav.altitude_datum", "expected ellipsoidal or msl");
      const auto s = d.as<std::string>();
      if (s == "ellipsoidal") {
        rig.altitude_datum = core::AltitudeDatum::kEllipsoidal;
      } else if (s == "msl") {
        rig.altitude_datum = core::AltitudeDatum::kMsl;
      } else {
        fail(name, d, "nav.altitude_datum", "expected ellipsoidal or msl, got '" + s + "'");
      }
    }
    rig.geoid_separation_m = get_double(name, n, "nav", "geoid_separation_m", 0.0);
  }
  return rig;
}

core::Rig load_rig(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw std::runtime_error(path + ": cannot open rig file");
  std::stringstream ss;
  ss << in.rdbuf();
  return parse_rig(ss.str(), path);
}

std::string format_rig(const core::Rig& rig) {
  std::ostringstream o;
  o << std::setprecision(12);
  auto mount = [&](const char* key, const Eigen::Isometry3d& t) {
    const Eigen::Vector3d rpy = core::rpy_deg_from_rotation(t.linear());
    o << key << ":\n  translation_m: [" << t.translation().x() << ", " << t.translation().y()
      << ", " << t.translation().z() << "]\n  rotation_rpy_deg: [" << rpy.x() << ", " << rpy.y()
      << ", " << rpy.z() << "]\n";
  };
  o << "origin:\n  latitude_deg: " << rig.origin.latitude_deg
    << "\n  longitude_deg: " << rig.origin.longitude_deg << "\n  height_m: " << rig.origin.height_m
    << "\n";
  mount("lidar", rig.vehicle_from_lidar);
  Eigen::Isometry3d residual = rig.vehicle_from_ins;
  residual.linear() = rig.vehicle_from_ins.linear() * core::vehicle_from_ins_nominal().transpose();
  mount("ins", residual);
  o << "nav:\n  leap_seconds: " << rig.leap_seconds << "\n  altitude_datum: "
    << (rig.altitude_datum == core::AltitudeDatum::kMsl ? "msl" : "ellipsoidal")
    << "\n  geoid_separation_m: " << rig.geoid_separation_m << "\n";
  return o.str();
}

}  // namespace pitseg::config
