#include "nav/core/frames.h"

#include <gtest/gtest.h>

#include "nav/core/error.h"
#include "nav/core/units.h"

namespace nav {
namespace {

TEST(Frames, Vn100AtRestReadsMinusGInZAndVehicleFrameReadsPlusG) {
  // GIVEN a VN-100 (x forward, y right, z down) at rest: specific force points up, z reads -g.
  const Eigen::Vector3d accel_frd(0.0, 0.0, -9.8);
  // THEN in the vehicle frame (z up) it reads +g.
  const Eigen::Vector3d accel_flu = SensorToVehicle(SensorMounting::kForwardFrd, accel_frd);
  EXPECT_DOUBLE_EQ(accel_flu.z(), 9.8);
}

TEST(Frames, RightTurnInSensorFrameIsNegativeYawRateInVehicleFrame) {
  // A right turn seen from above: FRD gyro z (down) is positive, FLU gyro z (up) negative.
  const Eigen::Vector3d gyro_frd(0.0, 0.0, 0.3);
  EXPECT_DOUBLE_EQ(SensorToVehicle(SensorMounting::kForwardFrd, gyro_frd).z(), -0.3);
}

TEST(Frames, BackwardMountingFlipsForwardAndLateral) {
  const Eigen::Vector3d accel_frd(1.0, 2.0, -9.8);
  const Eigen::Vector3d v = SensorToVehicle(SensorMounting::kBackwardFrd, accel_frd);
  EXPECT_DOUBLE_EQ(v.x(), -1.0);
  EXPECT_DOUBLE_EQ(v.y(), 2.0);  // sensor y (right of a backward sensor) is vehicle left
  EXPECT_DOUBLE_EQ(v.z(), 9.8);
}

TEST(Frames, CompassHeadingToEnuYaw) {
  EXPECT_NEAR(CompassHeadingToYawEnu(0.0), kPi / 2, 1e-12);   // north
  EXPECT_NEAR(CompassHeadingToYawEnu(kPi / 2), 0.0, 1e-12);   // east
  EXPECT_NEAR(CompassHeadingToYawEnu(-kPi / 2), kPi, 1e-12);  // west
  EXPECT_NEAR(YawEnuToCompassHeading(CompassHeadingToYawEnu(0.7)), 0.7, 1e-12);
}

TEST(Frames, MagneticYawMatchesCompassFormulaInSensorFrame) {
  // Vehicle facing compass heading 30 deg; horizontal field points to magnetic north.
  const double heading = 30.0 * kDegToRad;
  const double yaw = CompassHeadingToYawEnu(heading);
  // Field in the vehicle frame (x forward, y left): north is at angle (pi/2 - yaw) to the left.
  const Eigen::Vector3d field_flu(std::sin(yaw), std::cos(yaw), 0.0);
  EXPECT_NEAR(MagneticYawEnu(field_flu.x(), field_flu.y()), yaw, 1e-12);
  const Eigen::Vector3d field_frd =
      SensorToVehicleRotation(SensorMounting::kForwardFrd).transpose() * field_flu;
  EXPECT_NEAR(std::atan2(-field_frd.y(), field_frd.x()), heading, 1e-12);
}

TEST(Frames, WrapAngleIsInHalfOpenInterval) {
  EXPECT_NEAR(WrapAngle(3 * kPi), kPi, 1e-12);
  EXPECT_NEAR(WrapAngle(-kPi), kPi, 1e-12);
  EXPECT_NEAR(WrapAngle(0.5), 0.5, 1e-15);
}

TEST(Frames, UnknownMountingNameIsAClearError) {
  EXPECT_THROW(ParseSensorMounting("sideways"), Error);
  EXPECT_EQ(ParseSensorMounting("backward"), SensorMounting::kBackwardFrd);
}

}  // namespace
}  // namespace nav
