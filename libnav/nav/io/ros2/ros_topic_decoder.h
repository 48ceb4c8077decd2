// Shared by the rosbag2 and MCAP readers: decodes the serialised messages of one topic into its
// MessageTable with a compiled decoder (CDR: nav/io/codecs/cdr.h; ROS1:
// nav/io/codecs/ros1_serialization.h), skipping (and counting) the malformed ones.
#pragma once

#include <functional>
#include <string>
#include <string_view>
#include <vector>

#include "nav/core/time.h"
#include "nav/io/codecs/cdr.h"
#include "nav/io/message_table.h"

namespace nav {

struct RawMessage {
  TimeNs time_ns = 0;     // the container's record time (rosbag2 timestamp, MCAP log_time)
  std::string_view data;  // the serialised message (CDR with its encapsulation, or ROS1)
};

// Appends one row (and its record time) to a table prepared with the decoder's columns; false
// (table unchanged, *error says why) on malformed bytes.
using RowDecoder = std::function<bool(std::string_view bytes, TimeNs record_time_ns,
                                      MessageTable& table, std::string* error)>;

// Sorts `messages` by time (stable: equal times keep file order) and appends one row per
// decodable message to `table` (already holding the decoder's columns). A message that does not
// decode is skipped, counted in `contents.skipped` under "<format>: undecodable message", and the
// first such failure per topic is reported as a warning (code "undecodable-message") naming the
// topic, the message's time and what was wrong.
void DecodeTopicMessages(const RowDecoder& decode, const std::string& type,
                         std::vector<RawMessage>& messages, const std::string& format,
                         MessageTable& table, LogContents& contents);

// For writers: a registry of `dialect` holding nav's standard types of that dialect and the
// table's own message_definition (a concatenated definition: main type, then `MSG:` sections),
// from which a codec for table.message_type compiles. Throws nav::Error naming the topic.
MessageRegistry RegistryForTable(const MessageTable& table, RosDialect dialect);

}  // namespace nav
