// The format-neutral form every reader produces: one MessageTable per topic (or CSV file, or
// sentence stream), its messages flattened to named columns. The DriveAssembler
// (nav/io/assembly/drive_assembler.h) turns tables into a Drive; readers know nothing of IMU or
// GPS.
//
// Column naming: the field path joined with '.', as bagpy and `rostopic echo -p` name CSV columns,
// so a decoded bag and its CSV export yield the same names:
//   imu.angular_velocity.z, mag_field.magnetic_field.x, header.stamp.secs (ROS1 time: .secs and
//   .nsecs), header.stamp.sec / header.stamp.nanosec (ROS2 builtin_interfaces/Time), VNYMR.
// Fixed-size numeric arrays become one column per element: imu.orientation_covariance[0] ... [8].
// Variable-length arrays are decoded (and validated) but only their length is kept, as a numeric
// column "<name>.size"; navigation messages have no variable arrays that matter.
// Integers are stored as double (exact up to 2^53).
#pragma once

#include <cstddef>
#include <string>
#include <string_view>
#include <vector>

#include "nav/core/drive.h"
#include "nav/core/error.h"
#include "nav/core/time.h"

namespace nav {

struct Column {
  enum class Kind { kNumber, kText };
  std::string name;
  Kind kind = Kind::kNumber;
  std::vector<double> numbers;     // kNumber: one value per message (NaN when missing)
  std::vector<std::string> texts;  // kText: one value per message

  std::size_t size() const { return kind == Kind::kNumber ? numbers.size() : texts.size(); }
};

struct MessageTable {
  std::string source_file;
  std::string topic;                   // topic name as stored ("/imu" or "imu"), or the CSV file
  std::string message_type;            // "lab4_driver/Vectornav", "sensor_msgs/msg/Imu", "" for CSV
  std::string message_definition;      // definition text when known (ROS1 connection, MCAP schema);
                                       // writers need it, readers fill it
  std::vector<TimeNs> record_time_ns;  // the container's time per message (bag record time,
                                       // CSV "Time" column); empty when the container has none
  std::vector<Column> columns;
  // Columns of the source that the reader was asked not to store (a column selection, e.g.
  // ReadLogs for the assembly), by the names they would have had; not in `columns`.
  std::vector<std::string> unread_columns;

  // Number of messages (rows).
  std::size_t size() const;
  const Column* Find(std::string_view name) const;
  Column* Find(std::string_view name);
  // Returns the column, creating it (filled with NaN / "" up to the current size) if absent.
  Column& GetOrAdd(std::string_view name, Column::Kind kind);
};

// Everything read from one or more files of one recording, before interpretation.
struct LogContents {
  std::vector<std::string> files;
  std::string format;  // "ros1-bag", "bagpy-csv", "csv", "nmea-text", "rosbag2-sqlite3", "mcap"
  std::vector<MessageTable> tables;
  std::vector<Warning> warnings;  // container-level remarks (e.g. "index missing: scanned chunks")
  SkipCounts skipped;             // container-level skips (e.g. "corrupt chunk")
};

}  // namespace nav
