#include "nav/sim/drive_files.h"

#include <filesystem>

#include "nav/core/error.h"
#include "nav/io/assembly/drive_tables.h"
#include "nav/io/ros1/ros1_bag_writer.h"
#include "nav/io/ros2/mcap.h"
#include "nav/io/ros2/rosbag2.h"
#include "nav/io/text/csv_writer.h"
#include "nav/sim/quirks.h"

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
  CheckQuirks(options.quirks, options.format);
}

namespace {

// Writes tables (all of one recording, or one stream with split-files) as base + extension.
std::vector<std::string> WriteTables(const std::vector<MessageTable>& tables,
                                     const std::string& base, const DriveFileOptions& options) {
  if (options.format == "bag") {
    Ros1BagWriteOptions bag;
    bag.compression = options.bag_compression == "bz2"   ? Ros1Compression::kBz2
                      : options.bag_compression == "lz4" ? Ros1Compression::kLz4
                                                         : Ros1Compression::kNone;
    const std::string path = base + ".bag";
    WriteRos1BagFile(path, tables, bag);
    return {path};
  }
  if (options.format == "csv") {
    CsvWriteOptions csv;
    if (HasQuirk(options.quirks, "csv-headerless-spill")) {
      csv.style = CsvStyle::kHeaderless;
      csv.quote_text = false;
    }
    if (HasQuirk(options.quirks, "csv-crlf")) csv.line_ending = "\r\n";
    std::vector<std::string> paths;
    for (const MessageTable& table : tables) {
      const std::string stream = table.topic.find("gps") != std::string::npos ? "gps" : "imu";
      paths.push_back(base + "." + stream + ".csv");
      WriteCsvFile(paths.back(), table, csv);
    }
    return paths;
  }
  if (options.format == "db3") {
    if (std::filesystem::exists(std::filesystem::path(base) / "metadata.yaml")) {
      std::filesystem::remove_all(base);
    }
    Rosbag2WriteOptions rosbag2;
    rosbag2.write_message_definitions = true;  // readable without .msg files
    WriteRosbag2(base, tables, rosbag2);
    return {base};
  }
  const std::string path = base + ".mcap";
  WriteMcap(path, tables);
  return {path};
}

}  // namespace

std::vector<std::string> WriteDriveFiles(const Drive& drive, const DriveFileOptions& options) {
  CheckDriveFileOptions(options);
  std::filesystem::create_directories(options.directory);
  const std::filesystem::path base = std::filesystem::path(options.directory) / options.name;
  DriveTablesOptions tables_options;
  tables_options.layout = DriveTableLayout::kLab4;
  tables_options.mag_unit = HasQuirk(options.quirks, "mag-tesla") ? "tesla" : options.mag_unit;
  tables_options.source_file = options.name;
  tables_options.ros2 = options.format == "db3" || options.format == "mcap";
  tables_options.gps_sentence_column = options.format == "csv";
  // ROS2 formats get the ROS2 students' driver types with their definitions (drive_tables.h).
  std::vector<MessageTable> tables = DriveToTables(drive, tables_options);
  ApplyTableQuirks(options.quirks, tables);
  if (!HasQuirk(options.quirks, "split-files") || options.format == "csv") {
    return WriteTables(tables, base.string(), options);
  }
  // One file per stream: NAME.imu.bag + NAME.gps.bag (folders NAME_imu/, NAME_gps/ for db3).
  std::vector<std::string> paths;
  for (const MessageTable& table : tables) {
    const std::string stream = table.topic.find("gps") != std::string::npos ? "gps" : "imu";
    const std::string name = options.format == "db3" ? "_" + stream : "." + stream;
    for (const std::string& path : WriteTables({table}, base.string() + name, options)) {
      paths.push_back(path);
    }
  }
  return paths;
}

}  // namespace nav::sim
