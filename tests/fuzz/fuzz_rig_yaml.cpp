// config/rig.yaml text through parse_rig: any failure must be a std::runtime_error naming the
// file; an accepted rig must hold finite, orthonormal extrinsics and read back from format_rig().
//
// Input: the YAML text.

#include <cmath>
#include <stdexcept>
#include <string>

#include "fuzz/fuzz_input.hpp"
#include "pitseg/config/rig_yaml.hpp"

namespace {

using namespace pitseg;

constexpr const char* kName = "fuzz/rig.yaml";

void check_mount(const Eigen::Isometry3d& t) {
  PITSEG_FUZZ_CHECK(t.matrix().allFinite());
  const Eigen::Matrix3d r = t.linear();
  PITSEG_FUZZ_CHECK((r * r.transpose() - Eigen::Matrix3d::Identity()).cwiseAbs().maxCoeff() < 1e-9);
}

bool close(const Eigen::Isometry3d& a, const Eigen::Isometry3d& b) {
  const double scale = std::max(1.0, a.translation().cwiseAbs().maxCoeff());
  return (a.linear() - b.linear()).cwiseAbs().maxCoeff() < 1e-6 &&
         (a.translation() - b.translation()).cwiseAbs().maxCoeff() < 1e-9 * scale;
}

bool close(double a, double b) { return std::abs(a - b) <= 1e-9 * std::max(1.0, std::abs(a)); }

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string text(fuzz::as_text({data, size}));
  core::Rig rig;
  try {
    rig = config::parse_rig(text, kName);
  } catch (const std::runtime_error& e) {
    PITSEG_FUZZ_CHECK(std::string(e.what()).rfind(std::string(kName) + ":", 0) == 0);
    return 0;
  }
  check_mount(rig.vehicle_from_lidar);
  check_mount(rig.vehicle_from_ins);
  PITSEG_FUZZ_CHECK(std::abs(rig.origin.latitude_deg) <= 90.0);
  PITSEG_FUZZ_CHECK(std::abs(rig.origin.longitude_deg) <= 180.0);
  PITSEG_FUZZ_CHECK(std::isfinite(rig.origin.height_m) && std::isfinite(rig.geoid_separation_m));
  PITSEG_FUZZ_CHECK(rig.leap_seconds >= 0 && rig.leap_seconds <= 100);

  const core::Rig again = config::parse_rig(config::format_rig(rig), kName);
  PITSEG_FUZZ_CHECK(close(rig.vehicle_from_lidar, again.vehicle_from_lidar));
  PITSEG_FUZZ_CHECK(close(rig.vehicle_from_ins, again.vehicle_from_ins));
  PITSEG_FUZZ_CHECK(close(rig.origin.latitude_deg, again.origin.latitude_deg));
  PITSEG_FUZZ_CHECK(close(rig.origin.longitude_deg, again.origin.longitude_deg));
  PITSEG_FUZZ_CHECK(close(rig.origin.height_m, again.origin.height_m));
  PITSEG_FUZZ_CHECK(rig.leap_seconds == again.leap_seconds);
  PITSEG_FUZZ_CHECK(rig.altitude_datum == again.altitude_datum);
  return 0;
}
