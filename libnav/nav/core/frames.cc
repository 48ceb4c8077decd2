#include "nav/core/frames.h"

#include <cmath>

#include "nav/core/error.h"
#include "nav/core/units.h"

namespace nav {

SensorMounting ParseSensorMounting(const std::string& name) {
  if (name == "forward" || name == "frd") return SensorMounting::kForwardFrd;
  if (name == "backward") return SensorMounting::kBackwardFrd;
  if (name == "vehicle" || name == "flu") return SensorMounting::kVehicleFlu;
  throw Error("unknown sensor mounting '" + name + "': expected forward, backward or vehicle");
}

std::string SensorMountingName(SensorMounting mounting) {
  switch (mounting) {
    case SensorMounting::kForwardFrd:
      return "forward";
    case SensorMounting::kBackwardFrd:
      return "backward";
    case SensorMounting::kVehicleFlu:
      return "vehicle";
  }
  return "forward";
}

Eigen::Matrix3d SensorToVehicleRotation(SensorMounting mounting) {
  // FRD -> FLU is a rotation of pi about x: (x, y, z) -> (x, -y, -z).
  // Backward FRD first turns pi about z: (x, y, z) -> (-x, -y, z), then FRD -> FLU.
  switch (mounting) {
    case SensorMounting::kForwardFrd:
      return Eigen::Vector3d(1.0, -1.0, -1.0).asDiagonal();
    case SensorMounting::kBackwardFrd:
      return Eigen::Vector3d(-1.0, 1.0, -1.0).asDiagonal();
    case SensorMounting::kVehicleFlu:
      return Eigen::Matrix3d::Identity();
  }
  return Eigen::Matrix3d::Identity();
}

double WrapAngle(double angle_rad) {
  double wrapped = std::remainder(angle_rad, 2.0 * kPi);
  if (wrapped <= -kPi) wrapped += 2.0 * kPi;
  return wrapped;
}

double CompassHeadingToYawEnu(double heading_rad) { return WrapAngle(kPi / 2.0 - heading_rad); }

double YawEnuToCompassHeading(double yaw_enu_rad) { return WrapAngle(kPi / 2.0 - yaw_enu_rad); }

}  // namespace nav
