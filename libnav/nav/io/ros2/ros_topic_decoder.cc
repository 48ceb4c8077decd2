#include "nav/io/ros2/ros_topic_decoder.h"

#include <algorithm>

#include "nav/core/error.h"
#include "nav/io/codecs/ros2_standard_types.h"
#include "nav/io/codecs/ros_standard_types.h"

namespace nav {

void DecodeTopicMessages(const RowDecoder& decode, const std::string& type,
                         std::vector<RawMessage>& messages, const std::string& format,
                         MessageTable& table, LogContents& contents) {
  std::stable_sort(messages.begin(), messages.end(),
                   [](const RawMessage& a, const RawMessage& b) { return a.time_ns < b.time_ns; });
  table.record_time_ns.reserve(messages.size());
  for (Column& column : table.columns) {
    if (column.kind == Column::Kind::kNumber) {
      column.numbers.reserve(messages.size());
    } else {
      column.texts.reserve(messages.size());
    }
  }
  std::uint64_t failed = 0;
  std::string error;
  for (const RawMessage& message : messages) {
    if (decode(message.data, message.time_ns, table, &error)) continue;
    if (failed++ == 0) {
      contents.warnings.push_back(
          {"undecodable-message", table.source_file + ": topic " + table.topic + " (" + type +
                                      "): message at time " + std::to_string(message.time_ns) +
                                      " ns skipped: " + error});
    }
  }
  if (failed > 0) contents.skipped.Add(format + ": undecodable message", failed);
}

MessageRegistry RegistryForTable(const MessageTable& table, RosDialect dialect) {
  MessageRegistry registry(dialect);
  if (dialect == RosDialect::kRos2) {
    AddRos2StandardTypes(registry);
  } else {
    AddRos1KnownTypes(registry);
  }
  if (table.message_type.empty()) {
    throw Error("table " + table.topic + " has no message_type: cannot write it as ROS messages");
  }
  if (!table.message_definition.empty()) {
    registry.AddConnectionDefinition(table.message_type, table.message_definition,
                                     "message definition of topic " + table.topic);
  }
  registry.CheckComplete(NormaliseRosTypeName(table.message_type));
  return registry;
}

}  // namespace nav
