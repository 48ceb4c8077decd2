// Definition texts (ROS2 dialect, Humble) of the standard types a navigation bag uses, so that a
// rosbag2 or MCAP file of standard types needs no .msg files: std_msgs/msg/Header,
// builtin_interfaces/msg/Time, geometry_msgs/msg/Quaternion and Vector3, sensor_msgs/msg/Imu,
// MagneticField, NavSatFix and NavSatStatus. (The ROS1 texts are in ros_standard_types.h.)
#pragma once

#include <string>
#include <string_view>
#include <vector>

#include "nav/io/codecs/message_definition.h"
#include "nav/io/codecs/ros_standard_types.h"

namespace nav {

// The types above, names "pkg/Type".
const std::vector<RosTypeText>& Ros2StandardTypeTexts();

// Adds every type above to a ROS2 registry, keeping types it already holds.
void AddRos2StandardTypes(MessageRegistry& registry);

// "pkg/Type" or "pkg/msg/Type" -> "pkg/msg/Type" (how ROS2 names types in bags and schemas).
std::string Ros2TypeName(std::string_view type);

// The ROS2 concatenated definition of `type` from `registry` (as rosbag2 stores in
// message_definitions and MCAP in a "ros2msg" schema): the type's text, then for each dependency
// a line of 80 '=', a line "MSG: pkg/msg/Type" and its text.
std::string Ros2FullDefinition(const MessageRegistry& registry, std::string_view type);

}  // namespace nav
