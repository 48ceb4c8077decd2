#include "nav/io/codecs/ros2_standard_types.h"

namespace nav {

const std::vector<RosTypeText>& Ros2StandardTypeTexts() {
  static const std::vector<RosTypeText> kTexts = {
      {"builtin_interfaces/Time",
       "int32 sec\n"
       "uint32 nanosec\n"},
      {"std_msgs/Header",
       "builtin_interfaces/Time stamp\n"
       "string frame_id\n"},
      {"geometry_msgs/Quaternion",
       "float64 x 0\n"
       "float64 y 0\n"
       "float64 z 0\n"
       "float64 w 1\n"},
      {"geometry_msgs/Vector3",
       "float64 x\n"
       "float64 y\n"
       "float64 z\n"},
      {"sensor_msgs/Imu",
       "std_msgs/Header header\n"
       "geometry_msgs/Quaternion orientation\n"
       "float64[9] orientation_covariance\n"
       "geometry_msgs/Vector3 angular_velocity\n"
       "float64[9] angular_velocity_covariance\n"
       "geometry_msgs/Vector3 linear_acceleration\n"
       "float64[9] linear_acceleration_covariance\n"},
      {"sensor_msgs/MagneticField",
       "std_msgs/Header header\n"
       "geometry_msgs/Vector3 magnetic_field\n"
       "float64[9] magnetic_field_covariance\n"},
      {"sensor_msgs/NavSatStatus",
       "int8 STATUS_NO_FIX =  -1\n"
       "int8 STATUS_FIX =      0\n"
       "int8 STATUS_SBAS_FIX = 1\n"
       "int8 STATUS_GBAS_FIX = 2\n"
       "int8 status\n"
       "uint16 SERVICE_GPS =     1\n"
       "uint16 SERVICE_GLONASS = 2\n"
       "uint16 SERVICE_COMPASS = 4\n"
       "uint16 SERVICE_GALILEO = 8\n"
       "uint16 service\n"},
      {"sensor_msgs/NavSatFix",
       "std_msgs/Header header\n"
       "sensor_msgs/NavSatStatus status\n"
       "float64 latitude\n"
       "float64 longitude\n"
       "float64 altitude\n"
       "float64[9] position_covariance\n"
       "uint8 COVARIANCE_TYPE_UNKNOWN = 0\n"
       "uint8 COVARIANCE_TYPE_APPROXIMATED = 1\n"
       "uint8 COVARIANCE_TYPE_DIAGONAL_KNOWN = 2\n"
       "uint8 COVARIANCE_TYPE_KNOWN = 3\n"
       "uint8 position_covariance_type\n"},
  };
  return kTexts;
}

void AddRos2StandardTypes(MessageRegistry& registry) {
  for (const RosTypeText& type : Ros2StandardTypeTexts()) {
    if (registry.Find(type.name) == nullptr) {
      registry.AddDefinition(type.name, type.text, "nav's definition of " + std::string(type.name));
    }
  }
}

std::string Ros2TypeName(std::string_view type) {
  const std::string name = NormaliseRosTypeName(type);
  const std::size_t slash = name.find('/');
  if (slash == std::string::npos) return name;
  return name.substr(0, slash) + "/msg/" + name.substr(slash + 1);
}

std::string Ros2FullDefinition(const MessageRegistry& registry, std::string_view type) {
  const MessageSpec& spec = registry.Get(type);
  std::string text = spec.text;
  for (const std::string& dependency : registry.Dependencies(spec.full_name)) {
    if (!text.empty() && text.back() != '\n') text += '\n';
    text += std::string(80, '=') + "\nMSG: " + Ros2TypeName(dependency) + "\n";
    text += registry.Get(dependency).text;
  }
  return text;
}

}  // namespace nav
