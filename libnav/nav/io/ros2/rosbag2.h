// rosbag2 recordings (ROS2 `ros2 bag record`): a folder holding metadata.yaml and one or more
// storage files (split bags), SQLite3 `.db3` (Humble's default) or `.mcap` (Iron on).
//
// SQLite3 storage: tables `topics` (id, name, type, serialization_format, offered_qos_profiles)
// and `messages` (id, topic_id, timestamp [ns], data [CDR]); from Iron on also
// `message_definitions` (topic_type, encoding, encoded_message_definition, type_description_hash).
// Files are opened read-only and immutable (a read-only folder works). Definitions come from the
// bag's message_definitions table when present, else nav's built-in ROS2 standard types
// (ros2_standard_types.h), else .msg files under the given folders (--msg-path DIR,
// <dir>/<pkg>/msg/<Type>.msg). Record time = messages.timestamp. zstd compression (FILE and
// MESSAGE modes) is read.
#pragma once

#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

#include "nav/core/time.h"
#include "nav/io/file_bytes.h"
#include "nav/io/message_table.h"

namespace nav {

// What rosbag2 writes into metadata.yaml (versions 4 to 8), the parts nav reads.
struct Rosbag2Metadata {
  struct Topic {
    std::string name;
    std::string type;
    std::string serialization_format;
    std::uint64_t message_count = 0;
  };
  int version = 0;
  std::string storage_identifier;  // "sqlite3" or "mcap"
  std::vector<std::string> relative_file_paths;
  std::int64_t duration_ns = 0;
  TimeNs starting_time_ns = 0;
  std::uint64_t message_count = 0;
  std::vector<Topic> topics;
  std::string compression_format;  // "" or "zstd"
  std::string compression_mode;    // "" , "FILE" or "MESSAGE"
};

// Parses metadata.yaml text; throws nav::Error naming `name` and the line on what it cannot read
// (no rosbag2_bagfile_information map, a version outside 1..8 is accepted with what it holds).
Rosbag2Metadata ParseRosbag2Metadata(std::string_view text, const std::string& name);

// Reads a rosbag2 recording: `path` is its folder, its metadata.yaml, or one .db3 file. One table
// per topic name (split files merged, rows ordered by timestamp), message_type "pkg/msg/Type",
// message_definition the ROS2 concatenated text. A folder without metadata.yaml is read from its
// .db3 / .mcap files with a warning; a folder with neither, an unreadable database, or a type
// without a definition (the error names the type and --msg-path) throws nav::Error naming the
// file. Rows sqlite cannot read in a corrupt file are skipped and counted; metadata message
// counts that disagree with what was read are warned about.
LogContents ReadRosbag2(const std::string& path_or_folder,
                        const std::vector<std::string>& msg_paths);

// Reads one rosbag2 SQLite3 database held in memory (a .db3 inside a zip archive, or bytes the
// caller mapped), like a lone .db3 file: no metadata.yaml, same definitions, errors and recovery.
LogContents ReadRosbag2Db3(const ByteView& file, const std::vector<std::string>& msg_paths);

struct Rosbag2WriteOptions {
  // Start a new .db3 file after this many messages (0: one file). rosbag2 splits by size or time;
  // a message count makes the split deterministic.
  std::uint64_t max_messages_per_file = 0;
  // Also write the Iron+ message_definitions table (Humble's schema has none).
  bool write_message_definitions = false;
  std::string ros_distro = "humble";
};

// Writes `tables` as a rosbag2 SQLite3 recording in `folder` (created; must not already hold a
// metadata.yaml): metadata.yaml version 5 and <folder name>_0.db3, _1.db3, ... with Humble's
// schema (schema, metadata, topics, messages). Each table needs message_type, record_time_ns and
// a message_definition (or a built-in standard type); rows are encoded in CDR (little-endian)
// from the definition. Messages are stored in time order across topics. Throws nav::Error.
void WriteRosbag2(const std::string& folder, const std::vector<MessageTable>& tables,
                  const Rosbag2WriteOptions& options = {});

}  // namespace nav
