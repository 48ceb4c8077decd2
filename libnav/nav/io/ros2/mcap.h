// MCAP files (https://mcap.dev/spec, major version 0): the container ROS2 writes from Iron on,
// also used by Foxglove. Layout: magic, Header, data section (Schema, Channel, Message, Chunk,
// Message Index, Attachment, Metadata records, Data End), optional summary and summary-offset
// sections, Footer, magic. Each record is opcode (uint8), content length (uint64 LE), content.
//
// Reading uses the summary's Chunk Index records when the footer points to a valid summary (each
// chunk read at its offset, so one corrupt chunk costs only itself); otherwise (a recording cut
// off, no summary) the records are scanned from the start and every complete message is kept,
// with a warning. Chunks may be uncompressed, "zstd" or "lz4" (LZ4 frame); a chunk whose
// uncompressed_crc (CRC-32/ISO-HDLC, nav/io/codecs/checksums.h) is nonzero and does not match, or
// that does not decompress, is skipped and counted ("mcap: corrupt chunk"), the other chunks kept.
// Schemas "ros2msg" (ROS2 concatenated definitions) with messages "cdr", and "ros1msg" with
// messages "ros1" are decoded (nav/io/codecs/cdr.h); other encodings are reported and skipped.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "nav/io/file_bytes.h"
#include "nav/io/message_table.h"

namespace nav {

// The 8 magic bytes that start and end every MCAP file: 0x89 "MCAP" '0' "\r\n".
inline constexpr char kMcapMagic[] = "\x89MCAP0\r\n";
inline constexpr std::size_t kMcapMagicSize = 8;

// Reads an MCAP file into one table per topic (rows ordered by log_time, record time = log_time,
// message_type as in the schema name, message_definition the schema text). Types missing from an
// embedded schema are looked up in nav's standard types and then in .msg files under
// `msg_paths`. Throws nav::Error naming the file and byte offset when it is not MCAP or a schema
// cannot be resolved.
LogContents ReadMcap(const ByteView& file, const std::vector<std::string>& msg_paths);

struct McapWriteOptions {
  std::string compression = "zstd";     // "", "zstd" or "lz4"
  std::uint64_t chunk_size = 1u << 20;  // target uncompressed bytes per chunk
  bool write_summary = true;            // schemas, channels, statistics, chunk indexes
  // "cdr": schemas "ros2msg", profile ros2; "ros1": schemas "ros1msg", profile ros1.
  std::string message_encoding = "cdr";
};

// Encodes `tables` as an MCAP file: one schema and channel per table, messages in time order
// across topics, chunks with message indexes and CRCs, then (optionally) the summary with
// statistics and chunk indexes, summary offsets, and a footer with the summary CRC. Each table
// needs message_type, record_time_ns (log_time = publish_time) and a definition (its
// message_definition or a built-in type). Throws nav::Error.
std::string EncodeMcap(const std::vector<MessageTable>& tables, const McapWriteOptions& options);
// EncodeMcap written to `path`.
void WriteMcap(const std::string& path, const std::vector<MessageTable>& tables,
               const McapWriteOptions& options = {});

}  // namespace nav
