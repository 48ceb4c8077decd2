// Writing a (simulated) Drive in any format the readers accept, through the real writers:
//   bag   NAME.bag        ROS1 bag v2.0, /imu lab4_driver/Vectornav + /gps lab4_driver/gps_msg
//   csv   NAME.imu.csv, NAME.gps.csv   bagpy-style CSV of the same messages (GPS with "Message")
//   db3   NAME/           rosbag2 SQLite3 folder (metadata.yaml + NAME_0.db3), ROS2 lab4 types
//   mcap  NAME.mcap       MCAP, CDR-encoded ROS2 lab4 types, zstd chunks
// The layout (frames back to the VN-100's FRD, magnetometer unit, $VNYMR / $GPGGA strings) is
// nav/io/assembly/drive_tables.h's.
#pragma once

#include <string>
#include <vector>

#include "nav/core/drive.h"

namespace nav::sim {

struct DriveFileOptions {
  std::string format = "bag";      // bag | csv | db3 | mcap
  std::string mag_unit = "gauss";  // gauss | tesla
  std::string directory = ".";
  std::string name = "drive";
  std::string bag_compression = "bz2";  // bag only: none | bz2 | lz4
  // Real-log quirks of the stored form (nav/sim/quirks.h): mag-tesla, split-files (NAME.imu.* and
  // NAME.gps.*), csv-headerless-spill, csv-crlf and every quirk ApplyTableQuirks knows.
  std::vector<std::string> quirks;
};

// Throws nav::Error for an unknown format, unit, compression or quirk.
void CheckDriveFileOptions(const DriveFileOptions& options);

// Writes the drive; returns the paths written (a folder for db3). Throws nav::Error.
std::vector<std::string> WriteDriveFiles(const Drive& drive, const DriveFileOptions& options);

}  // namespace nav::sim
