// Writing ROS1 bag v2.0 files from MessageTables (docs/formats/ros1.md), so that tests,
// benchmarks and the simulator produce files that go through the real reading path.
//
//   std::string bag = WriteRos1Bag({imu_table, gps_table}, {Ros1Compression::kLz4});
//
// Each table becomes one connection: its topic, message_type and message_definition (when the
// definition is empty, nav's own text of a known type is used: nav/io/codecs/ros_standard_types.h).
// Rows are serialised from the columns named as the reader names them
// (nav/io/codecs/ros1_serialization.h) and written in record-time order (table.record_time_ns,
// required) across all tables, in chunks of about `chunk_size` uncompressed bytes, each followed by
// its index records; the connection and chunk info records (the index) end the file, as rosbag
// writes them.
#pragma once

#include <cstddef>
#include <string>
#include <vector>

#include "nav/io/message_table.h"

namespace nav {

enum class Ros1Compression { kNone, kBz2, kLz4 };

struct Ros1BagWriteOptions {
  Ros1Compression compression = Ros1Compression::kNone;
  std::size_t chunk_size = 768 * 1024;  // uncompressed bytes per chunk (rosbag's default)
};

// The bag's bytes. Throws nav::Error when a table has no type, no record times, or a definition
// that cannot be parsed or completed.
std::string WriteRos1Bag(const std::vector<MessageTable>& tables,
                         const Ros1BagWriteOptions& options = {});

// Writes the bag to `path`; throws nav::Error naming the file when it cannot be written.
void WriteRos1BagFile(const std::string& path, const std::vector<MessageTable>& tables,
                      const Ros1BagWriteOptions& options = {});

}  // namespace nav
