// Opening logs: the one entry point every command uses.
//
//   LogContents contents = ReadLogs({"drive.bag"}, options);   // format-specific reading
//   Drive drive = AssembleDrive(contents, options);            // format-neutral interpretation
//   Drive drive = LoadDrive({"imu.csv", "gps.csv"}, options);  // both steps
//
// The format of each path is sniffed from its bytes (not its name): ROS1 bag v2.0, rosbag2
// (a folder with metadata.yaml, or a .db3 / .mcap file), MCAP, zip archives (each member read),
// CSV (bagpy / rostopic exports, headerless, plain) and NMEA text logs. Several paths of one
// recording (e.g. separate IMU and GPS files) are merged by time into one Drive.
#pragma once

#include <string>
#include <vector>

#include "nav/core/drive.h"
#include "nav/core/frames.h"
#include "nav/io/message_table.h"

namespace nav {

struct LoadOptions {
  // How the IMU is mounted (frames.h); the reader converts every vector with it.
  SensorMounting mounting = SensorMounting::kForwardFrd;
  // Folders searched for ROS .msg files as in a ROS workspace: <dir>/<pkg>/msg/<Type>.msg.
  std::vector<std::string> msg_paths;
  // Optional column-mapping file for CSVs whose columns are not recognised
  // (docs/formats/csv-nmea.md).
  std::string column_map_file;
  // Topic names to use when a log holds several candidates ("" = choose automatically).
  std::string imu_topic;
  std::string gps_topic;
  // Clock per stream: "auto" (by plausibility, monotonicity and rate), "header", "record".
  std::string imu_clock = "auto";
  std::string gps_clock = "auto";
  // An interval longer than this splits the log into recording segments [s].
  double segment_gap_s = 60.0;
  // An interval longer than this many nominal periods is reported as a gap.
  double gap_factor = 5.0;
  // IMU rates below this are reported loudly: gyro integration needs tens of Hz [Hz].
  double min_imu_rate_hz = 10.0;
  // Magnetometer unit of the decoded fields: "auto" (from a $VNYMR cross-check or the field
  // magnitude), "tesla", "gauss", "microtesla".
  std::string mag_unit = "auto";
  // Gyro unit of the decoded fields: "auto" (cross-check / onboard yaw rate / magnitude), "rad/s",
  // "deg/s", "rad/s-twice" (a driver that converted rad/s to rad/s again: pi/180 too small).
  std::string gyro_unit = "auto";
  // Recording segment to keep (1 = the first, as drive.metadata.segments lists them); 0 keeps the
  // whole log. The estimators treat a Drive as one recording, so a log of several should be
  // analysed one segment at a time (warning recording-segments says so).
  int segment = 0;
  // Threads reading a CSV of over 2 MiB (CsvReadOptions::threads): 2 parses its halves at once,
  // with the same result as 1.
  int csv_threads = 2;
};

// Which columns the readers store: every column, or those AssembleDrive reads (CSV: the columns
// of the alias table, header stamps and raw sentences; every column of a table without a named
// clock, whose clock is found by content). Columns not stored are still read past and checked
// (the rows kept and the warnings are the same) and named in MessageTable::unread_columns.
enum class ColumnsRead { kAll, kForAssembly };

// Reads every path into format-neutral tables. File-level problems throw nav::Error.
LogContents ReadLogs(const std::vector<std::string>& paths, const LoadOptions& options,
                     ColumnsRead columns = ColumnsRead::kAll);

// Appends the files, tables, warnings and skips of `part` to `all` (ReadLogs of several paths).
void AppendLogContents(LogContents&& part, LogContents& all);

// Interprets tables as a Drive: finds the IMU and GPS streams, chooses clocks, detects units,
// converts frames, parses raw sentences, cross-checks them, splits segments, and records every
// decision and skip in drive.metadata.
Drive AssembleDrive(const LogContents& contents, const LoadOptions& options);

// The stream kinds AssembleDrive finds tables of (by their columns or sentences, before reading
// their rows): IMU, a magnetometer on its own topic, GPS.
struct StreamKinds {
  bool imu = false, mag = false, gps = false;
};
StreamKinds FindStreamKinds(const LogContents& contents);

// ReadLogs(paths, options, ColumnsRead::kForAssembly), then AssembleDrive.
Drive LoadDrive(const std::vector<std::string>& paths, const LoadOptions& options);

}  // namespace nav
