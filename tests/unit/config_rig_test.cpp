// Rig YAML: the shipped file loads, values round-trip, errors name file, line and field.
#include <gtest/gtest.h>

#include "pitseg/config/rig_yaml.hpp"

namespace pitseg::config {
namespace {

TEST(RigYaml, ShippedRigLoads) {
  const core::Rig rig = load_rig(std::string(PITSEG_SOURCE_DIR) + "/config/rig.yaml");
  EXPECT_NEAR(rig.origin.latitude_deg, -23.36, 1e-9);
  EXPECT_NEAR(rig.vehicle_from_lidar.translation().z(), 3.5, 1e-12);
  EXPECT_EQ(rig.leap_seconds, 18);
  // With a zero residual the INS rotation is the nominal device mount.
  EXPECT_TRUE(rig.vehicle_from_ins.linear().isApprox(core::vehicle_from_ins_nominal()));
}

TEST(RigYaml, FormatRoundTrips) {
  core::Rig rig;
  rig.origin = {12.5, -70.25, 3100.0};
  rig.vehicle_from_lidar.linear() = core::rotation_from_rpy_deg(1.0, 9.0, -2.0);
  rig.vehicle_from_lidar.translation() = Eigen::Vector3d(4.1, -0.2, 3.3);
  rig.vehicle_from_ins.linear() = core::rotation_from_rpy_deg(0.5, 0.0, 1.0) *
                                  core::vehicle_from_ins_nominal();
  rig.leap_seconds = 17;
  rig.altitude_datum = core::AltitudeDatum::kMsl;
  const core::Rig back = parse_rig(format_rig(rig), "roundtrip");
  EXPECT_TRUE(back.vehicle_from_lidar.isApprox(rig.vehicle_from_lidar, 1e-9));
  EXPECT_TRUE(back.vehicle_from_ins.isApprox(rig.vehicle_from_ins, 1e-9));
  EXPECT_EQ(back.leap_seconds, 17);
  EXPECT_EQ(back.altitude_datum, core::AltitudeDatum::kMsl);
  EXPECT_DOUBLE_EQ(back.origin.longitude_deg, -70.25);
}

void expect_error(const std::string& yaml, const std::string& needle) {
  try {
    (void)parse_rig(yaml, "bad.yaml");
    FAIL() << "no error for: " << yaml;
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find(needle), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("bad.yaml:"), std::string::npos) << e.what();
  }
}

TEST(RigYaml, ErrorsNameTheField) {
  expect_error("lidar:\n  translation_m: [1, 2]\n", "bad.yaml:2: lidar.translation_m");
  expect_error("origin:\n  latitude_deg: 95\n", "origin.latitude_deg");
  expect_error("origin:\n  latitude_deg: north\n", "expected a number");
  expect_error("lidr: {}\n", "rig.lidr: unknown field");
  expect_error("nav:\n  altitude_datum: geoid\n", "nav.altitude_datum");
  expect_error("nav:\n  leap_seconds: 18.5\n", "nav.leap_seconds");
  expect_error("lidar: [1, 2\n", "bad.yaml:");
  expect_error("{[]: 1}\n", "rig: expected a field name");  // fuzz_rig_yaml
  expect_error("nav:\n  altitude_datum: {a: [0, 90]}\n", "bad.yaml:2: nav.altitude_datum");  // fuzz_rig_yaml
  EXPECT_THROW((void)load_rig("/nonexistent/rig.yaml"), std::runtime_error);
}

// A lidar looking straight down (pitch 90°): roll and yaw are one rotation there, and the file
// written back must still give the same mount (fuzz_rig_yaml found it did not).
TEST(RigYaml, PitchNinetyRoundTrips) {
  for (const double pitch : {90.0, -90.0}) {
    core::Rig rig;
    rig.vehicle_from_lidar.linear() = core::rotation_from_rpy_deg(10.0, pitch, 184.0);
    const core::Rig back = parse_rig(format_rig(rig), "roundtrip");
    EXPECT_TRUE(back.vehicle_from_lidar.linear().isApprox(rig.vehicle_from_lidar.linear(), 1e-9))
        << "pitch " << pitch << "\n" << back.vehicle_from_lidar.linear();
    const Eigen::Vector3d rpy = core::rpy_deg_from_rotation(rig.vehicle_from_lidar.linear());
    EXPECT_NEAR(rpy.y(), pitch, 1e-9);
    EXPECT_EQ(rpy.z(), 0.0);
  }
}

}  // namespace
}  // namespace pitseg::config
