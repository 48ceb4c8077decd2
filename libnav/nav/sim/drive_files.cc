#include "nav/sim/drive_files.h"

#include <filesystem>

#include "nav/core/error.h"
#include "nav/io/csv_writer.h"
#include "nav/io/drive_tables.h"
#include "nav/io/mcap.h"
#include "nav/io/ros1_bag_writer.h"
#include "nav/io/rosbag2.h"

namespace nav::sim {
void CheckDriveFileOptions(const DriveFileOptions& options) {
  const std::string& f = options.format;
  if (f != "bag" && f != "csv" && f != "db3" && f != "mcap") {
    throw Error("unknown drive format '" + f + "': expected bag, csv, db3 or mcap");
  }
  if (options.mag_unit != "gauss" && options.mag_unit != "tesla") {
    throw Error("unknown magnetometer unit '" + options.mag_unit + "': expected gauss or tesla");
  }
  const std::string& c = options.bag_compression;
  if (c != "none" && c != "bz2" && c != "lz4") {
    throw Error("unknown bag compression '" + c + "': expected none, bz2 or lz4");
  }
  if (options.name.empty() || options.name.find('/') != std::string::npos) {
    throw Error("the output name must be a plain file name, got '" + options.name + "'");
  }
}

std::vector<std::string> WriteDriveFiles(const Drive& drive, const DriveFileOptions& options) {
  CheckDriveFileOptions(options);
  std::filesystem::create_directories(options.directory);
  const std::filesystem::path base = std::filesystem::path(options.directory) / options.name;
  DriveTablesOptions tables_options;
  tables_options.layout = DriveTableLayout::kLab4;
  tables_options.mag_unit = options.mag_unit;
  tables_options.source_file = options.name;
  tables_options.ros2 = options.format == "db3" || options.format == "mcap";
  tables_options.gps_sentence_column = options.format == "csv";
  // ROS2 formats get the ROS2 students' driver types with their definitions (drive_tables.h).
  const std::vector<MessageTable> tables = DriveToTables(drive, tables_options);
  if (options.format == "bag") {
    Ros1BagWriteOptions bag;
    bag.compression = options.bag_compression == "bz2"   ? Ros1Compression::kBz2
                      : options.bag_compression == "lz4" ? Ros1Compression::kLz4
                                                         : Ros1Compression::kNone;
    const std::string path = base.string() + ".bag";
    WriteRos1BagFile(path, tables, bag);
    return {path};
  }
  if (options.format == "csv") {
    std::vector<std::string> paths;
    for (const MessageTable& table : tables) {
      const std::string stream = table.topic == "/gps" ? "gps" : "imu";
      paths.push_back(base.string() + "." + stream + ".csv");
      WriteCsvFile(paths.back(), table);
    }
    return paths;
  }
  if (options.format == "db3") {
    if (std::filesystem::exists(base / "metadata.yaml")) std::filesystem::remove_all(base);
    Rosbag2WriteOptions rosbag2;
    rosbag2.write_message_definitions = true;  // readable without .msg files
    WriteRosbag2(base.string(), tables, rosbag2);
    return {base.string()};
  }
  const std::string path = base.string() + ".mcap";
  WriteMcap(path, tables);
  return {path};
}

}  // namespace nav::sim
