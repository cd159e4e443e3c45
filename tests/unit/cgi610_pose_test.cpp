// Nav samples → vehicle poses: the spec's ENU/quaternion vectors (test vectors §2), the real loop,
// the no-fix file, datum and lever arm, and the core PoseBuffer fed with real poses.
#include <gtest/gtest.h>

#include <GeographicLib/Geocentric.hpp>
#include <cmath>
#include <numbers>
#include <tuple>

#include "pitseg/core/pose.hpp"
#include "pitseg/core/rig.hpp"
#include "pitseg/drivers/cgi610/encoder.hpp"
#include "pitseg/drivers/cgi610/gpchc.hpp"
#include "pitseg/drivers/cgi610/pose_converter.hpp"
#include "pitseg/drivers/cgi610/stream_parser.hpp"
#include "support/cgi610_vectors.hpp"
#include "support/nav_collect.hpp"

namespace pitseg::drivers::cgi610 {
namespace {

std::vector<NavSample> decode_log(const std::string& path) {
  test::CollectingNavSink sink;
  StreamParser p({}, sink);
  p.feed(test::as_bytes(test::read_file(path)));
  p.finish();
  return sink.samples;
}

// Origin = line 1 of file 1, altitude taken as ellipsoidal; INS frame = vehicle frame rotated by
// the nominal mount (the spec's "FLU device frame"), no lever arm.
core::Rig spec_rig() {
  core::Rig rig;
  rig.origin = {29.74681117, 106.55385485, 258.31};
  rig.vehicle_from_ins = Eigen::Isometry3d::Identity();
  rig.vehicle_from_ins.linear() = core::vehicle_from_ins_nominal();
  return rig;
}

TEST(Pose, OriginEcefMatchesTheSpec) {
  double x = 0, y = 0, z = 0;
  GeographicLib::Geocentric::WGS84().Forward(29.74681117, 106.55385485, 258.31, x, y, z);
  EXPECT_NEAR(x, -1579138.1177, 1e-3);
  EXPECT_NEAR(y, 5312738.2572, 1e-3);
  EXPECT_NEAR(z, 3146165.0523, 1e-3);
}

TEST(Pose, SpecEnuAndQuaternionVectors) {
  const auto samples = decode_log(test::kLog1);
  ASSERT_EQ(samples.size(), 4643U);
  const PoseConverter conv(spec_rig());
  struct Vec {
    std::size_t line;
    double e, n, u, yaw_deg;
    double qx, qy, qz, qw;
  };
  const std::array<Vec, 3> vectors{{
      {1001, 22.976, -23.370, -2.280, 8.63, 0.004812, 0.009289, 0.075187, 0.997115},
      {2001, 76.897, -22.277, -4.271, 38.03, 0.000998, 0.015850, 0.325690, 0.945343},
      {4643, -1.775, -3.123, -5.450, -66.12, -0.000337, -0.000197, -0.545517, 0.838100},
  }};
  for (const Vec& v : vectors) {
    const NavSample& s = samples[v.line - 1];
    const core::PoseSample p = conv.convert(s);
    ASSERT_TRUE(p.usable) << v.line;
    EXPECT_NEAR(p.position.x(), v.e, 1e-3) << v.line;
    EXPECT_NEAR(p.position.y(), v.n, 1e-3) << v.line;
    EXPECT_NEAR(p.position.z(), v.u, 1e-3) << v.line;
    Eigen::Quaterniond q = p.rotation;
    if (q.w() < 0) q.coeffs() = -q.coeffs();
    EXPECT_NEAR(q.x(), v.qx, 1e-6) << v.line;
    EXPECT_NEAR(q.y(), v.qy, 1e-6) << v.line;
    EXPECT_NEAR(q.z(), v.qz, 1e-6) << v.line;
    EXPECT_NEAR(q.w(), v.qw, 1e-6) << v.line;
    // ENU yaw = 90° − heading; the vehicle's +x is its nose.
    const Eigen::Vector3d nose = p.rotation * Eigen::Vector3d::UnitX();
    EXPECT_NEAR(std::atan2(nose.y(), nose.x()) * 180.0 / std::numbers::pi, v.yaw_deg, 0.05) << v.line;
    // The same as ROS setRPY(roll, -pitch, 90° - heading) (spec §8).
    const Eigen::Matrix3d rpy = core::rotation_from_rpy_deg(s.roll_deg, -s.pitch_deg, 90.0 - s.heading_deg);
    EXPECT_TRUE(rpy.isApprox(p.rotation.toRotationMatrix(), 1e-12)) << v.line;
  }
}

TEST(Pose, RotationConventionPhysics) {
  // Heading 90° (east): the device's Y (forward) axis points east.
  const Eigen::Matrix3d r = enu_from_device(90.0, 0.0, 0.0);
  EXPECT_TRUE((r * Eigen::Vector3d::UnitY()).isApprox(Eigen::Vector3d::UnitX(), 1e-12));
  // Pitch up: forward tilts up. Roll right side down: the right axis tilts down.
  EXPECT_GT((enu_from_device(0.0, 10.0, 0.0) * Eigen::Vector3d::UnitY()).z(), 0.0);
  EXPECT_LT((enu_from_device(0.0, 0.0, 10.0) * Eigen::Vector3d::UnitX()).z(), 0.0);
  // Spec §3.3: level specific force in RFU is (−cosθ sinφ, sinθ, cosθ cosφ).
  const double th = -1.54 * std::numbers::pi / 180, ph = 2.44 * std::numbers::pi / 180;
  const Eigen::Vector3d g_body = enu_from_device(323.16, -1.54, 2.44).transpose() * Eigen::Vector3d::UnitZ();
  EXPECT_NEAR(g_body.x(), -std::cos(th) * std::sin(ph), 1e-12);
  EXPECT_NEAR(g_body.y(), std::sin(th), 1e-12);
  EXPECT_NEAR(g_body.z(), std::cos(th) * std::cos(ph), 1e-12);
  EXPECT_NEAR(g_body.x(), -0.0424, 5e-4);  // sentence D measured (−0.0424, −0.0269)
  EXPECT_NEAR(g_body.y(), -0.0269, 5e-4);
}

TEST(Pose, LogOneIsALoopClosingWithinAbout3Point6Metres) {
  const auto samples = decode_log(test::kLog1);
  core::Rig rig = spec_rig();
  PoseConverter conv(rig);
  double travelled = 0.0;
  Eigen::Vector3d prev = Eigen::Vector3d::Zero();
  std::size_t usable = 0;
  for (std::size_t i = 0; i < samples.size(); ++i) {
    const core::PoseSample p = conv.convert(samples[i]);
    if (!p.usable) continue;
    ++usable;
    if (i > 0) travelled += (p.position - prev).head<2>().norm();
    prev = p.position;
    EXPECT_EQ(p.fix, core::NavFix::kSingle);
    EXPECT_FLOAT_EQ(p.sigma_xy, 1.2F);  // GPCHC has no σ: the SPP entry of the table
  }
  EXPECT_EQ(usable, 4643U);
  const core::PoseSample first = conv.convert(samples.front());
  const core::PoseSample last = conv.convert(samples.back());
  EXPECT_NEAR(first.position.norm(), 0.0, 1e-6);
  const double closure = (last.position - first.position).head<2>().norm();
  EXPECT_NEAR(closure, 3.6, 0.3);
  EXPECT_GT(travelled, 100.0);  // a loop, not a standstill
}

TEST(Pose, LogTwoHasNoUsablePose) {
  const auto samples = decode_log(test::kLog2);
  ASSERT_EQ(samples.size(), 634U);
  PoseConverter conv(spec_rig());
  core::PoseBuffer buffer;
  for (const NavSample& s : samples) {
    const core::PoseSample p = conv.convert(s);
    EXPECT_FALSE(p.usable);
    EXPECT_EQ(p.fix, core::NavFix::kNone);
    EXPECT_TRUE(p.velocity.isZero());  // the frozen velocities are dropped
    EXPECT_FALSE(buffer.push(p));
  }
  EXPECT_TRUE(buffer.empty());
  EXPECT_EQ(buffer.rejected_unusable(), 634U);
}

TEST(Pose, MslDatumAndLeverArm) {
  const auto samples = decode_log(test::kLog1);
  core::Rig rig = spec_rig();
  rig.altitude_datum = core::AltitudeDatum::kMsl;
  rig.geoid_separation_m = -28.5;
  const PoseConverter msl(rig);
  EXPECT_DOUBLE_EQ(msl.ellipsoidal_height(samples[0]), 258.31 - 28.5);
  EXPECT_NEAR(msl.convert(samples[0]).position.z(), -28.5, 1e-6);
  // An INS 1.5 m ahead of and 2 m above the vehicle origin: the vehicle sits behind and below it.
  core::Rig arm = spec_rig();
  arm.vehicle_from_ins.translation() = Eigen::Vector3d(1.5, 0.0, 2.0);
  const PoseConverter with_arm(arm);
  const PoseConverter without(spec_rig());
  for (const std::size_t i : {std::size_t{0}, std::size_t{1000}, std::size_t{2000}}) {
    const core::PoseSample a = with_arm.convert(samples[i]);
    const core::PoseSample b = without.convert(samples[i]);
    const Eigen::Vector3d nose = b.rotation * Eigen::Vector3d::UnitX();
    const Eigen::Vector3d up = b.rotation * Eigen::Vector3d::UnitZ();
    EXPECT_TRUE((a.position - (b.position - 1.5 * nose - 2.0 * up)).norm() < 1e-9) << i;
    EXPECT_TRUE(a.rotation.isApprox(b.rotation, 1e-12));
  }
}

TEST(Pose, SigmaFromTheSampleWhenGiven) {
  auto samples = decode_log(test::kLog1);
  NavSample s = samples[0];
  s.sigma_position_enu_m = {0.3, 0.4, 0.9};
  s.sigma_roll_deg = 0.1;
  s.sigma_pitch_deg = 0.2;
  s.sigma_heading_deg = 0.7;
  s.has.sigma_position = s.has.sigma_attitude = true;
  const PoseConverter conv(spec_rig());
  const core::PoseSample p = conv.convert(s);
  EXPECT_FLOAT_EQ(p.sigma_xy, 0.4F);
  EXPECT_FLOAT_EQ(p.sigma_z, 0.9F);
  EXPECT_FLOAT_EQ(p.sigma_att_deg, 0.2F);
  EXPECT_FLOAT_EQ(p.sigma_yaw_deg, 0.7F);
  s.quality = classify_status(0x42);
  s.has.sigma_position = s.has.sigma_attitude = false;
  EXPECT_FLOAT_EQ(conv.convert(s).sigma_xy, 0.02F);
  EXPECT_EQ(conv.convert(s).fix, core::NavFix::kRtkFixed);
  s.quality = classify_status(0x62);  // SPP without dual-antenna heading
  EXPECT_FALSE(conv.convert(s).usable);
  s.quality = classify_status(0x11);  // heading but GNSS-only: INS not aligned
  EXPECT_FALSE(conv.convert(s).usable);
  s.quality = classify_status(0x32);  // integrated dead reckoning
  EXPECT_FALSE(conv.convert(s).usable);
}

TEST(Pose, BufferInterpolatesRealPoses) {
  const auto samples = decode_log(test::kLog1);
  const PoseConverter conv(spec_rig());
  core::PoseBuffer buffer;
  std::vector<core::PoseSample> poses;
  for (const NavSample& s : samples) {
    poses.push_back(conv.convert(s));
    EXPECT_TRUE(buffer.push(poses.back()));
  }
  EXPECT_EQ(buffer.size(), 4096U);  // capacity: the oldest were overwritten
  for (std::size_t i = 4643 - 4000; i + 1 < 4643; i += 250) {
    const core::PoseQuery q = buffer.at(poses[i].utc_us + 25'000);
    ASSERT_EQ(q.status, core::PoseStatus::kInterpolated);
    const Eigen::Vector3d mid = 0.5 * (poses[i].position + poses[i + 1].position);
    EXPECT_LT((q.pose.translation() - mid).norm(), 1e-9);
    EXPECT_EQ(q.gap_us, 50'000);
    EXPECT_FLOAT_EQ(q.sigma_xy, 1.2F);
  }
  EXPECT_EQ(buffer.at(poses.back().utc_us + 100'000).status, core::PoseStatus::kExtrapolated);
  EXPECT_EQ(buffer.at(poses.back().utc_us + 200'000).status, core::PoseStatus::kOutOfRange);
  EXPECT_EQ(buffer.at(poses[100].utc_us).status, core::PoseStatus::kOutOfRange);  // overwritten
}

}  // namespace
}  // namespace pitseg::drivers::cgi610

namespace pitseg::drivers::cgi610 {
namespace {

TEST(Pose, AnglesInvertTheRotation) {
  for (const auto& [h, p, r] : {std::tuple{167.85, 0.77, 0.43}, std::tuple{359.99, -12.0, 35.0},
                                std::tuple{0.0, 80.0, -170.0}, std::tuple{243.7591, -1.554, 2.4554}}) {
    const Eigen::Vector3d a = device_angles_deg(enu_from_device(h, p, r));
    EXPECT_NEAR(a.x(), h, 1e-9);
    EXPECT_NEAR(a.y(), p, 1e-9);
    EXPECT_NEAR(a.z(), r, 1e-9);
  }
}

TEST(Pose, ToNavSampleRoundTripsThroughConvertAndGpchc) {
  core::Rig rig;
  rig.origin = {-23.36, 119.73, 600.0};
  rig.vehicle_from_ins = Eigen::Isometry3d::Identity();
  rig.vehicle_from_ins.linear() = core::rotation_from_rpy_deg(0.5, -1.0, 2.0) * core::vehicle_from_ins_nominal();
  rig.vehicle_from_ins.translation() = Eigen::Vector3d(1.5, 0.2, 2.0);
  rig.altitude_datum = core::AltitudeDatum::kMsl;
  rig.geoid_separation_m = -12.5;
  const PoseConverter conv(rig);
  Eigen::Isometry3d truth = Eigen::Isometry3d::Identity();
  truth.linear() = core::rotation_from_rpy_deg(1.5, -3.0, 123.0);
  truth.translation() = Eigen::Vector3d(812.3, -455.1, -37.9);
  const std::int64_t utc = 1'716'022'857'450'000;
  const NavSample n = conv.to_nav_sample(truth, utc, {3.0, -4.0, 0.1});
  EXPECT_TRUE(n.usable());
  EXPECT_EQ(n.gps_week, 2314);
  EXPECT_NEAR(n.gps_tow_s, 550875.45, 1e-9);
  EXPECT_NEAR(n.speed_mps, 5.0, 1e-12);
  EXPECT_EQ(n.quality.fix, core::NavFix::kRtkFixed);
  const core::PoseSample back = conv.convert(n);
  ASSERT_TRUE(back.usable);
  EXPECT_EQ(back.utc_us, utc);
  EXPECT_LT((back.position - truth.translation()).norm(), 1e-6);
  EXPECT_TRUE(back.rotation.toRotationMatrix().isApprox(truth.linear(), 1e-9));
  // Through the serial text: GPCHC's 1e-8 deg and 0.01 deg/0.01 m give millimetres and centidegrees.
  SentenceView v;
  const std::string line = format_gpchc(n);
  ASSERT_EQ(split_sentence(line, v), SentenceStatus::kOk);
  NavSample parsed;
  unsigned empty = 0;
  ASSERT_EQ(decode_gpchc(v, {rig.leap_seconds}, parsed, empty), SentenceStatus::kOk);
  const core::PoseSample text = conv.convert(parsed);
  ASSERT_TRUE(text.usable);
  EXPECT_LT((text.position - truth.translation()).head<2>().norm(), 0.01);
  EXPECT_LT(std::abs(text.position.z() - truth.translation().z()), 0.01);
  EXPECT_LT(text.rotation.angularDistance(Eigen::Quaterniond(truth.linear())), 0.01 * std::numbers::pi / 180 * 2);
  // The level-moving specific force reads +1 g on a level unit.
  const NavSample level = PoseConverter(spec_rig()).to_nav_sample(Eigen::Isometry3d::Identity(), utc);
  EXPECT_NEAR(level.accel_g.z(), 1.0, 1e-12);
  EXPECT_NEAR(level.heading_deg, 90.0, 1e-9);  // vehicle +x = east => heading 90°
}

}  // namespace
}  // namespace pitseg::drivers::cgi610
