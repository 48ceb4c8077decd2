// Shared by the rosbag2 and MCAP readers: decodes the serialised messages of one topic into its
// MessageTable with a compiled MessageCodec, skipping (and counting) the malformed ones.
#pragma once

#include <string>
#include <string_view>
#include <vector>

#include "nav/core/time.h"
#include "nav/io/cdr.h"
#include "nav/io/message_table.h"

namespace nav {

struct RawMessage {
  TimeNs time_ns = 0;     // the container's record time (rosbag2 timestamp, MCAP log_time)
  std::string_view data;  // the serialised message (CDR with its encapsulation, or ROS1)
};

// Sorts `messages` by time (stable: equal times keep file order), prepares `table` with the
// codec's columns and appends one row per decodable message. A message that does not decode is
// skipped, counted in `contents.skipped` under "<format>: undecodable message", and the first
// such failure per topic is reported as a warning (code "undecodable-message") naming the topic,
// the message's time and what was wrong.
void DecodeTopicMessages(const MessageCodec& codec, std::vector<RawMessage>& messages,
                         const std::string& format, MessageTable& table, LogContents& contents);

// For writers: a registry of `dialect` holding nav's standard types of that dialect and the
// table's own message_definition (a concatenated definition: main type, then `MSG:` sections),
// from which a codec for table.message_type compiles. Throws nav::Error naming the topic.
MessageRegistry RegistryForTable(const MessageTable& table, RosDialect dialect);

}  // namespace nav
