// Definition texts of the ROS message types nav reads and writes, in one place.
//
// ROS1 dialect: std_msgs/Header, geometry_msgs/Quaternion and Vector3, sensor_msgs/Imu,
// MagneticField, NavSatFix and NavSatStatus (the field lines of the ROS Noetic definitions, which
// fix their MD5 sums), and the custom types of the lab's driver as students' bags embed them:
// lab4_driver/Vectornav (Header + sensor_msgs/Imu + sensor_msgs/MagneticField + the raw $VNYMR
// string) and lab4_driver/gps_msg. Writers use them for tables that carry no definition.
#pragma once

#include <string_view>
#include <vector>

#include "nav/io/codecs/message_definition.h"

namespace nav {

struct RosTypeText {
  std::string_view name;  // "pkg/Type"
  std::string_view text;  // the .msg text of that type alone
};

// The standard ROS1 types above.
const std::vector<RosTypeText>& Ros1StandardTypeTexts();
// lab4_driver/Vectornav and lab4_driver/gps_msg (they use the standard types).
const std::vector<RosTypeText>& Ros1Lab4DriverTypeTexts();

// Adds every type above to a ROS1 registry, keeping types it already holds.
void AddRos1KnownTypes(MessageRegistry& registry);

// A ROS1 registry holding every type above.
MessageRegistry Ros1KnownTypes();

}  // namespace nav
