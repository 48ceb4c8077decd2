// Frame and sign conventions of nav, written once (docs/conventions.md says the same at length).
//
//  - Navigation frame: ENU (x east, y north, z up), origin at a chosen GPS fix.
//  - Vehicle frame: x forward, y left, z up (ROS REP 103). Yaw is the angle of the vehicle's
//    x axis from east, counter-clockwise positive: yaw_enu_rad = 0 faces east, pi/2 faces north.
//    Gyro z > 0 is a left turn, lateral (y) specific force > 0 points left.
//  - VN-100 body frame: x forward, y right, z down (FRD). At rest its accelerometer z reads about
//    -9.8 m/s^2, and the yaw of $VNYMR is a compass heading (0 = north, clockwise positive).
//
// Every sample in a Drive is in the vehicle frame: readers convert the sensor's FRD vectors with
// SensorToVehicle() exactly once. Headings convert with CompassHeadingToYawEnu() and back.
#pragma once

#include <cmath>
#include <string>

#include <Eigen/Core>

namespace nav {

// How the IMU is mounted relative to the vehicle frame. The VN-100 is normally mounted with its
// x axis forward (kForwardFrd); some cars have it backward (x pointing to the rear, kBackwardFrd),
// which rotates it 180 degrees about z. kVehicleFlu means the data is already in the vehicle frame.
enum class SensorMounting { kForwardFrd, kBackwardFrd, kVehicleFlu };

// Parses "forward" | "backward" | "vehicle" (also "frd", "flu"); throws nav::Error otherwise.
SensorMounting ParseSensorMounting(const std::string& name);
std::string SensorMountingName(SensorMounting mounting);

// Rotation R such that v_vehicle = R * v_sensor.
Eigen::Matrix3d SensorToVehicleRotation(SensorMounting mounting);

inline Eigen::Vector3d SensorToVehicle(SensorMounting mounting, const Eigen::Vector3d& v_sensor) {
  return SensorToVehicleRotation(mounting) * v_sensor;
}

// Compass heading (0 = north, clockwise positive) <-> ENU yaw (0 = east, counter-clockwise).
// yaw_enu = pi/2 - heading, wrapped to (-pi, pi].
double CompassHeadingToYawEnu(double heading_rad);
double YawEnuToCompassHeading(double yaw_enu_rad);

// Wraps an angle to (-pi, pi].
double WrapAngle(double angle_rad);

// Yaw of the vehicle in ENU from the horizontal magnetic field measured in the vehicle frame,
// relative to magnetic north: yaw_enu = atan2(m_x, m_y). In the VN-100 frame (y right) the same
// angle is the compass formula heading = atan2(-m_y_frd, m_x_frd), with yaw_enu = pi/2 - heading.
inline double MagneticYawEnu(double mag_x_vehicle, double mag_y_vehicle) {
  return std::atan2(mag_x_vehicle, mag_y_vehicle);
}

}  // namespace nav
