// Pose buffer: interpolation, extrapolation, gaps, ordering; rig rotations.
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "pitseg/core/pose.hpp"
#include "pitseg/core/rig.hpp"

namespace pitseg::core {
namespace {

PoseSample sample(std::int64_t t_us, double x, double yaw_deg, NavFix fix = NavFix::kRtkFixed) {
  PoseSample s;
  s.utc_us = t_us;
  s.position = {x, 2.0 * x, 0.1 * x};
  s.rotation = Eigen::AngleAxisd(yaw_deg * std::numbers::pi / 180.0, Eigen::Vector3d::UnitZ());
  s.velocity = {10.0, 20.0, 1.0};
  s.fix = fix;
  s.usable = fix != NavFix::kNone;
  s.sigma_xy = fix == NavFix::kRtkFixed ? 0.02F : 1.0F;
  return s;
}

double yaw_deg(const Eigen::Isometry3d& t) {
  return std::atan2(t.linear()(1, 0), t.linear()(0, 0)) * 180.0 / std::numbers::pi;
}

TEST(PoseBuffer, InterpolatesPositionAndRotation) {
  PoseBuffer b;
  ASSERT_TRUE(b.push(sample(1'000'000, 0.0, 10.0)));
  ASSERT_TRUE(b.push(sample(1'050'000, 0.5, 20.0)));
  ASSERT_TRUE(b.push(sample(1'100'000, 1.0, 30.0)));
  const PoseQuery q = b.at(1'075'000);
  EXPECT_EQ(q.status, PoseStatus::kInterpolated);
  EXPECT_NEAR(q.pose.translation().x(), 0.75, 1e-9);
  EXPECT_NEAR(q.pose.translation().y(), 1.5, 1e-9);
  EXPECT_NEAR(yaw_deg(q.pose), 25.0, 1e-9);
  EXPECT_EQ(q.gap_us, 50'000);
  EXPECT_EQ(q.fix, NavFix::kRtkFixed);
  EXPECT_EQ(b.at(1'050'000).pose.translation().x(), 0.5);  // exact sample
}

TEST(PoseBuffer, SlerpTakesTheShortWayAcrossNorth) {
  PoseBuffer b;
  b.push(sample(0, 0.0, 179.0));
  b.push(sample(100'000, 1.0, -179.0));
  EXPECT_NEAR(std::abs(yaw_deg(b.at(50'000).pose)), 180.0, 1e-6);
}

TEST(PoseBuffer, ExtrapolatesABoundedTimeWithGrowingSigma) {
  PoseBuffer b;
  b.push(sample(0, 0.0, 0.0));
  b.push(sample(50'000, 0.5, 0.0));
  const PoseQuery q = b.at(150'000);
  EXPECT_EQ(q.status, PoseStatus::kExtrapolated);
  EXPECT_NEAR(q.pose.translation().x(), 0.5 + 10.0 * 0.1, 1e-9);  // constant velocity
  EXPECT_GT(q.sigma_xy, 0.02F);
  EXPECT_EQ(b.at(50'000 + 200'000).status, PoseStatus::kOutOfRange);
  EXPECT_EQ(b.at(-200'000).status, PoseStatus::kOutOfRange);
  EXPECT_FALSE(b.at(-200'000).ok());
}

TEST(PoseBuffer, GapsAreReportedNotTrusted) {
  PoseBuffer b;
  b.push(sample(0, 0.0, 0.0));
  b.push(sample(1'000'000, 1.0, 0.0));  // a 1 s dropout
  const PoseQuery q = b.at(500'000);
  EXPECT_EQ(q.status, PoseStatus::kGap);
  EXPECT_FALSE(q.ok());
  EXPECT_EQ(q.gap_us, 1'000'000);
}

// A recording played in a loop (or a position reset): the sample after the last one of a pass is
// the first of the next, a kilometre back. Poses between them are the last pass's pose carried on,
// never halfway along the jump; a jump within a plausible drive (an RTK fix settling by a metre)
// is still interpolated.
TEST(PoseBuffer, APositionJumpIsNotInterpolatedAcross) {
  PoseBuffer b;
  b.push(sample(0, 0.0, 0.0));
  b.push(sample(50'000, 0.5, 0.0));
  b.push(sample(100'000, -1000.0, 90.0));  // the loop's start
  const PoseQuery q = b.at(75'000);
  EXPECT_EQ(q.status, PoseStatus::kExtrapolated);
  EXPECT_NEAR(q.pose.translation().x(), 0.5 + 10.0 * 0.025, 1e-9);  // the older sample's velocity
  EXPECT_NEAR(yaw_deg(q.pose), 0.0, 1e-9);
  EXPECT_EQ(b.at(100'000).status, PoseStatus::kInterpolated);  // the new trajectory's own sample
  EXPECT_NEAR(b.at(100'000).pose.translation().x(), -1000.0, 1e-9);
  // Too long after the last sample before the jump to carry it on: a gap, not trusted.
  PoseBuffer g;
  g.push(sample(0, 0.0, 0.0));
  g.push(sample(240'000, -1000.0, 0.0));
  const PoseQuery qg = g.at(200'000);
  EXPECT_EQ(qg.status, PoseStatus::kGap);
  EXPECT_EQ(qg.gap_us, 240'000);
  EXPECT_FALSE(qg.ok());
  // A metre in 50 ms (x moves 1, y 2, z 0.1: 2.2 m) is within a drive: interpolated.
  PoseBuffer s;
  s.push(sample(0, 0.0, 0.0));
  s.push(sample(50'000, 1.0, 0.0));
  EXPECT_EQ(s.at(25'000).status, PoseStatus::kInterpolated);
  EXPECT_NEAR(s.at(25'000).pose.translation().x(), 0.5, 1e-9);
}

TEST(PoseBuffer, RejectsUnusableAndOutOfOrderSamples) {
  PoseBuffer b;
  EXPECT_FALSE(b.push(sample(0, 0.0, 0.0, NavFix::kNone)));
  EXPECT_TRUE(b.push(sample(10, 0.0, 0.0)));
  EXPECT_FALSE(b.push(sample(10, 0.0, 0.0)));
  EXPECT_FALSE(b.push(sample(5, 0.0, 0.0)));
  PoseSample nan = sample(20, 0.0, 0.0);
  nan.position.x() = std::nan("");
  EXPECT_FALSE(b.push(nan));
  EXPECT_EQ(b.rejected_unusable(), 2U);
  EXPECT_EQ(b.rejected_order(), 2U);
  EXPECT_EQ(b.size(), 1U);
  EXPECT_EQ(PoseBuffer().at(0).status, PoseStatus::kEmpty);
}

TEST(PoseBuffer, RingKeepsTheNewestWhenFull) {
  PoseBufferConfig c;
  c.capacity = 4;
  PoseBuffer b(c);
  for (int i = 0; i < 10; ++i) b.push(sample(i * 50'000, i, 0.0));
  EXPECT_EQ(b.size(), 4U);
  EXPECT_EQ(b.oldest().utc_us, 6 * 50'000);
  EXPECT_EQ(b.newest().utc_us, 9 * 50'000);
  EXPECT_NEAR(b.at(7 * 50'000 + 25'000).pose.translation().x(), 7.5, 1e-9);
}

TEST(PoseBuffer, WorseFixOfTheBracketWins) {
  PoseBuffer b;
  b.push(sample(0, 0.0, 0.0, NavFix::kRtkFixed));
  b.push(sample(50'000, 0.0, 0.0, NavFix::kRtkFloat));
  const PoseQuery q = b.at(10'000);
  EXPECT_EQ(q.fix, NavFix::kRtkFloat);
  EXPECT_FLOAT_EQ(q.sigma_xy, 1.0F);
}

TEST(PoseBuffer, ExtrapolatesBackwardsBeforeTheOldestSample) {
  PoseBuffer b;
  b.push(sample(1'000'000, 0.0, 0.0));
  b.push(sample(1'050'000, 0.5, 0.0));
  const PoseQuery q = b.at(900'000);
  EXPECT_EQ(q.status, PoseStatus::kExtrapolated);
  EXPECT_NEAR(q.pose.translation().x(), 0.0 - 10.0 * 0.1, 1e-9);  // velocity 10 m/s, 0.1 s back
  EXPECT_EQ(q.gap_us, 100'000);
}

TEST(PoseBuffer, OneSampleAnswersAtItsTimeAndNearby) {
  PoseBuffer b;
  b.push(sample(500, 3.0, 45.0));
  EXPECT_EQ(b.at(500).status, PoseStatus::kInterpolated);
  EXPECT_NEAR(b.at(500).pose.translation().x(), 3.0, 1e-12);
  EXPECT_EQ(b.at(50'500).status, PoseStatus::kExtrapolated);
  EXPECT_EQ(b.at(500 + 1'000'000).status, PoseStatus::kOutOfRange);
  b.clear();
  EXPECT_TRUE(b.empty());
  EXPECT_EQ(b.at(500).status, PoseStatus::kEmpty);
}

TEST(PoseBuffer, OppositeQuaternionSignsInterpolateAsTheSameRotation) {
  PoseBuffer b;
  PoseSample a = sample(0, 0.0, 30.0);
  PoseSample c = sample(100'000, 1.0, 30.0);
  c.rotation.coeffs() = -c.rotation.coeffs();  // same rotation, other hemisphere
  b.push(a);
  b.push(c);
  EXPECT_NEAR(yaw_deg(b.at(50'000).pose), 30.0, 1e-9);
}

TEST(PoseBuffer, UnnormalisedRotationsAreNormalisedOnPush) {
  PoseBuffer b;
  PoseSample a = sample(0, 0.0, 10.0);
  a.rotation.coeffs() *= 3.0;
  b.push(a);
  b.push(sample(100'000, 1.0, 20.0));
  const PoseQuery q = b.at(50'000);
  EXPECT_NEAR(q.pose.linear().determinant(), 1.0, 1e-12);
  EXPECT_NEAR(yaw_deg(q.pose), 15.0, 1e-9);
}

TEST(PoseBuffer, ZeroQuaternionIsRejectedNotNormalisedToNan) {
  PoseBuffer b;
  PoseSample z = sample(0, 0.0, 0.0);
  z.rotation.coeffs().setZero();
  EXPECT_FALSE(b.push(z));
  EXPECT_EQ(b.rejected_unusable(), 1U);
  EXPECT_TRUE(b.empty());
}

TEST(PoseBuffer, BinarySearchAcrossTheRingSeam) {
  PoseBufferConfig c;
  c.capacity = 5;
  PoseBuffer b(c);
  for (int i = 0; i < 13; ++i) b.push(sample(i * 10'000, i, 0.0));  // head is mid-ring
  for (int i = 8; i < 12; ++i) {
    EXPECT_NEAR(b.at(i * 10'000 + 5'000).pose.translation().x(), i + 0.5, 1e-9) << i;
    EXPECT_NEAR(b.at(i * 10'000).pose.translation().x(), i, 1e-9) << i;
  }
}

TEST(Rig, RpyRoundTripAndConvention) {
  const Eigen::Matrix3d r = rotation_from_rpy_deg(3.0, -7.0, 120.0);
  const Eigen::Vector3d rpy = rpy_deg_from_rotation(r);
  EXPECT_NEAR(rpy.x(), 3.0, 1e-9);
  EXPECT_NEAR(rpy.y(), -7.0, 1e-9);
  EXPECT_NEAR(rpy.z(), 120.0, 1e-9);
  // Positive pitch tilts +x down.
  const Eigen::Vector3d x = rotation_from_rpy_deg(0.0, 10.0, 0.0) * Eigen::Vector3d::UnitX();
  EXPECT_LT(x.z(), 0.0);
  // The nominal INS mount maps device Y (forward) to vehicle +x and device X (right) to -y.
  EXPECT_TRUE((vehicle_from_ins_nominal() * Eigen::Vector3d::UnitY()).isApprox(Eigen::Vector3d::UnitX()));
  EXPECT_TRUE((vehicle_from_ins_nominal() * Eigen::Vector3d::UnitX()).isApprox(-Eigen::Vector3d::UnitY()));
}

}  // namespace
}  // namespace pitseg::core
