// EncodeMcap / WriteMcap: tables as an MCAP file (nav/io/ros2/mcap.h).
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

// ---------------------------------------------------------------------------------------------
// Writing

namespace {

using namespace mcap_format;  // NOLINT: the record opcodes

class Out {
 public:
  explicit Out(std::string* bytes) : bytes_(bytes) {}
  template <typename T>
  void Put(T value) {
    auto v = static_cast<std::uint64_t>(value);
    for (std::size_t i = 0; i < sizeof(T); ++i) {
      bytes_->push_back(static_cast<char>(v & 0xFF));
      v >>= 8;
    }
  }
  void String(std::string_view text) {
    Put(static_cast<std::uint32_t>(text.size()));
    bytes_->append(text.data(), text.size());
  }
  void Raw(std::string_view bytes) { bytes_->append(bytes.data(), bytes.size()); }
  // Starts a record; returns the position of its length field, for End.
  std::size_t Begin(std::uint8_t opcode) {
    Put(opcode);
    const std::size_t at = bytes_->size();
    Put(std::uint64_t{0});
    return at;
  }
  void End(std::size_t length_at) {
    std::uint64_t length = bytes_->size() - length_at - 8;
    for (std::size_t i = 0; i < 8; ++i) {
      (*bytes_)[length_at + i] = static_cast<char>(length & 0xFF);
      length >>= 8;
    }
  }
  std::size_t size() const { return bytes_->size(); }

 private:
  std::string* bytes_;
};

struct ChunkIndexOut {
  std::uint64_t start_time = 0;
  std::uint64_t end_time = 0;
  std::uint64_t offset = 0;
  std::uint64_t length = 0;
  std::map<std::uint16_t, std::uint64_t> message_index_offsets;
  std::uint64_t message_index_length = 0;
  std::uint64_t compressed_size = 0;
  std::uint64_t uncompressed_size = 0;
};

std::string Compress(const std::string& compression, const std::string& data) {
  std::string out;
  if (compression == "zstd") {
    out.resize(ZSTD_compressBound(data.size()));
    const std::size_t n = ZSTD_compress(out.data(), out.size(), data.data(), data.size(), 3);
    if (ZSTD_isError(n))
      throw Error(std::string("zstd compression failed: ") + ZSTD_getErrorName(n));
    out.resize(n);
  } else if (compression == "lz4") {
    LZ4F_preferences_t preferences{};
    preferences.frameInfo.contentSize = data.size();
    out.resize(LZ4F_compressFrameBound(data.size(), &preferences));
    const std::size_t n =
        LZ4F_compressFrame(out.data(), out.size(), data.data(), data.size(), &preferences);
    if (LZ4F_isError(n))
      throw Error(std::string("lz4 compression failed: ") + LZ4F_getErrorName(n));
    out.resize(n);
  } else {
    out = data;
  }
  return out;
}

struct Pending {
  TimeNs time_ns;
  std::size_t table;
  std::size_t row;
};

class McapEncoder {
 public:
  McapEncoder(const McapWriteOptions& options, std::string* bytes)
      : options_(options), out_(bytes) {}

  void Message(std::uint16_t channel, std::uint32_t sequence, TimeNs time, std::string_view data) {
    if (chunk_.empty()) {
      chunk_start_ = static_cast<std::uint64_t>(time);
      chunk_end_ = chunk_start_;
    }
    chunk_start_ = std::min(chunk_start_, static_cast<std::uint64_t>(time));
    chunk_end_ = std::max(chunk_end_, static_cast<std::uint64_t>(time));
    index_[channel].emplace_back(static_cast<std::uint64_t>(time), chunk_.size());
    Out c(&chunk_);
    const std::size_t at = c.Begin(kMessage);
    c.Put(channel);
    c.Put(sequence);
    c.Put(static_cast<std::uint64_t>(time));
    c.Put(static_cast<std::uint64_t>(time));
    c.Raw(data);
    c.End(at);
    if (chunk_.size() >= options_.chunk_size) Flush();
  }

  void Flush() {
    if (chunk_.empty()) return;
    ChunkIndexOut index;
    index.start_time = chunk_start_;
    index.end_time = chunk_end_;
    index.offset = out_.size();
    index.uncompressed_size = chunk_.size();
    const std::string compressed = Compress(options_.compression, chunk_);
    index.compressed_size = compressed.size();
    const std::size_t at = out_.Begin(kChunk);
    out_.Put(chunk_start_);
    out_.Put(chunk_end_);
    out_.Put(static_cast<std::uint64_t>(chunk_.size()));
    out_.Put(Crc32(chunk_));
    out_.String(options_.compression);
    out_.Put(static_cast<std::uint64_t>(compressed.size()));
    out_.Raw(compressed);
    out_.End(at);
    index.length = out_.size() - index.offset;
    const std::size_t indexes_start = out_.size();
    for (const auto& [channel, entries] : index_) {
      index.message_index_offsets[channel] = out_.size();
      const std::size_t record = out_.Begin(kMessageIndex);
      out_.Put(channel);
      out_.Put(static_cast<std::uint32_t>(entries.size() * 16));
      for (const auto& [time, offset] : entries) {
        out_.Put(time);
        out_.Put(static_cast<std::uint64_t>(offset));
      }
      out_.End(record);
    }
    index.message_index_length = out_.size() - indexes_start;
    chunk_indexes_.push_back(std::move(index));
    chunk_.clear();
    index_.clear();
  }

  void ChunkIndexes() {
    for (const ChunkIndexOut& index : chunk_indexes_) {
      const std::size_t at = out_.Begin(kChunkIndex);
      out_.Put(index.start_time);
      out_.Put(index.end_time);
      out_.Put(index.offset);
      out_.Put(index.length);
      out_.Put(static_cast<std::uint32_t>(index.message_index_offsets.size() * 10));
      for (const auto& [channel, offset] : index.message_index_offsets) {
        out_.Put(channel);
        out_.Put(offset);
      }
      out_.Put(index.message_index_length);
      out_.String(options_.compression);
      out_.Put(index.compressed_size);
      out_.Put(index.uncompressed_size);
      out_.End(at);
    }
  }

  std::size_t chunk_count() const { return chunk_indexes_.size(); }
  Out& out() { return out_; }

 private:
  const McapWriteOptions& options_;
  Out out_;
  std::string chunk_;
  std::uint64_t chunk_start_ = 0;
  std::uint64_t chunk_end_ = 0;
  std::map<std::uint16_t, std::vector<std::pair<std::uint64_t, std::size_t>>> index_;
  std::vector<ChunkIndexOut> chunk_indexes_;
};

// Per table: the encoder of one row (CDR: nav/io/codecs/cdr.h; ROS1:
// nav/io/codecs/ros1_serialization.h) and its schema; every message in record-time order.
struct EncodingPlan {
  std::vector<std::function<void(std::size_t, std::string*)>> encoders;
  std::vector<Schema> schemas;
  std::vector<Pending> order;
};

EncodingPlan PlanEncoding(const std::vector<MessageTable>& tables, bool cdr) {
  EncodingPlan plan;
  for (std::size_t t = 0; t < tables.size(); ++t) {
    const MessageTable& table = tables[t];
    const MessageRegistry registry =
        RegistryForTable(table, cdr ? RosDialect::kRos2 : RosDialect::kRos1);
    const std::string name = NormaliseRosTypeName(table.message_type);
    if (cdr) {
      auto codec = std::make_shared<const CdrCodec>(registry, name);
      auto row_encoder =
          std::make_shared<const CdrCodec::RowEncoder>(codec->BindForEncoding(table));
      plan.encoders.push_back([codec, row_encoder](std::size_t row, std::string* out) {
        row_encoder->Encode(row, out);
      });
    } else {
      auto ros1 = std::make_shared<const Ros1Encoder>(registry, name, table);
      plan.encoders.push_back(
          [ros1, &table](std::size_t row, std::string* out) { ros1->Encode(table, row, out); });
    }
    plan.schemas.push_back(
        {cdr ? Ros2TypeName(name) : name, cdr ? "ros2msg" : "ros1msg",
         cdr ? Ros2FullDefinition(registry, name) : registry.Ros1FullDefinition(name)});
    if (table.record_time_ns.size() != table.size()) {
      throw Error("topic " + table.topic + ": MCAP needs a record time per message");
    }
    for (std::size_t row = 0; row < table.size(); ++row) {
      plan.order.push_back({table.record_time_ns[row], t, row});
    }
  }
  std::stable_sort(plan.order.begin(), plan.order.end(),
                   [](const Pending& a, const Pending& b) { return a.time_ns < b.time_ns; });
  return plan;
}

// The schema and channel records of every table (ids t + 1), in the data section and again in the
// summary.
void WriteSchemas(const std::vector<Schema>& schemas, Out& out) {
  for (std::size_t t = 0; t < schemas.size(); ++t) {
    const std::size_t at = out.Begin(kSchema);
    out.Put(static_cast<std::uint16_t>(t + 1));
    out.String(schemas[t].name);
    out.String(schemas[t].encoding);
    out.String(schemas[t].data);  // uint32 length + bytes, like a string
    out.End(at);
  }
}

void WriteChannels(const std::vector<MessageTable>& tables, bool cdr, Out& out) {
  for (std::size_t t = 0; t < tables.size(); ++t) {
    const std::size_t at = out.Begin(kChannel);
    out.Put(static_cast<std::uint16_t>(t + 1));
    out.Put(static_cast<std::uint16_t>(t + 1));
    out.String(tables[t].topic);
    out.String(cdr ? "cdr" : "ros1");
    out.Put(std::uint32_t{0});  // metadata: empty map
    out.End(at);
  }
}

void WriteStatistics(const std::vector<Pending>& order,
                     const std::vector<std::uint64_t>& per_channel, std::size_t chunks, Out& out) {
  const std::size_t at = out.Begin(kStatistics);
  out.Put(static_cast<std::uint64_t>(order.size()));
  out.Put(static_cast<std::uint16_t>(per_channel.size()));
  out.Put(static_cast<std::uint32_t>(per_channel.size()));
  out.Put(std::uint32_t{0});  // attachments
  out.Put(std::uint32_t{0});  // metadata
  out.Put(static_cast<std::uint32_t>(chunks));
  out.Put(static_cast<std::uint64_t>(order.empty() ? 0 : order.front().time_ns));
  out.Put(static_cast<std::uint64_t>(order.empty() ? 0 : order.back().time_ns));
  out.Put(static_cast<std::uint32_t>(per_channel.size() * 10));
  for (std::size_t t = 0; t < per_channel.size(); ++t) {
    out.Put(static_cast<std::uint16_t>(t + 1));
    out.Put(per_channel[t]);
  }
  out.End(at);
}

// Where the summary section and its summary offsets start (the footer's two fields).
struct SummaryStart {
  std::uint64_t summary = 0;
  std::uint64_t offsets = 0;
};

// The summary section (schemas, channels, statistics, chunk indexes), then a summary offset per
// group of it.
SummaryStart WriteSummary(const std::vector<MessageTable>& tables, const EncodingPlan& plan,
                          const std::vector<std::uint64_t>& per_channel, bool cdr,
                          McapEncoder& encoder) {
  Out& out = encoder.out();
  SummaryStart start;
  start.summary = out.size();
  struct Group {
    std::uint8_t opcode;
    std::uint64_t start;
    std::uint64_t length;
  };
  std::vector<Group> groups;
  auto group = [&](std::uint8_t opcode, const std::function<void()>& write) {
    const std::uint64_t begin = out.size();
    write();
    if (out.size() > begin) groups.push_back({opcode, begin, out.size() - begin});
  };
  group(kSchema, [&] { WriteSchemas(plan.schemas, out); });
  group(kChannel, [&] { WriteChannels(tables, cdr, out); });
  group(kStatistics, [&] { WriteStatistics(plan.order, per_channel, encoder.chunk_count(), out); });
  group(kChunkIndex, [&] { encoder.ChunkIndexes(); });
  start.offsets = out.size();
  for (const Group& g : groups) {
    const std::size_t at = out.Begin(kSummaryOffset);
    out.Put(g.opcode);
    out.Put(g.start);
    out.Put(g.length);
    out.End(at);
  }
  return start;
}

}  // namespace

std::string EncodeMcap(const std::vector<MessageTable>& tables, const McapWriteOptions& options) {
  if (options.compression != "" && options.compression != "zstd" && options.compression != "lz4") {
    throw Error("MCAP compression '" + options.compression + "' unknown: use \"\", zstd or lz4");
  }
  if (tables.size() > 65535) throw Error("MCAP: more than 65535 topics");
  if (options.message_encoding != "cdr" && options.message_encoding != "ros1") {
    throw Error("MCAP message encoding '" + options.message_encoding +
                "' unknown: use cdr or ros1");
  }
  const bool cdr = options.message_encoding == "cdr";
  const EncodingPlan plan = PlanEncoding(tables, cdr);

  std::string bytes(kMcapMagic, kMcapMagicSize);
  McapEncoder encoder(options, &bytes);
  Out& out = encoder.out();
  {
    const std::size_t at = out.Begin(kHeader);
    out.String(cdr ? "ros2" : "ros1");
    out.String("nav");
    out.End(at);
  }
  WriteSchemas(plan.schemas, out);
  WriteChannels(tables, cdr, out);

  std::vector<std::uint32_t> sequence(tables.size(), 0);
  std::vector<std::uint64_t> per_channel(tables.size(), 0);
  std::string message;
  for (const Pending& p : plan.order) {
    message.clear();
    plan.encoders[p.table](p.row, &message);
    encoder.Message(static_cast<std::uint16_t>(p.table + 1), sequence[p.table]++, p.time_ns,
                    message);
    ++per_channel[p.table];
  }
  encoder.Flush();
  {
    const std::uint32_t crc = Crc32(bytes);
    const std::size_t at = out.Begin(kDataEnd);
    out.Put(crc);
    out.End(at);
  }
  const SummaryStart summary = options.write_summary
                                   ? WriteSummary(tables, plan, per_channel, cdr, encoder)
                                   : SummaryStart{};
  // The footer's length is written up front (not patched by End) because the CRC covers it.
  out.Put(std::uint8_t{kFooter});
  out.Put(std::uint64_t{20});
  out.Put(summary.summary);
  out.Put(summary.offsets);
  // Summary CRC: from the summary's start through the footer's summary_offset_start field.
  const std::uint32_t summary_crc =
      summary.summary == 0
          ? 0
          : Crc32(std::string_view(bytes).substr(static_cast<std::size_t>(summary.summary)));
  out.Put(summary_crc);
  out.Raw(std::string_view(kMcapMagic, kMcapMagicSize));
  return bytes;
}

void WriteMcap(const std::string& path, const std::vector<MessageTable>& tables,
               const McapWriteOptions& options) {
  const std::string bytes = EncodeMcap(tables, options);
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  out.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
  if (!out) throw FileError(path, "cannot write");
}

}  // namespace nav
