// Reading ROS1 bag v2.0 files (docs/formats/ros1.md).
//
//   FileBytes file("drive.bag");
//   LogContents contents = ReadRos1Bag(file.view());
//
// One MessageTable per topic (connections of the same topic and type merged), in record-time
// order, with record_time_ns, message_type and message_definition filled and every field decoded
// from the connection's embedded definition (nav/io/codecs/ros1_serialization.h names the columns).
// Chunks may be uncompressed, bz2 or lz4 (LZ4 frame format). The index (connection and chunk
// info records at the header's index_pos) is used to find the chunks; when it is missing (a
// recording cut off: index_pos 0 or past the end) or corrupt, the chunks are scanned in file
// order and a warning says so ("index missing: scanned N chunks"). Every good message is kept; a
// truncated or corrupt tail, a bad chunk or a message that does not match its definition is
// skipped and counted in LogContents::skipped by kind, with a warning giving the first reason.
// File-level problems (empty, not a bag, another bag version, a cut-off bag header) throw
// nav::Error naming the file and byte offset (FileErrorAtByte).
#pragma once

#include <string>
#include <string_view>
#include <vector>

#include "nav/io/file_bytes.h"
#include "nav/io/message_table.h"

namespace nav {

// True when `bytes` starts like a ROS1 bag (any version: "#ROSBAG V").
bool LooksLikeRos1Bag(std::string_view bytes);

struct Ros1BagReadOptions {
  // Folders of .msg files (<dir>/<pkg>/msg/<Type>.msg) for connections whose embedded definition
  // is absent or incomplete.
  std::vector<std::string> msg_paths;
};

LogContents ReadRos1Bag(const ByteView& bag, const Ros1BagReadOptions& options = {});

}  // namespace nav
