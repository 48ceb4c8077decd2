#include "nav/io/codecs/ros_standard_types.h"

namespace nav {

const std::vector<RosTypeText>& Ros1StandardTypeTexts() {
  static const std::vector<RosTypeText> kTexts = {
      {"std_msgs/Header",
       "# Timestamped data in a frame.\n"
       "uint32 seq\n"
       "time stamp\n"
       "string frame_id\n"},
      {"geometry_msgs/Quaternion",
       "# An orientation as a unit quaternion.\n"
       "float64 x\n"
       "float64 y\n"
       "float64 z\n"
       "float64 w\n"},
      {"geometry_msgs/Vector3",
       "# A direction in free space.\n"
       "float64 x\n"
       "float64 y\n"
       "float64 z\n"},
      {"sensor_msgs/Imu",
       "# IMU: orientation, angular velocity [rad/s], linear acceleration [m/s^2].\n"
       "Header header\n"
       "geometry_msgs/Quaternion orientation\n"
       "float64[9] orientation_covariance # row major about x, y, z\n"
       "geometry_msgs/Vector3 angular_velocity\n"
       "float64[9] angular_velocity_covariance # row major about x, y, z\n"
       "geometry_msgs/Vector3 linear_acceleration\n"
       "float64[9] linear_acceleration_covariance # row major x, y, z\n"},
      {"sensor_msgs/MagneticField",
       "# Magnetic field vector [T].\n"
       "Header header\n"
       "geometry_msgs/Vector3 magnetic_field\n"
       "float64[9] magnetic_field_covariance # row major about x, y, z\n"},
      {"sensor_msgs/NavSatStatus",
       "# Status of a GNSS fix.\n"
       "int8 STATUS_NO_FIX = -1\n"
       "int8 STATUS_FIX = 0\n"
       "int8 STATUS_SBAS_FIX = 1\n"
       "int8 STATUS_GBAS_FIX = 2\n"
       "int8 status\n"
       "uint16 SERVICE_GPS = 1\n"
       "uint16 SERVICE_GLONASS = 2\n"
       "uint16 SERVICE_COMPASS = 4\n"
       "uint16 SERVICE_GALILEO = 8\n"
       "uint16 service\n"},
      {"sensor_msgs/NavSatFix",
       "# A GNSS fix: latitude, longitude [deg], altitude above the WGS 84 ellipsoid [m].\n"
       "Header header\n"
       "NavSatStatus status\n"
       "float64 latitude\n"
       "float64 longitude\n"
       "float64 altitude\n"
       "float64[9] position_covariance # [m^2], ENU, row major\n"
       "uint8 COVARIANCE_TYPE_UNKNOWN = 0\n"
       "uint8 COVARIANCE_TYPE_APPROXIMATED = 1\n"
       "uint8 COVARIANCE_TYPE_DIAGONAL_KNOWN = 2\n"
       "uint8 COVARIANCE_TYPE_KNOWN = 3\n"
       "uint8 position_covariance_type\n"},
  };
  return kTexts;
}

const std::vector<RosTypeText>& Ros1Lab4DriverTypeTexts() {
  static const std::vector<RosTypeText> kTexts = {
      {"lab4_driver/Vectornav",
       "Header header\n"
       "sensor_msgs/Imu imu\n"
       "sensor_msgs/MagneticField mag_field\n"
       "string VNYMR\n"},
      {"lab4_driver/gps_msg",
       "Header Header\n"
       "float64 Latitude\n"
       "float64 Longitude\n"
       "float64 HDOP\n"
       "float64 Altitude\n"
       "float64 UTM_easting\n"
       "float64 UTM_northing\n"
       "float64 UTC\n"
       "int32 Zone\n"
       "string Letter\n"},
  };
  return kTexts;
}

void AddRos1KnownTypes(MessageRegistry& registry) {
  for (const auto* texts : {&Ros1StandardTypeTexts(), &Ros1Lab4DriverTypeTexts()}) {
    for (const RosTypeText& type : *texts) {
      if (registry.Find(type.name) == nullptr) {
        registry.AddDefinition(type.name, type.text,
                               "nav's definition of " + std::string(type.name));
      }
    }
  }
}

MessageRegistry Ros1KnownTypes() {
  MessageRegistry registry(RosDialect::kRos1);
  AddRos1KnownTypes(registry);
  return registry;
}

}  // namespace nav
