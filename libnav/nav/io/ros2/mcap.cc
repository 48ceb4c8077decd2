#include "nav/io/ros2/mcap.h"

#include <lz4frame.h>
#include <zstd.h>

#include <algorithm>
#include <cstring>
#include <deque>
#include <fstream>
#include <functional>
#include <map>
#include <memory>

#include "nav/core/error.h"
#include "nav/io/codecs/cdr.h"
#include "nav/io/codecs/checksums.h"
#include "nav/io/codecs/decompress.h"
#include "nav/io/codecs/message_definition.h"
#include "nav/io/codecs/ros1_serialization.h"
#include "nav/io/codecs/ros2_standard_types.h"
#include "nav/io/codecs/ros_standard_types.h"
#include "nav/io/ros2/mcap_format.h"
#include "nav/io/ros2/ros_topic_decoder.h"

namespace nav {
namespace {

constexpr const char* kFormat = "mcap";

using namespace mcap_format;  // NOLINT: the record opcodes

constexpr std::size_t kRecordPrefix = 9;           // opcode + uint64 length
constexpr std::size_t kFooterRecordSize = 9 + 20;  // summary_start, summary_offset_start, crc
// A chunk claiming more than this uncompressed is rejected before allocating.
constexpr std::uint64_t kMaxChunkBytes = std::uint64_t{1} << 31;

// Bounded little-endian reader over one record's content.
class Cursor {
 public:
  explicit Cursor(std::string_view bytes) : bytes_(bytes) {}
  std::size_t remaining() const { return bytes_.size() - pos_; }
  std::size_t pos() const { return pos_; }

  template <typename T>
  bool Read(T* value) {
    if (remaining() < sizeof(T)) return false;
    unsigned char raw[sizeof(T)];
    std::memcpy(raw, bytes_.data() + pos_, sizeof(T));
    std::uint64_t v = 0;
    for (std::size_t i = sizeof(T); i-- > 0;) v = (v << 8) | raw[i];
    *value = static_cast<T>(v);
    pos_ += sizeof(T);
    return true;
  }
  // uint32 length prefix, then the bytes.
  bool String(std::string_view* out) {
    std::uint32_t length = 0;
    if (!Read(&length) || length > remaining()) return false;
    *out = bytes_.substr(pos_, length);
    pos_ += length;
    return true;
  }
  bool Bytes64(std::string_view* out) {
    std::uint64_t length = 0;
    if (!Read(&length) || length > remaining()) return false;
    *out = bytes_.substr(pos_, static_cast<std::size_t>(length));
    pos_ += static_cast<std::size_t>(length);
    return true;
  }
  std::string_view Rest() {
    const std::string_view rest = bytes_.substr(pos_);
    pos_ = bytes_.size();
    return rest;
  }

 private:
  std::string_view bytes_;
  std::size_t pos_ = 0;
};

struct Channel {
  std::uint16_t schema_id = 0;
  std::string topic;
  std::string message_encoding;
};

struct ChunkIndex {
  std::uint64_t chunk_start_offset = 0;
  std::uint64_t chunk_length = 0;
};

struct McapState {
  const ByteView* file = nullptr;
  std::map<std::uint16_t, Schema> schemas;
  std::map<std::uint16_t, Channel> channels;
  std::map<std::uint16_t, std::vector<RawMessage>> messages;
  std::vector<std::uint16_t> channel_order;  // first appearance
  std::deque<std::string> buffers;           // decompressed chunks (stable addresses)
  std::uint64_t message_count = 0;
  std::uint64_t chunk_count = 0;
  bool has_statistics = false;
  std::uint64_t statistics_message_count = 0;
  LogContents* contents = nullptr;

  void Warn(const std::string& code, const std::string& message) {
    contents->warnings.push_back({code, message});
  }
  void Skip(const std::string& kind, std::uint64_t count = 1) {
    contents->skipped.Add(std::string(kFormat) + ": " + kind, count);
  }
};

// Parses Schema, Channel and Message records (the ones data sections and chunks share).
// `base` is the offset of `content` in the file (for errors), or the chunk's offset.
bool HandleSchema(std::string_view content, McapState& state) {
  Cursor c(content);
  std::uint16_t id = 0;
  std::string_view name;
  std::string_view encoding;
  std::string_view data;
  std::uint32_t data_length = 0;
  if (!c.Read(&id) || !c.String(&name) || !c.String(&encoding) || !c.Read(&data_length) ||
      data_length > c.remaining()) {
    return false;
  }
  data = c.Rest().substr(0, data_length);
  if (id == 0) return true;  // id 0 is reserved for "no schema"
  state.schemas[id] = {std::string(name), std::string(encoding), std::string(data)};
  return true;
}

bool HandleChannel(std::string_view content, McapState& state) {
  Cursor c(content);
  std::uint16_t id = 0;
  Channel channel;
  std::string_view topic;
  std::string_view encoding;
  if (!c.Read(&id) || !c.Read(&channel.schema_id) || !c.String(&topic) || !c.String(&encoding)) {
    return false;
  }
  channel.topic = std::string(topic);
  channel.message_encoding = std::string(encoding);
  if (state.channels.count(id) == 0 && state.messages.count(id) == 0) {
    state.channel_order.push_back(id);
  }
  state.channels[id] = std::move(channel);
  return true;
}

bool HandleMessage(std::string_view content, McapState& state) {
  Cursor c(content);
  std::uint16_t channel = 0;
  std::uint32_t sequence = 0;
  std::uint64_t log_time = 0;
  std::uint64_t publish_time = 0;
  if (!c.Read(&channel) || !c.Read(&sequence) || !c.Read(&log_time) || !c.Read(&publish_time)) {
    return false;
  }
  auto [it, inserted] = state.messages.try_emplace(channel);
  if (inserted && state.channels.count(channel) == 0) state.channel_order.push_back(channel);
  it->second.push_back({static_cast<TimeNs>(log_time), c.Rest()});
  ++state.message_count;
  return true;
}

// A chunk's records, decompressed (DecompressZstd / DecompressLz4Frame: memory follows the
// output actually produced, not the declared size); exactly `size` bytes or an error.
bool Decompress(std::string_view compression, std::string_view in, std::uint64_t size,
                std::string* out, std::string* error) {
  const char* codec = compression == "zstd" ? "zstd" : compression == "lz4" ? "lz4" : nullptr;
  if (codec == nullptr) {
    *error = "unknown compression '" + std::string(compression) + "' (nav reads \"\", zstd, lz4)";
    return false;
  }
  const std::size_t want = static_cast<std::size_t>(size);
  const bool ok = compression == "zstd" ? DecompressZstd(in, want, out, error)
                                        : DecompressLz4Frame(in, want, out, error);
  if (!ok) return false;
  if (out->size() != want) {
    *error = std::string(codec) + " gave " + std::to_string(out->size()) +
             " bytes, uncompressed_size says " + std::to_string(size);
    return false;
  }
  return true;
}

// Reads one Chunk record's content at file offset `offset`. A chunk that cannot be trusted is
// skipped and counted; the messages of a good chunk are kept. `cut`: the file ends inside this
// chunk (a recording cut off), `content` is what the file still holds: its compressed prefix is
// decompressed as far as it goes (a decoder that runs out of input has produced only genuine
// bytes) and the complete records in it are kept; the CRC cannot be checked.
void HandleChunk(std::string_view content, std::uint64_t offset, McapState& state,
                 bool cut = false) {
  Cursor c(content);
  std::uint64_t start_time = 0;
  std::uint64_t end_time = 0;
  std::uint64_t uncompressed_size = 0;
  std::uint32_t crc = 0;
  std::string_view compression;
  std::string_view records;
  const std::string where = state.file->name + ": chunk at byte " + std::to_string(offset);
  auto corrupt = [&](const std::string& why) {
    if (state.contents->skipped.Count(std::string(kFormat) + ": corrupt chunk") == 0) {
      state.Warn("mcap-corrupt-chunk", where + " skipped: " + why);
    }
    state.Skip("corrupt chunk");
  };
  std::uint64_t records_length = 0;
  if (!c.Read(&start_time) || !c.Read(&end_time) || !c.Read(&uncompressed_size) || !c.Read(&crc) ||
      !c.String(&compression) || !c.Read(&records_length) ||
      (!cut && records_length > c.remaining())) {
    if (!cut) corrupt("chunk header fields run past the record");
    return;
  }
  const std::uint64_t available = std::min<std::uint64_t>(records_length, c.remaining());
  records = c.Rest().substr(0, static_cast<std::size_t>(available));
  ++state.chunk_count;
  if (uncompressed_size > kMaxChunkBytes) {
    corrupt("uncompressed_size " + std::to_string(uncompressed_size) + " is absurd");
    return;
  }
  // Neither codec expands data beyond a fixed ratio (LZ4: 255 per byte; zstd: an RLE block of
  // 4 bytes gives at most 128 KiB), so a larger claim is corrupt: rejected before allocating.
  const std::uint64_t max_ratio = compression == "lz4" ? 256 : 32768;
  if (!cut && !compression.empty() && uncompressed_size > records.size() * max_ratio + 65536) {
    corrupt("uncompressed_size " + std::to_string(uncompressed_size) + " is impossible for " +
            std::to_string(records.size()) + " bytes of " + std::string(compression));
    return;
  }
  if (compression == "zstd" && !cut) {
    const unsigned long long declared = ZSTD_getFrameContentSize(records.data(), records.size());
    if (declared == ZSTD_CONTENTSIZE_ERROR) {
      corrupt("not a zstd frame");
      return;
    }
    if (declared != ZSTD_CONTENTSIZE_UNKNOWN && declared != uncompressed_size) {
      corrupt("zstd frame declares " + std::to_string(declared) + " bytes, uncompressed_size " +
              std::to_string(uncompressed_size));
      return;
    }
  }
  std::string_view data = records;
  if (cut) {
    std::string buffer, error;
    if (compression == "zstd") {
      DecompressZstd(records, static_cast<std::size_t>(uncompressed_size), &buffer, &error);
    } else if (compression == "lz4") {
      DecompressLz4Frame(records, static_cast<std::size_t>(uncompressed_size), &buffer, &error);
    } else if (compression.empty()) {
      buffer.assign(records.substr(0, static_cast<std::size_t>(uncompressed_size)));
    }
    state.buffers.push_back(std::move(buffer));
    data = state.buffers.back();
  } else if (!compression.empty()) {
    std::string buffer;
    std::string error;
    if (!Decompress(compression, records, uncompressed_size, &buffer, &error)) {
      corrupt(error);
      return;
    }
    state.buffers.push_back(std::move(buffer));
    data = state.buffers.back();
  } else if (records.size() != uncompressed_size) {
    corrupt("uncompressed chunk of " + std::to_string(records.size()) +
            " bytes but uncompressed_size " + std::to_string(uncompressed_size));
    return;
  }
  if (!cut && crc != 0 && Crc32(data) != crc) {
    corrupt("CRC-32 of the records does not match uncompressed_crc");
    return;
  }
  std::size_t pos = 0;
  while (pos < data.size()) {
    Cursor r(data.substr(pos));
    std::uint8_t opcode = 0;
    std::uint64_t length = 0;
    if (!r.Read(&opcode) || !r.Read(&length) || length > r.remaining()) {
      if (!cut)
        corrupt("record at byte " + std::to_string(pos) + " of the chunk runs past its end");
      return;  // (cut: the record the file's end cut off)
    }
    const std::string_view body =
        data.substr(pos + kRecordPrefix, static_cast<std::size_t>(length));
    bool ok = true;
    if (opcode == kSchema) ok = HandleSchema(body, state);
    if (opcode == kChannel) ok = HandleChannel(body, state);
    if (opcode == kMessage) ok = HandleMessage(body, state);
    if (!ok) {
      corrupt("malformed record (opcode " + std::to_string(opcode) + ") inside");
      return;
    }
    pos += kRecordPrefix + static_cast<std::size_t>(length);
  }
}

void HandleStatistics(std::string_view content, McapState& state) {
  Cursor c(content);
  std::uint64_t count = 0;
  if (c.Read(&count)) {
    state.has_statistics = true;
    state.statistics_message_count = count;
  }
}

struct Footer {
  std::uint64_t offset = 0;  // of the footer record
  std::uint64_t summary_start = 0;
  std::uint64_t summary_offset_start = 0;
  std::uint32_t summary_crc = 0;
};

bool ReadFooter(std::string_view bytes, Footer* footer) {
  if (bytes.size() < 2 * kMcapMagicSize + kFooterRecordSize) return false;
  if (bytes.substr(bytes.size() - kMcapMagicSize) != std::string_view(kMcapMagic, kMcapMagicSize)) {
    return false;
  }
  footer->offset = bytes.size() - kMcapMagicSize - kFooterRecordSize;
  Cursor c(bytes.substr(static_cast<std::size_t>(footer->offset), kFooterRecordSize));
  std::uint8_t opcode = 0;
  std::uint64_t length = 0;
  return c.Read(&opcode) && opcode == kFooter && c.Read(&length) && length == 20 &&
         c.Read(&footer->summary_start) && c.Read(&footer->summary_offset_start) &&
         c.Read(&footer->summary_crc);
}

// Reads through the summary's chunk indexes. False (nothing consumed) when there is no usable
// summary with chunk indexes; the caller scans instead.
bool ReadViaSummary(std::string_view bytes, McapState& state) {
  Footer footer;
  if (!ReadFooter(bytes, &footer)) {
    state.Warn("mcap-no-footer", state.file->name +
                                     ": no MCAP footer at the end (recording cut off?): records "
                                     "scanned from the start, every complete message kept");
    return false;
  }
  if (footer.summary_start == 0) return false;
  const std::uint64_t summary_end =
      footer.summary_offset_start != 0 ? footer.summary_offset_start : footer.offset;
  if (footer.summary_start < kMcapMagicSize || footer.summary_start > summary_end ||
      summary_end > footer.offset) {
    state.Warn("mcap-bad-summary", state.file->name + ": footer points outside the file: scanned");
    return false;
  }
  if (footer.summary_crc != 0) {
    const std::size_t crc_end = static_cast<std::size_t>(footer.offset) + kRecordPrefix + 16;
    const std::uint32_t crc =
        Crc32(bytes.substr(static_cast<std::size_t>(footer.summary_start),
                           crc_end - static_cast<std::size_t>(footer.summary_start)));
    if (crc != footer.summary_crc) {
      state.Warn("mcap-bad-summary",
                 state.file->name + ": summary CRC mismatch: records scanned from the start");
      return false;
    }
  }
  std::vector<ChunkIndex> chunks;
  std::size_t pos = static_cast<std::size_t>(footer.summary_start);
  while (pos < summary_end) {
    Cursor r(bytes.substr(pos, static_cast<std::size_t>(summary_end) - pos));
    std::uint8_t opcode = 0;
    std::uint64_t length = 0;
    if (!r.Read(&opcode) || !r.Read(&length) || length > r.remaining()) {
      state.Warn("mcap-bad-summary", state.file->name + ": summary record at byte " +
                                         std::to_string(pos) + " runs past the summary: scanned");
      return false;
    }
    const std::string_view body =
        bytes.substr(pos + kRecordPrefix, static_cast<std::size_t>(length));
    bool ok = true;
    if (opcode == kSchema) ok = HandleSchema(body, state);
    if (opcode == kChannel) ok = HandleChannel(body, state);
    if (opcode == kStatistics) HandleStatistics(body, state);
    if (opcode == kChunkIndex) {
      Cursor c(body);
      std::uint64_t start = 0;
      std::uint64_t end = 0;
      ChunkIndex index;
      ok = c.Read(&start) && c.Read(&end) && c.Read(&index.chunk_start_offset) &&
           c.Read(&index.chunk_length);
      if (ok) chunks.push_back(index);
    }
    if (!ok) {
      state.Warn("mcap-bad-summary", state.file->name + ": malformed summary record at byte " +
                                         std::to_string(pos) + ": scanned");
      return false;
    }
    pos += kRecordPrefix + static_cast<std::size_t>(length);
  }
  if (chunks.empty()) {
    // Messages outside chunks (or none): only a scan finds them.
    state.schemas.clear();
    state.channels.clear();
    state.channel_order.clear();
    state.has_statistics = false;
    return false;
  }
  std::sort(chunks.begin(), chunks.end(), [](const ChunkIndex& a, const ChunkIndex& b) {
    return a.chunk_start_offset < b.chunk_start_offset;
  });
  for (const ChunkIndex& index : chunks) {
    const std::uint64_t offset = index.chunk_start_offset;
    Cursor r(offset < bytes.size() ? bytes.substr(static_cast<std::size_t>(offset))
                                   : std::string_view());
    std::uint8_t opcode = 0;
    std::uint64_t length = 0;
    if (!r.Read(&opcode) || opcode != kChunk || !r.Read(&length) || length > r.remaining() ||
        kRecordPrefix + length != index.chunk_length) {
      if (state.contents->skipped.Count(std::string(kFormat) + ": corrupt chunk") == 0) {
        state.Warn("mcap-corrupt-chunk", state.file->name + ": chunk index points to byte " +
                                             std::to_string(offset) +
                                             ", which holds no chunk of that length: skipped");
      }
      state.Skip("corrupt chunk");
      continue;
    }
    HandleChunk(bytes.substr(static_cast<std::size_t>(offset) + kRecordPrefix,
                             static_cast<std::size_t>(length)),
                offset, state);
  }
  return true;
}

// Scans every record from the start; stops at the footer or where the file is cut off.
void Scan(std::string_view bytes, McapState& state) {
  std::size_t pos = kMcapMagicSize;
  bool footer = false;
  while (pos < bytes.size()) {
    Cursor r(bytes.substr(pos));
    std::uint8_t opcode = 0;
    std::uint64_t length = 0;
    if (!r.Read(&opcode) || !r.Read(&length) || length > r.remaining()) {
      std::string recovered;
      if (opcode == kChunk && bytes.size() - pos > kRecordPrefix) {
        const std::uint64_t before = state.message_count;
        HandleChunk(bytes.substr(pos + kRecordPrefix), pos, state, /*cut=*/true);
        recovered = "; the " + std::to_string(state.message_count - before) +
                    " complete messages of the cut-off chunk kept";
      }
      state.Warn("mcap-truncated", state.file->name + ": record at byte " + std::to_string(pos) +
                                       " is cut off (file ends after " +
                                       std::to_string(bytes.size()) +
                                       " bytes): messages before it kept" + recovered);
      state.Skip("truncated record");
      return;
    }
    const std::string_view body =
        bytes.substr(pos + kRecordPrefix, static_cast<std::size_t>(length));
    bool ok = true;
    switch (opcode) {
      case kSchema:
        ok = HandleSchema(body, state);
        break;
      case kChannel:
        ok = HandleChannel(body, state);
        break;
      case kMessage:
        ok = HandleMessage(body, state);
        break;
      case kChunk:
        HandleChunk(body, pos, state);
        break;
      case kStatistics:
        HandleStatistics(body, state);
        break;
      case kDataEnd: {
        Cursor c(body);
        std::uint32_t crc = 0;
        if (c.Read(&crc) && crc != 0 && Crc32(bytes.substr(0, pos)) != crc) {
          state.Warn("mcap-data-crc",
                     state.file->name + ": data section CRC mismatch (some bytes changed)");
        }
        break;
      }
      case kFooter:
        footer = true;
        break;
      default:
        break;  // header, indexes, attachments, metadata: nothing to read for navigation
    }
    if (!ok) {
      state.Warn("mcap-bad-record", state.file->name + ": malformed record (opcode " +
                                        std::to_string(opcode) + ") at byte " +
                                        std::to_string(pos) + " skipped");
      state.Skip("malformed record");
    }
    pos += kRecordPrefix + static_cast<std::size_t>(length);
    if (footer) return;
  }
  state.Warn("mcap-no-footer", state.file->name + ": ends without a footer after " +
                                   std::to_string(bytes.size()) + " bytes (cut off?)");
}

// The registry of a schema: its embedded definition, else nav's standard types, else .msg files.
// Throws naming the type and --msg-path.
MessageRegistry SchemaRegistry(const Schema& schema, RosDialect dialect,
                               const std::vector<std::string>& msg_paths, const std::string& file) {
  MessageRegistry registry(dialect);
  if (dialect == RosDialect::kRos2) {
    AddRos2StandardTypes(registry);
  } else {
    AddRos1KnownTypes(registry);
  }
  const std::string name = NormaliseRosTypeName(schema.name);
  if (!schema.data.empty()) {
    registry.AddConnectionDefinition(name, schema.data, file + ": schema " + schema.name);
  }
  try {
    registry.CheckComplete(name);
  } catch (const Error&) {
    try {
      registry.LoadFromPaths(name, msg_paths);
    } catch (const Error& error) {
      throw FileError(file, "schema " + schema.name + ": no complete message definition (" +
                                error.what() +
                                "); give the folder holding the missing <pkg>/msg/<Type>.msg "
                                "with --msg-path DIR");
    }
  }
  return registry;
}

void BuildTables(McapState& state, const std::vector<std::string>& msg_paths) {
  LogContents& contents = *state.contents;
  std::map<std::uint16_t, MessageRegistry> registries;  // by schema id
  // A schema without a complete definition: an error when no channel with messages can be
  // decoded, else its messages are skipped, counted and reported (as in rosbag2.cc).
  std::vector<std::pair<std::string, std::size_t>> missing;  // error text, messages
  std::size_t decodable_channels = 0;
  for (const std::uint16_t id : state.channel_order) {
    auto messages = state.messages.find(id);
    const std::size_t count = messages == state.messages.end() ? 0 : messages->second.size();
    const auto channel = state.channels.find(id);
    if (channel == state.channels.end()) {
      state.Warn("mcap-unknown-channel", state.file->name + ": " + std::to_string(count) +
                                             " messages on channel " + std::to_string(id) +
                                             ", which is never defined: skipped");
      state.Skip("message on unknown channel", count);
      continue;
    }
    const Channel& ch = channel->second;
    const auto schema = state.schemas.find(ch.schema_id);
    const bool cdr = ch.message_encoding == "cdr" && schema != state.schemas.end() &&
                     schema->second.encoding == "ros2msg";
    const bool ros1 = ch.message_encoding == "ros1" && schema != state.schemas.end() &&
                      schema->second.encoding == "ros1msg";
    if (!cdr && !ros1) {
      state.Warn("mcap-unsupported-encoding",
                 state.file->name + ": topic " + ch.topic + ": message encoding '" +
                     ch.message_encoding + "' with schema encoding '" +
                     (schema == state.schemas.end() ? std::string("(no schema)")
                                                    : schema->second.encoding) +
                     "' is not read (nav reads cdr/ros2msg and ros1/ros1msg): " +
                     std::to_string(count) + " messages skipped");
      state.Skip("message of unsupported encoding", count);
      continue;
    }
    auto registry = registries.find(ch.schema_id);
    if (registry == registries.end()) {
      try {
        registry =
            registries
                .emplace(ch.schema_id,
                         SchemaRegistry(schema->second, cdr ? RosDialect::kRos2 : RosDialect::kRos1,
                                        msg_paths, state.file->name))
                .first;
      } catch (const Error& error) {
        missing.emplace_back(std::string(error.what()) + " (topic " + ch.topic + ")", count);
        continue;
      }
    }
    if (count > 0) ++decodable_channels;
    const std::string type = NormaliseRosTypeName(schema->second.name);
    MessageTable table;
    table.source_file = state.file->name;
    table.topic = ch.topic;
    table.message_type = schema->second.name;
    table.message_definition = schema->second.data;
    std::vector<RawMessage> none;
    std::vector<RawMessage>& raw = messages == state.messages.end() ? none : messages->second;
    if (cdr) {
      const CdrCodec codec(registry->second, type);
      codec.PrepareTable(table);
      DecodeTopicMessages(
          [&codec](std::string_view bytes, TimeNs time, MessageTable& t, std::string* error) {
            return codec.AppendRow(bytes, time, t, error);
          },
          type, raw, kFormat, table, contents);
    } else {
      // ROS1 serialisation: the ROS1 bag reader's decoder (nav/io/codecs/ros1_serialization.h).
      const Ros1Decoder decoder(registry->second, type, table);
      DecodeTopicMessages(
          [&decoder](std::string_view bytes, TimeNs time, MessageTable& t, std::string* error) {
            if (!decoder.Decode(bytes, t, error)) return false;
            t.record_time_ns.push_back(time);
            return true;
          },
          type, raw, kFormat, table, contents);
    }
    contents.tables.push_back(std::move(table));
  }
  const auto with_messages =
      std::count_if(missing.begin(), missing.end(), [](const auto& m) { return m.second > 0; });
  if (with_messages > 0 && decodable_channels == 0) {
    for (const auto& [what, count] : missing) {
      if (count > 0) throw Error(what);
    }
  }
  for (const auto& [what, count] : missing) {
    state.Warn("mcap-no-definition", what + ": its " + std::to_string(count) + " messages skipped");
    if (count > 0) state.Skip("message of a type without definition", count);
  }
}

}  // namespace

LogContents ReadMcap(const ByteView& file, const std::vector<std::string>& msg_paths) {
  LogContents contents;
  contents.format = kFormat;
  contents.files.push_back(file.name);
  const std::string_view bytes = file.bytes;
  if (bytes.size() < kMcapMagicSize ||
      bytes.substr(0, kMcapMagicSize) != std::string_view(kMcapMagic, kMcapMagicSize)) {
    throw FileErrorAtByte(file.name, 0,
                          "not an MCAP file: expected the magic bytes 89 4D 43 41 50 30 0D 0A");
  }
  McapState state;
  state.file = &file;
  state.contents = &contents;
  if (!ReadViaSummary(bytes, state)) {
    state.messages.clear();
    state.message_count = 0;
    Scan(bytes, state);
  }
  if (state.has_statistics && state.statistics_message_count != state.message_count) {
    state.Warn("mcap-count-mismatch", file.name + ": statistics record counts " +
                                          std::to_string(state.statistics_message_count) +
                                          " messages but " + std::to_string(state.message_count) +
                                          " were read");
  }
  BuildTables(state, msg_paths);
  return contents;
}

}  // namespace nav
