// Drive -> MessageTables: the inverse of the assembler's layout, so the simulator, tests and
// benchmarks can write a Drive through every writer (ROS1 bag, CSV, rosbag2, MCAP) and read it
// back through the real loading path.
//
// Layouts (docs/loading.md, "Writing a Drive"):
//   kLab4      /imu lab4_driver/Vectornav (header, sensor_msgs/Imu imu, sensor_msgs/MagneticField
//              mag_field, string VNYMR) and /gps lab4_driver/gps_msg, as the lab's drivers record
//   kStandard  /imu sensor_msgs/Imu, /imu/mag sensor_msgs/MagneticField, /fix sensor_msgs/NavSatFix
// Vectors go back to the sensor frame with the inverse of the mounting rotation; the orientation
// quaternion is built from the onboard attitude as the VN-100's NED Euler angles (q = qz(heading)
// qy(pitch) qx(roll)); $VNYMR / $GPGGA sentences are the Drive's raw sentences when it kept them,
// else formatted from the samples (nav/io/text/nmea.h). Record time = sample time +
// record_delay_ns.
#pragma once

#include <string>
#include <vector>

#include "nav/core/drive.h"
#include "nav/io/message_table.h"

namespace nav {

enum class DriveTableLayout { kLab4, kStandard };

struct DriveTablesOptions {
  DriveTableLayout layout = DriveTableLayout::kLab4;
  // Unit of the magnetometer fields: "gauss" (as the lab's drivers wrote it) or "tesla" (as
  // sensor_msgs/MagneticField specifies).
  std::string mag_unit = "gauss";
  // kLab4: add a raw "$GPGGA" text column "Message" to /gps (as ampomah-i's driver did); the
  // table's definition then has the extra `string Message` field.
  bool gps_sentence_column = false;
  // ROS2: stamps header.stamp.sec / .nanosec (no seq), "pkg/msg/Type" names, ROS2 definition
  // texts; kLab4 then uses the ROS2 students' driver types (ramirez-adr): imu_msg/msg/IMUmsg
  // (raw sentence in raw_imu_string) and gps_driver_msgs/msg/GpsMsg (lower-case fields).
  bool ros2 = false;
  // Record time of each message after its sample time [ns] (transport latency).
  TimeNs record_delay_ns = 0;
  std::string imu_topic = "/imu";
  std::string mag_topic = "/imu/mag";  // kStandard only
  std::string gps_topic = "/gps";      // kStandard default would be /fix: set it if wanted
  std::string source_file = "drive";
};

// The tables of `drive` in the chosen layout (an empty stream gives no table). Throws nav::Error
// for an unknown mag_unit.
std::vector<MessageTable> DriveToTables(const Drive& drive, const DriveTablesOptions& options = {});

}  // namespace nav
