#include "nav/io/ros1/ros1_bag.h"

#include <algorithm>
#include <cstdint>
#include <cstdio>
#include <map>
#include <memory>
#include <numeric>

#if defined(__linux__)
#include <sys/mman.h>
#endif

#include "nav/core/error.h"
#include "nav/io/codecs/decompress.h"
#include "nav/io/codecs/message_definition.h"
#include "nav/io/codecs/ros1_serialization.h"
#include "nav/io/ros1/ros1_bag_records.h"

namespace nav {
namespace {

using ros1_bag::Field;
using ros1_bag::Record;
using ros1_bag::RecordStatus;

// A chunk declaring more than this uncompressed is treated as corrupt (rosbag's default is 768
// KiB).
constexpr std::uint64_t kMaxChunkBytes = std::uint64_t{1} << 30;

struct Connection {
  std::uint32_t id = 0;
  std::string topic;
  std::string type;
  int table = -1;              // index into tables_; -1 when the connection cannot be decoded
  int decoder = -1;            // index into decoders_
  std::uint64_t expected = 0;  // messages the index lists
  std::uint64_t decode_failures = 0;
  std::string first_failure;
};

struct ChunkInfo {
  std::uint64_t position = 0;
  std::vector<std::pair<std::uint32_t, std::uint32_t>> counts;  // (connection, messages)
};

class BagReader {
 public:
  BagReader(const ByteView& bag, const Ros1BagReadOptions& options)
      : bag_(bag), bytes_(bag.bytes), options_(options) {}

  LogContents Read() {
    contents_.files = {bag_.name};
    contents_.format = "ros1-bag";
    ReadBagHeader();
    std::string why;
    if (ReadIndex(&why)) {
      ReadChunksFromIndex();
    } else {
      Scan(why);
    }
    Finish();
    return std::move(contents_);
  }

 private:
  [[noreturn]] void Fail(std::uint64_t offset, const std::string& what) const {
    throw FileErrorAtByte(bag_.name, offset, what);
  }

  void ReadBagHeader() {
    if (bytes_.empty()) Fail(0, "empty file, expected a ROS1 bag (\"#ROSBAG V2.0\")");
    if (bytes_.substr(0, ros1_bag::kMagic.size()) != ros1_bag::kMagic) {
      if (bytes_.substr(0, 9) == "#ROSBAG V") {
        const std::string_view line =
            bytes_.substr(0, std::min<std::size_t>(bytes_.find('\n'), 20));
        Fail(0, "bag version '" + std::string(line.substr(9)) +
                    "' is not supported (expected a ROS1 bag of version 2.0)");
      }
      Fail(0, "not a ROS1 bag: expected \"#ROSBAG V2.0\" at the start");
    }
    const std::uint64_t offset = ros1_bag::kMagic.size();
    ros1_bag::RecordRead read = ros1_bag::ReadRecordAt(bytes_, offset);
    Record& record = read.record;
    if (read.status == RecordStatus::kEnd)
      Fail(offset, "file ends after the magic line: no bag header");
    if (read.status == RecordStatus::kBadHeader)
      Fail(offset, "bad bag header record: " + read.error);
    if (read.status == RecordStatus::kTruncated)
      Fail(offset, "bag header record cut off: " + read.error);
    if (record.op != ros1_bag::kOpBagHeader) {
      Fail(offset, "expected the bag header record (op 3), found op " + std::to_string(record.op));
    }
    if (!ros1_bag::FieldValue(record.fields, "index_pos", &index_pos_) ||
        !ros1_bag::FieldValue(record.fields, "chunk_count", &chunk_count_) ||
        !ros1_bag::FieldValue(record.fields, "conn_count", &conn_count_)) {
      Fail(offset, "bag header lacks index_pos, conn_count or chunk_count");
    }
    data_start_ = record.end;
  }

  bool ReadIndex(std::string* why) {
    if (index_pos_ == 0) {
      *why = "index missing (index_pos is 0: the recording was not closed)";
      return false;
    }
    // An empty bag's index (no connections, no chunks) is empty: index_pos is the file size.
    const bool empty_index = index_pos_ == bytes_.size() && chunk_count_ == 0 && conn_count_ == 0;
    if (index_pos_ < data_start_ || (index_pos_ >= bytes_.size() && !empty_index)) {
      *why = "index missing (index_pos " + std::to_string(index_pos_) + " is past the end of the " +
             std::to_string(bytes_.size()) + "-byte file: it was cut off)";
      return false;
    }
    std::vector<ChunkInfo> chunks;
    std::vector<Record> connections;
    std::uint64_t offset = index_pos_;
    while (true) {
      ros1_bag::RecordRead read = ros1_bag::ReadRecordAt(bytes_, offset);
      Record& record = read.record;
      if (read.status == RecordStatus::kEnd) break;
      if (read.status != RecordStatus::kOk) {
        *why = "index corrupt at byte " + std::to_string(offset) + " (" + read.error + ")";
        return false;
      }
      if (record.op == ros1_bag::kOpConnection) {
        connections.push_back(std::move(record));
      } else if (record.op == ros1_bag::kOpChunkInfo) {
        ChunkInfo info;
        std::uint32_t count = 0;
        if (!ros1_bag::FieldValue(record.fields, "chunk_pos", &info.position) ||
            !ros1_bag::FieldValue(record.fields, "count", &count) ||
            record.data.size() != std::uint64_t{count} * 8) {
          *why = "index corrupt at byte " + std::to_string(offset) + " (bad chunk info record)";
          return false;
        }
        for (std::uint32_t i = 0; i < count; ++i) {
          std::uint32_t pair[2];
          std::memcpy(pair, record.data.data() + 8 * i, 8);
          info.counts.emplace_back(pair[0], pair[1]);
        }
        if (info.position < data_start_ || info.position >= index_pos_ ||
            (!chunks.empty() && info.position <= chunks.back().position)) {
          *why = "index corrupt at byte " + std::to_string(offset) + " (chunk position " +
                 std::to_string(info.position) + " out of order or range)";
          return false;
        }
        chunks.push_back(std::move(info));
      } else {
        *why = "index corrupt at byte " + std::to_string(offset) + " (unexpected record op " +
               std::to_string(record.op) + ")";
        return false;
      }
      offset = record.end;
    }
    if (chunks.size() != chunk_count_ || connections.size() != conn_count_) {
      *why = "index incomplete (lists " + std::to_string(chunks.size()) + " of " +
             std::to_string(chunk_count_) + " chunks and " + std::to_string(connections.size()) +
             " of " + std::to_string(conn_count_) + " connections)";
      return false;
    }
    for (const Record& record : connections) AddConnection(record);
    for (const ChunkInfo& chunk : chunks) {
      for (const auto& [id, count] : chunk.counts) {
        if (Connection* connection = FindConnection(id)) connection->expected += count;
      }
    }
    ReserveRows();
    chunks_ = std::move(chunks);
    return true;
  }

  void ReadChunksFromIndex() {
    for (const ChunkInfo& chunk : chunks_) {
      std::uint64_t expected = 0;
      for (const auto& entry : chunk.counts) expected += entry.second;
      ros1_bag::RecordRead read = ros1_bag::ReadRecordAt(bytes_, chunk.position);
      Record& record = read.record;
      std::uint64_t found = 0;
      // The index says where the chunk ends (the next chunk, the index): a chunk whose lengths
      // run past the file is corrupt here, not truncated.
      if (read.status == RecordStatus::kOk && record.op == ros1_bag::kOpChunk) {
        found = ProcessChunk(record, false);
      } else {
        contents_.skipped.Add("corrupt chunk");
        Warn("ros1-corrupt-chunk",
             "chunk at byte " + std::to_string(chunk.position) + " is unreadable (" +
                 (read.error.empty() ? "not a chunk record" : read.error) + ")");
      }
      if (found < expected) {
        contents_.skipped.Add("message lost in a damaged chunk", expected - found);
      }
    }
  }

  void Scan(const std::string& why) {
    std::uint64_t offset = data_start_;
    std::size_t chunks = 0;
    while (true) {
      ros1_bag::RecordRead read = ros1_bag::ReadRecordAt(bytes_, offset);
      Record& record = read.record;
      if (read.status == RecordStatus::kEnd) break;
      if (read.status == RecordStatus::kTruncated && !read.data_truncated &&
          FindNextChunk(offset + 1) >= bytes_.size()) {
        // The file ends inside a record's header (no chunk follows): a recording cut off.
        contents_.skipped.Add("truncated record");
        Warn("ros1-truncated", "file ends inside the record at byte " + std::to_string(offset) +
                                   " (" + read.error + ")");
        break;
      }
      if (read.usable()) {
        if (record.op == ros1_bag::kOpChunk) {
          ++chunks;
          ProcessChunk(record, read.data_truncated);
          // Without an index the message counts are unknown: extrapolate from the first chunk
          // so that columns are allocated once rather than grown by doubling.
          if (chunks == 1)
            ReserveExtrapolated(static_cast<double>(bytes_.size()) /
                                static_cast<double>(record.end));
        } else if (record.op == ros1_bag::kOpConnection) {
          AddConnection(record);
        } else if (record.op == ros1_bag::kOpMessageData) {
          ProcessMessage(record);
        } else if (record.op != ros1_bag::kOpIndexData && record.op != ros1_bag::kOpChunkInfo) {
          contents_.skipped.Add("record of unknown kind");
        }
        if (read.data_truncated && record.op != ros1_bag::kOpChunk) {
          contents_.skipped.Add(record.op == ros1_bag::kOpMessageData ? "truncated message record"
                                                                      : "truncated index record");
          Warn("ros1-truncated",
               "file ends inside a record at byte " + std::to_string(offset) + ": " + read.error);
        }
        if (read.data_truncated) break;
        offset = record.end;
        continue;
      }
      // Unreadable bytes: look for the next chunk record and carry on from there.
      const std::uint64_t next = FindNextChunk(offset + 1);
      contents_.skipped.Add("bad record");
      Warn("ros1-bad-record",
           "unreadable record at byte " + std::to_string(offset) + " (" + read.error + "); " +
               (next < bytes_.size()
                    ? "resumed at the chunk at byte " + std::to_string(next) + " (" +
                          std::to_string(next - offset) + " bytes skipped)"
                    : "no readable chunk follows: the rest of the file (" +
                          std::to_string(bytes_.size() - offset) + " bytes) is lost"));
      if (next >= bytes_.size()) break;
      offset = next;
    }
    Warn("ros1-index-missing", why + ": scanned " + std::to_string(chunks) + " chunks");
  }

  // The offset of the next record at or after `from` that reads as a chunk, or the file size.
  std::uint64_t FindNextChunk(std::uint64_t from) const {
    static constexpr std::string_view kOpField("op=\x05", 4);
    std::size_t hit = bytes_.find(kOpField, from);
    while (hit != std::string_view::npos) {
      // The op field's length (7) precedes it; the record starts up to a few fields earlier.
      const std::uint64_t earliest = hit >= 256 + from ? hit - 256 : from;
      for (std::uint64_t start = hit >= 8 ? hit - 8 : 0; start + 1 > earliest; --start) {
        ros1_bag::RecordRead read = ros1_bag::ReadRecordAt(bytes_, start);
        Record& record = read.record;
        if (read.usable() && record.op == ros1_bag::kOpChunk &&
            record.header.data() <= bytes_.data() + hit &&
            record.header.data() + record.header.size() > bytes_.data() + hit) {
          return start;
        }
        if (start == 0) break;
      }
      hit = bytes_.find(kOpField, hit + 1);
    }
    return bytes_.size();
  }

  // Decodes the records of one chunk; returns the number of messages found in it.
  std::uint64_t ProcessChunk(const Record& record, bool data_truncated) {
    const std::string where = "chunk at byte " + std::to_string(record.offset);
    const Field* compression = ros1_bag::FindField(record.fields, "compression");
    std::uint32_t size = 0;
    if (compression == nullptr || !ros1_bag::FieldValue(record.fields, "size", &size)) {
      contents_.skipped.Add("corrupt chunk");
      Warn("ros1-corrupt-chunk", where + " lacks its compression or size field");
      return 0;
    }
    if (size > kMaxChunkBytes) {
      contents_.skipped.Add("corrupt chunk");
      Warn("ros1-corrupt-chunk", where + " claims " + std::to_string(size) +
                                     " bytes uncompressed (over the 1 GiB limit)");
      return 0;
    }
    std::string_view data;
    std::string error;
    bool complete = !data_truncated;
    if (compression->value == "none") {
      data = record.data;
      if (!data_truncated && data.size() != size) {
        error = "its size field says " + std::to_string(size) + " bytes but it holds " +
                std::to_string(data.size());
        complete = false;
      }
    } else if (compression->value == "bz2" || compression->value == "lz4") {
      const bool ok = compression->value == "bz2"
                          ? DecompressBz2(record.data, size, &buffer_, &error)
                          : DecompressLz4Frame(record.data, size, &buffer_, &error);
      complete = complete && ok;
      data = buffer_;
    } else {
      contents_.skipped.Add("chunk with unknown compression");
      Warn("ros1-unknown-compression", where + " uses compression '" +
                                           std::string(compression->value) +
                                           "' (nav reads none, bz2 and lz4)");
      return 0;
    }
    std::uint64_t messages = 0;
    std::uint64_t offset = 0;
    ros1_bag::RecordRead& read = inner_read_;
    while (true) {
      ros1_bag::ReadRecordInto(data, offset, &read);
      const Record& inner = read.record;
      if (read.status == RecordStatus::kEnd) break;
      if (read.status != RecordStatus::kOk) {
        if (complete) {
          contents_.skipped.Add("bad record in chunk");
          Warn("ros1-bad-record", where + ": unreadable record at chunk byte " +
                                      std::to_string(offset) + " (" + read.error +
                                      "); the rest of the chunk is lost");
        } else if (read.data_truncated && inner.op == ros1_bag::kOpMessageData) {
          contents_.skipped.Add("truncated message record");
        }
        break;
      }
      if (inner.op == ros1_bag::kOpMessageData) {
        ++messages;
        ++message_records_;
        message_record_bytes_ += inner.end - offset;
        ProcessMessage(inner);
      } else if (inner.op == ros1_bag::kOpConnection) {
        AddConnection(inner);
      } else {
        contents_.skipped.Add("record of unknown kind");
      }
      offset = inner.end;
    }
    if (!complete) {
      contents_.skipped.Add(data_truncated ? "truncated chunk" : "corrupt chunk");
      const std::uint64_t lost_bytes = size > offset ? size - offset : 0;
      std::string estimate;
      if (message_records_ > 0 && lost_bytes > 0) {
        // Lost messages ~ lost bytes / mean message record size so far.
        estimate = ", about " +
                   std::to_string((lost_bytes * message_records_ + message_record_bytes_ / 2) /
                                  message_record_bytes_) +
                   " messages by their mean size";
      }
      Warn(data_truncated ? "ros1-truncated" : "ros1-corrupt-chunk",
           where + (data_truncated ? " is cut off by the end of the file" : " is damaged") +
               (error.empty() ? "" : " (" + error + ")") + ": kept " + std::to_string(messages) +
               " messages, lost " + std::to_string(lost_bytes) + " of its " + std::to_string(size) +
               " bytes" + estimate);
    }
    return messages;
  }

  void ProcessMessage(const Record& record) {
    std::uint32_t id = 0;
    TimeNs time_ns = 0;
    if (!ros1_bag::FieldValue(record.fields, "conn", &id) ||
        !ros1_bag::TimeFieldValue(record.fields, "time", &time_ns)) {
      contents_.skipped.Add("bad message record");
      return;
    }
    Connection* connection = FindConnection(id);
    if (connection == nullptr) {
      contents_.skipped.Add("message of unknown connection");
      return;
    }
    if (connection->table < 0) {
      contents_.skipped.Add("message of undecodable connection");
      return;
    }
    MessageTable& table = contents_.tables[static_cast<std::size_t>(connection->table)];
    if (!decoders_[static_cast<std::size_t>(connection->decoder)].Decode(record.data, table,
                                                                         &error_)) {
      contents_.skipped.Add("message not matching its definition");
      if (connection->decode_failures++ == 0) {
        char when[32];
        std::snprintf(when, sizeof(when), "%lld.%09lld",
                      static_cast<long long>(time_ns / kNanosPerSecond),
                      static_cast<long long>(time_ns % kNanosPerSecond));
        connection->first_failure =
            "the message of record time " + std::string(when) + " s: " + error_;
      }
      return;
    }
    table.record_time_ns.push_back(time_ns);
  }

  Connection* FindConnection(std::uint32_t id) {
    if (id < connection_by_id_.size() && connection_by_id_[id] >= 0) {
      return &connections_[static_cast<std::size_t>(connection_by_id_[id])];
    }
    return nullptr;
  }

  void AddConnection(const Record& record) {
    std::uint32_t id = 0;
    std::vector<Field> fields;
    if (!ros1_bag::FieldValue(record.fields, "conn", &id) ||
        !ros1_bag::ParseFields(record.data, &fields)) {
      contents_.skipped.Add("bad connection record");
      Warn("ros1-bad-connection",
           "unreadable connection record at byte " + std::to_string(record.offset));
      return;
    }
    if (FindConnection(id) != nullptr) return;
    if (id > 1000000) {
      contents_.skipped.Add("bad connection record");
      Warn("ros1-bad-connection", "connection id " + std::to_string(id) + " is implausible");
      return;
    }
    const Field* topic = ros1_bag::FindField(record.fields, "topic");
    const Field* type = ros1_bag::FindField(fields, "type");
    const Field* md5 = ros1_bag::FindField(fields, "md5sum");
    const Field* definition = ros1_bag::FindField(fields, "message_definition");
    Connection connection;
    connection.id = id;
    if (topic == nullptr) topic = ros1_bag::FindField(fields, "topic");  // the data has it too
    connection.topic = topic != nullptr ? std::string(topic->value) : std::string();
    connection.type = type != nullptr ? std::string(type->value) : std::string();
    const std::string definition_text =
        definition != nullptr ? std::string(definition->value) : std::string();
    const std::string source = bag_.name + ": connection " + std::to_string(id) + " (" +
                               connection.topic + ", " + connection.type + ")";
    try {
      if (connection.type.empty()) throw Error("the connection record has no message type");
      MessageRegistry registry(RosDialect::kRos1);
      if (!definition_text.empty()) {
        registry.AddConnectionDefinition(connection.type, definition_text, source);
      }
      if (!options_.msg_paths.empty()) {
        registry.LoadFromPaths(connection.type, options_.msg_paths);
      }
      registry.CheckComplete(connection.type);
      const std::string computed = registry.Ros1Md5(connection.type);
      if (md5 != nullptr && md5->value.size() == 32 && md5->value != computed) {
        Warn("ros1-md5-mismatch", source + ": md5sum " + std::string(md5->value) +
                                      " differs from its definition's " + computed +
                                      " (decoding with the embedded definition)");
      }
      connection.table = TableFor(connection, definition_text.empty()
                                                  ? registry.Ros1FullDefinition(connection.type)
                                                  : definition_text);
      MessageTable& table = contents_.tables[static_cast<std::size_t>(connection.table)];
      const std::string key = std::to_string(connection.table) + "\n" + computed;
      auto cached = decoder_by_key_.find(key);
      if (cached == decoder_by_key_.end()) {
        decoders_.emplace_back(registry, connection.type, table);
        cached = decoder_by_key_.emplace(key, static_cast<int>(decoders_.size() - 1)).first;
      }
      connection.decoder = cached->second;
    } catch (const Error& error) {
      connection.table = -1;
      Warn("ros1-undecodable-connection",
           source + " cannot be decoded; its messages are skipped: " + error.what());
    }
    if (connection_by_id_.size() <= id) connection_by_id_.resize(id + 1, -1);
    connection_by_id_[id] = static_cast<int>(connections_.size());
    connections_.push_back(std::move(connection));
  }

  int TableFor(const Connection& connection, const std::string& definition) {
    for (std::size_t i = 0; i < contents_.tables.size(); ++i) {
      const MessageTable& table = contents_.tables[i];
      if (table.topic == connection.topic && table.message_type == connection.type) {
        return static_cast<int>(i);
      }
    }
    for (const MessageTable& table : contents_.tables) {
      if (table.topic == connection.topic) {
        Warn("ros1-topic-types", "topic " + connection.topic + " carries both " +
                                     table.message_type + " and " + connection.type +
                                     ": one table per type");
        break;
      }
    }
    MessageTable table;
    table.source_file = bag_.name;
    table.topic = connection.topic;
    table.message_type = connection.type;
    table.message_definition = definition;
    contents_.tables.push_back(std::move(table));
    return static_cast<int>(contents_.tables.size() - 1);
  }

  // Reserves the columns of the tables for the messages the index lists. The counts come from
  // the file, so each table's reservation is capped (ReserveCapped).
  void ReserveRows() {
    std::vector<std::uint64_t> rows(contents_.tables.size(), 0);
    for (const Connection& connection : connections_) {
      if (connection.table >= 0)
        rows[static_cast<std::size_t>(connection.table)] += connection.expected;
    }
    for (std::size_t i = 0; i < rows.size(); ++i) {
      MessageTable& table = contents_.tables[i];
      ReserveCapped(
          table, static_cast<double>(table.record_time_ns.size()) + static_cast<double>(rows[i]));
      PrefaultColumns(table);  // the index's counts (capped): at most twice the file's size
    }
  }

  // Without an index: the first chunk's counts scaled to the file.
  void ReserveExtrapolated(double scale) {
    for (MessageTable& table : contents_.tables) {
      ReserveCapped(table, static_cast<double>(table.size()) * scale * 1.02 + 16);
    }
  }

  // Reserves `rows` rows in every column of `table`, capped so that counts claimed by the file
  // (an index listing billions of messages, an unrepresentative first chunk) cannot reserve more
  // than twice the file's size for one table (8 bytes per value and column); past the cap the
  // columns grow with the messages actually present.
  void ReserveCapped(MessageTable& table, double rows) const {
    const std::size_t cap = 2 * bytes_.size() / (8 * (table.columns.size() + 1));
    const std::size_t wanted =
        rows < static_cast<double>(cap) ? static_cast<std::size_t>(rows) : cap;
    table.record_time_ns.reserve(wanted);
    for (Column& column : table.columns) {
      if (column.kind == Column::Kind::kNumber) {
        column.numbers.reserve(wanted);
      } else {
        column.texts.reserve(wanted);
      }
    }
  }

  // The reserved columns of a large table are usually one stretch of fresh memory that the
  // decoder fills completely: map it in one call (madvise MADV_POPULATE_WRITE, Linux 5.14; a hint
  // whose failure changes nothing) instead of taking one page fault per 4 KiB while decoding
  // (docs/benchmarks.md, "ROS1 bags and nav closed-form (2026-12-25)"). Only when the span is
  // mostly the columns themselves. (MADV_HUGEPAGE does not help here: malloc's chunk headers
  // touch every 2 MiB of the span before the columns are filled.)
  static void PrefaultColumns(const MessageTable& table) {
#if defined(__linux__) && defined(MADV_POPULATE_WRITE)
    constexpr std::uintptr_t kPage = 4096;
    std::uintptr_t low = UINTPTR_MAX;
    std::uintptr_t high = 0;
    std::uintptr_t reserved = 0;
    const auto add = [&](const void* data, std::size_t bytes) {
      if (data == nullptr || bytes == 0) return;
      const auto begin = reinterpret_cast<std::uintptr_t>(data);
      low = std::min(low, begin);
      high = std::max(high, begin + bytes);
      reserved += bytes;
    };
    add(table.record_time_ns.data(), table.record_time_ns.capacity() * sizeof(TimeNs));
    for (const Column& column : table.columns) {
      if (column.kind == Column::Kind::kNumber) {
        add(column.numbers.data(), column.numbers.capacity() * sizeof(double));
      } else {
        add(column.texts.data(), column.texts.capacity() * sizeof(std::string));
      }
    }
    const std::uintptr_t begin = (low + kPage - 1) & ~(kPage - 1);
    const std::uintptr_t end = high & ~(kPage - 1);
    if (reserved < (std::uintptr_t{1} << 20) || end <= begin ||
        high - low > reserved + reserved / 2)
      return;
    ::madvise(reinterpret_cast<void*>(begin), end - begin, MADV_POPULATE_WRITE);
#else
    (void)table;
#endif
  }

  void Finish() {
    for (const Connection& connection : connections_) {
      if (connection.decode_failures > 0) {
        Warn("ros1-bad-message", bag_.name + ": topic " + connection.topic + ": " +
                                     std::to_string(connection.decode_failures) +
                                     " messages do not match their definition (first: " +
                                     connection.first_failure + ")");
      }
    }
    for (MessageTable& table : contents_.tables) SortByRecordTime(table);
  }

  static void SortByRecordTime(MessageTable& table) {
    const std::vector<TimeNs>& times = table.record_time_ns;
    if (std::is_sorted(times.begin(), times.end())) return;
    std::vector<std::size_t> order(times.size());
    std::iota(order.begin(), order.end(), std::size_t{0});
    std::stable_sort(order.begin(), order.end(),
                     [&](std::size_t a, std::size_t b) { return times[a] < times[b]; });
    const auto permute = [&](auto& values) {
      using Values = std::decay_t<decltype(values)>;
      Values sorted;
      sorted.reserve(values.size());
      for (std::size_t index : order) sorted.push_back(std::move(values[index]));
      values = std::move(sorted);
    };
    permute(table.record_time_ns);
    for (Column& column : table.columns) {
      if (column.kind == Column::Kind::kNumber) {
        permute(column.numbers);
      } else {
        permute(column.texts);
      }
    }
  }

  void Warn(const std::string& code, const std::string& message) {
    contents_.warnings.push_back({code, message});
  }

  const ByteView& bag_;
  std::string_view bytes_;
  const Ros1BagReadOptions& options_;
  LogContents contents_;
  std::uint64_t index_pos_ = 0;
  std::uint32_t chunk_count_ = 0;
  std::uint32_t conn_count_ = 0;
  std::uint64_t data_start_ = 0;
  std::vector<ChunkInfo> chunks_;
  std::vector<Connection> connections_;
  std::vector<int> connection_by_id_;
  std::vector<Ros1Decoder> decoders_;
  std::map<std::string, int> decoder_by_key_;
  std::uint64_t message_records_ = 0;       // message records read so far
  std::uint64_t message_record_bytes_ = 0;  // and their bytes
  std::string buffer_;                      // the current decompressed chunk
  ros1_bag::RecordRead inner_read_;         // the record being read in a chunk (storage reused)
  std::string error_;
};

}  // namespace

bool LooksLikeRos1Bag(std::string_view bytes) { return bytes.substr(0, 9) == "#ROSBAG V"; }

LogContents ReadRos1Bag(const ByteView& bag, const Ros1BagReadOptions& options) {
  return BagReader(bag, options).Read();
}

}  // namespace nav
