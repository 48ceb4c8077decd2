// The MCAP record opcodes and the Schema record (https://mcap.dev/spec), shared by the reader
// (mcap.cc) and the writer (mcap_writer.cc). Internal to libnav/nav/io/ros2.
#pragma once

#include <cstdint>
#include <string>

namespace nav::mcap_format {

enum Opcode : std::uint8_t {
  kHeader = 0x01,
  kFooter = 0x02,
  kSchema = 0x03,
  kChannel = 0x04,
  kMessage = 0x05,
  kChunk = 0x06,
  kMessageIndex = 0x07,
  kChunkIndex = 0x08,
  kAttachment = 0x09,
  kAttachmentIndex = 0x0A,
  kStatistics = 0x0B,
  kMetadata = 0x0C,
  kMetadataIndex = 0x0D,
  kSummaryOffset = 0x0E,
  kDataEnd = 0x0F,
};

// A Schema record: the message type, its encoding ("ros2msg", "ros1msg") and definition text.
struct Schema {
  std::string name;
  std::string encoding;
  std::string data;
};

}  // namespace nav::mcap_format
