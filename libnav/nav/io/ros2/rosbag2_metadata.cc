// metadata.yaml of a rosbag2 recording, read through yaml-cpp. yaml-cpp's errors and the
// interpretation's own become nav::Error "<name>: line N: ..." (yaml-cpp's Mark is 0-based).
#include <yaml-cpp/depthguard.h>
#include <yaml-cpp/yaml.h>

#include <string>

#include "nav/core/error.h"
#include "nav/io/ros2/rosbag2.h"

namespace nav {
namespace {

std::uint64_t LineOf(const YAML::Mark& mark) {
  return mark.is_null() ? 1 : static_cast<std::uint64_t>(mark.line) + 1;
}

// node[key] when `node` is a map holding `key`; otherwise an undefined node. (yaml-cpp throws when
// a scalar is subscripted, and its node for a missing key throws on every query but IsDefined.)
YAML::Node Child(const YAML::Node& node, const char* key) {
  if (!node.IsMap()) return YAML::Node(YAML::NodeType::Undefined);
  const YAML::Node child = node[key];
  return child.IsDefined() ? child : YAML::Node(YAML::NodeType::Undefined);
}

// A missing or null field reads 0; anything but an unsigned integer is an error naming the line.
std::uint64_t ToUnsigned(const YAML::Node& node, const std::string& name, const char* what) {
  if (!node.IsDefined() || node.IsNull()) return 0;
  const std::string text = node.IsScalar() ? node.Scalar() : std::string();
  try {
    std::size_t used = 0;
    const unsigned long long value = std::stoull(text, &used);
    if (used == text.size() && text.find('-') == std::string::npos) return value;
  } catch (const std::exception&) {
  }
  throw FileErrorAtLine(name, LineOf(node.Mark()),
                        std::string("expected an unsigned integer for ") + what + ", found '" +
                            (node.IsScalar() ? text : std::string("a collection")) + "'");
}

std::string ToText(const YAML::Node& node) { return node.IsScalar() ? node.Scalar() : ""; }

void ReadTopics(const YAML::Node& topics, const std::string& name, Rosbag2Metadata& metadata) {
  if (!topics.IsSequence()) return;
  for (const YAML::Node& item : topics) {
    const YAML::Node topic = Child(item, "topic_metadata");
    if (!topic.IsMap()) {
      throw FileErrorAtLine(name, LineOf(item.Mark()),
                            "expected 'topic_metadata' in topics_with_message_count");
    }
    metadata.topics.push_back({ToText(Child(topic, "name")), ToText(Child(topic, "type")),
                               ToText(Child(topic, "serialization_format")),
                               ToUnsigned(Child(item, "message_count"), name, "message_count")});
  }
}

Rosbag2Metadata Interpret(const YAML::Node& root, const std::string& name) {
  const YAML::Node info = Child(root, "rosbag2_bagfile_information");
  if (!info.IsMap()) {
    throw FileErrorAtLine(name, 1,
                          "expected a 'rosbag2_bagfile_information' map (rosbag2 "
                          "metadata.yaml)");
  }
  Rosbag2Metadata metadata;
  metadata.version = static_cast<int>(ToUnsigned(Child(info, "version"), name, "version"));
  metadata.storage_identifier = ToText(Child(info, "storage_identifier"));
  // "duration: {nanoseconds: N}" / "starting_time: {nanoseconds_since_epoch: N}".
  metadata.duration_ns = static_cast<std::int64_t>(
      ToUnsigned(Child(Child(info, "duration"), "nanoseconds"), name, "duration.nanoseconds"));
  metadata.starting_time_ns = static_cast<TimeNs>(ToUnsigned(
      Child(Child(info, "starting_time"), "nanoseconds_since_epoch"), name, "starting_time"));
  metadata.message_count = ToUnsigned(Child(info, "message_count"), name, "message_count");
  metadata.compression_format = ToText(Child(info, "compression_format"));
  metadata.compression_mode = ToText(Child(info, "compression_mode"));
  const YAML::Node paths = Child(info, "relative_file_paths");
  if (paths.IsSequence()) {
    for (const YAML::Node& item : paths) {
      if (item.IsScalar()) metadata.relative_file_paths.push_back(item.Scalar());
    }
  }
  ReadTopics(Child(info, "topics_with_message_count"), name, metadata);
  if (metadata.version < 1 || metadata.version > 9) {
    throw FileErrorAtLine(name, LineOf(info.Mark()),
                          "metadata version " + std::to_string(metadata.version) +
                              " is not a rosbag2 metadata version (1..9)");
  }
  return metadata;
}

}  // namespace

Rosbag2Metadata ParseRosbag2Metadata(std::string_view text, const std::string& name) {
  try {
    return Interpret(YAML::Load(std::string(text)), name);
  } catch (const YAML::DeepRecursion& error) {
    throw FileErrorAtLine(name, LineOf(error.mark),
                          "YAML: collections nested " + std::to_string(error.depth()) +
                              " levels deep, more than yaml-cpp reads");
  } catch (const YAML::Exception& error) {
    const std::string column =
        error.mark.is_null() ? "" : ", column " + std::to_string(error.mark.column + 1);
    throw FileErrorAtLine(name, LineOf(error.mark), "YAML: " + error.msg + column);
  }
}

}  // namespace nav
