#include "common/geometry/geometry.h"

#include <gtest/gtest.h>

namespace law::geometry {
namespace {

TEST(Geometry, HeadingZeroLooksAlongMinusZ) {
  Vec3 f = ForwardVector(QuatFromHeading(0));
  EXPECT_NEAR(f.x(), 0, 1e-6);
  EXPECT_NEAR(f.z(), -1, 1e-6);
}

TEST(Geometry, PositiveHeadingTurnsLeft) {
  // Seen from above (+y), turning left from -z faces -x.
  Vec3 f = ForwardVector(QuatFromHeading(DegToRad(90)));
  EXPECT_NEAR(f.x(), -1, 1e-6);
  EXPECT_NEAR(f.z(), 0, 1e-6);
}

TEST(Geometry, HeadingRoundTripsThroughQuaternion) {
  for (float deg = -179; deg < 180; deg += 7.5f)
    EXPECT_NEAR(HeadingFromQuat(QuatFromHeading(DegToRad(deg))), DegToRad(deg), 1e-5) << deg;
}

TEST(Geometry, VlnCeStartRotationIsReadAsXyzw) {
  // val_seen episode 1: start_rotation [-0, 0.9659258, -0, -0.2588190] (x, y, z, w).
  Quat q = QuatFromXyzw({-0.0f, 0.9659258f, -0.0f, -0.2588190f});
  EXPECT_NEAR(q.norm(), 1.0f, 1e-6);
  float h = HeadingFromQuat(q);
  // q = (0, sin(a/2), 0, cos(a/2)) with a/2 = 104.999 deg -> a = 210 deg = -150 deg.
  EXPECT_NEAR(RadToDeg(h), -150.0f, 1e-3);
  auto back = QuatToXyzw(q);
  EXPECT_FLOAT_EQ(back[1], 0.9659258f);
  EXPECT_FLOAT_EQ(back[3], -0.2588190f);
}

TEST(Geometry, WrapAngle) {
  EXPECT_NEAR(WrapAngle(3 * kPi / 2), -kPi / 2, 1e-6);
  EXPECT_NEAR(WrapAngle(-3 * kPi / 2), kPi / 2, 1e-6);
  EXPECT_NEAR(WrapAngle(kPi), kPi, 1e-6);
  EXPECT_NEAR(WrapAngle(0.25f), 0.25f, 1e-7);
}

}  // namespace
}  // namespace law::geometry
