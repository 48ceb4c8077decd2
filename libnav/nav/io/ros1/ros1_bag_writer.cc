#include "nav/io/ros1/ros1_bag_writer.h"

#include <bzlib.h>
#include <lz4frame.h>

#include <algorithm>
#include <cerrno>
#include <cstdio>
#include <cstring>
#include <limits>
#include <map>

#include "nav/core/error.h"
#include "nav/io/codecs/message_definition.h"
#include "nav/io/codecs/ros1_serialization.h"
#include "nav/io/codecs/ros_standard_types.h"
#include "nav/io/ros1/ros1_bag_records.h"

namespace nav {
namespace {

struct ConnectionOut {
  std::uint32_t id = 0;
  std::string header;  // the connection record's header (op, conn, topic)
  std::string data;    // its data: topic, type, md5sum, message_definition
};

struct IndexEntry {
  TimeNs time_ns = 0;
  std::uint32_t offset = 0;  // of the message record inside the uncompressed chunk
};

std::string Compress(std::string_view data, Ros1Compression compression) {
  if (compression == Ros1Compression::kBz2) {
    // bzip2's bound: 1% + 600 bytes over the input.
    unsigned int size = static_cast<unsigned int>(data.size() + data.size() / 100 + 600);
    std::string out(size, '\0');
    const int status = BZ2_bzBuffToBuffCompress(out.data(), &size, const_cast<char*>(data.data()),
                                                static_cast<unsigned int>(data.size()), 9, 0, 0);
    if (status != BZ_OK)
      throw Error("bz2 compression failed (status " + std::to_string(status) + ")");
    out.resize(size);
    return out;
  }
  LZ4F_preferences_t preferences{};
  preferences.frameInfo.blockSizeID = LZ4F_max4MB;
  std::string out(LZ4F_compressFrameBound(data.size(), &preferences), '\0');
  const std::size_t size =
      LZ4F_compressFrame(out.data(), out.size(), data.data(), data.size(), &preferences);
  if (LZ4F_isError(size))
    throw Error(std::string("lz4 compression failed: ") + LZ4F_getErrorName(size));
  out.resize(size);
  return out;
}

const char* CompressionName(Ros1Compression compression) {
  switch (compression) {
    case Ros1Compression::kBz2:
      return "bz2";
    case Ros1Compression::kLz4:
      return "lz4";
    default:
      return "none";
  }
}

class BagWriter {
 public:
  BagWriter(const std::vector<MessageTable>& tables, const Ros1BagWriteOptions& options)
      : tables_(tables), options_(options) {}

  std::string Write() {
    PrepareConnections();
    out_.append(ros1_bag::kMagic);
    const std::size_t header_at = out_.size();
    WriteBagHeader(0, &out_);  // rewritten at the end with the index position
    // All messages in record-time order (stable: a table's rows keep their order on ties).
    std::vector<std::pair<std::size_t, std::size_t>> order;  // (table, row)
    for (std::size_t t = 0; t < tables_.size(); ++t) {
      for (std::size_t row = 0; row < tables_[t].record_time_ns.size(); ++row) {
        order.emplace_back(t, row);
      }
    }
    std::stable_sort(order.begin(), order.end(), [&](const auto& a, const auto& b) {
      return tables_[a.first].record_time_ns[a.second] < tables_[b.first].record_time_ns[b.second];
    });
    std::vector<bool> connection_written(tables_.size(), false);
    std::string message;
    for (const auto& [t, row] : order) {
      if (!connection_written[t]) {
        ros1_bag::AppendRecord(&chunk_, connections_[t].header, connections_[t].data);
        connection_written[t] = true;
      }
      const TimeNs time_ns = tables_[t].record_time_ns[row];
      message.clear();
      encoders_[t].Encode(tables_[t], row, &message);
      std::string header;
      ros1_bag::AppendField(&header, "op", static_cast<std::uint8_t>(ros1_bag::kOpMessageData));
      ros1_bag::AppendField(&header, "conn", connections_[t].id);
      ros1_bag::AppendTimeField(&header, "time", time_ns);
      chunk_index_[connections_[t].id].push_back(
          {time_ns, static_cast<std::uint32_t>(chunk_.size())});
      chunk_start_ = std::min(chunk_start_, time_ns);
      chunk_end_ = std::max(chunk_end_, time_ns);
      ros1_bag::AppendRecord(&chunk_, header, message);
      if (chunk_.size() >= options_.chunk_size) CloseChunk();
    }
    CloseChunk();
    const std::uint64_t index_pos = out_.size();
    for (const ConnectionOut& connection : connections_) {
      ros1_bag::AppendRecord(&out_, connection.header, connection.data);
    }
    for (const std::string& info : chunk_infos_) out_.append(info);
    std::string bag_header;
    WriteBagHeader(index_pos, &bag_header);
    out_.replace(header_at, bag_header.size(), bag_header);
    return std::move(out_);
  }

 private:
  void PrepareConnections() {
    for (std::size_t t = 0; t < tables_.size(); ++t) {
      const MessageTable& table = tables_[t];
      const std::string where = "table of topic '" + table.topic + "'";
      if (table.message_type.empty()) throw Error(where + " has no message type");
      if (table.record_time_ns.size() != table.size()) {
        throw Error(where + " has " + std::to_string(table.record_time_ns.size()) +
                    " record times for " + std::to_string(table.size()) +
                    " rows: the bag writer needs one record time per message");
      }
      MessageRegistry registry(RosDialect::kRos1);
      if (!table.message_definition.empty()) {
        registry.AddConnectionDefinition(table.message_type, table.message_definition,
                                         where + " message_definition");
      }
      AddRos1KnownTypes(registry);
      registry.CheckComplete(table.message_type);
      ConnectionOut connection;
      connection.id = static_cast<std::uint32_t>(t);
      ros1_bag::AppendField(&connection.header, "op",
                            static_cast<std::uint8_t>(ros1_bag::kOpConnection));
      ros1_bag::AppendField(&connection.header, "conn", connection.id);
      ros1_bag::AppendField(&connection.header, "topic", table.topic);
      ros1_bag::AppendField(&connection.data, "topic", table.topic);
      ros1_bag::AppendField(&connection.data, "type", table.message_type);
      ros1_bag::AppendField(&connection.data, "md5sum", registry.Ros1Md5(table.message_type));
      ros1_bag::AppendField(&connection.data, "message_definition",
                            registry.Ros1FullDefinition(table.message_type));
      ros1_bag::AppendField(&connection.data, "callerid", std::string_view("/nav"));
      ros1_bag::AppendField(&connection.data, "latching", std::string_view("0"));
      connections_.push_back(std::move(connection));
      encoders_.emplace_back(registry, table.message_type, table);
    }
  }

  void WriteBagHeader(std::uint64_t index_pos, std::string* out) const {
    std::string header;
    ros1_bag::AppendField(&header, "index_pos", index_pos);
    ros1_bag::AppendField(&header, "conn_count", static_cast<std::uint32_t>(connections_.size()));
    ros1_bag::AppendField(&header, "chunk_count", static_cast<std::uint32_t>(chunk_infos_.size()));
    ros1_bag::AppendField(&header, "op", static_cast<std::uint8_t>(ros1_bag::kOpBagHeader));
    // Padding with spaces: header + data are kBagHeaderBytes, as rosbag writes it.
    const std::size_t padding = ros1_bag::kBagHeaderBytes - header.size();
    ros1_bag::AppendRecord(out, header, std::string(padding, ' '));
  }

  void CloseChunk() {
    if (chunk_index_.empty()) return;
    const std::uint64_t chunk_pos = out_.size();
    std::string header;
    ros1_bag::AppendField(&header, "compression",
                          std::string_view(CompressionName(options_.compression)));
    ros1_bag::AppendField(&header, "op", static_cast<std::uint8_t>(ros1_bag::kOpChunk));
    ros1_bag::AppendField(&header, "size", static_cast<std::uint32_t>(chunk_.size()));
    if (options_.compression == Ros1Compression::kNone) {
      ros1_bag::AppendRecord(&out_, header, chunk_);
    } else {
      ros1_bag::AppendRecord(&out_, header, Compress(chunk_, options_.compression));
    }
    // Index data per connection: ver 1, then (time, offset) per message.
    std::string info_data;
    for (const auto& [id, entries] : chunk_index_) {
      std::string index_header;
      ros1_bag::AppendField(&index_header, "op", static_cast<std::uint8_t>(ros1_bag::kOpIndexData));
      ros1_bag::AppendField(&index_header, "ver", std::uint32_t{1});
      ros1_bag::AppendField(&index_header, "conn", id);
      ros1_bag::AppendField(&index_header, "count", static_cast<std::uint32_t>(entries.size()));
      std::string index_data;
      for (const IndexEntry& entry : entries) {
        const std::uint32_t secs = static_cast<std::uint32_t>(entry.time_ns / kNanosPerSecond);
        const std::uint32_t nsecs = static_cast<std::uint32_t>(entry.time_ns % kNanosPerSecond);
        index_data.append(reinterpret_cast<const char*>(&secs), 4);
        index_data.append(reinterpret_cast<const char*>(&nsecs), 4);
        index_data.append(reinterpret_cast<const char*>(&entry.offset), 4);
      }
      ros1_bag::AppendRecord(&out_, index_header, index_data);
      const std::uint32_t count = static_cast<std::uint32_t>(entries.size());
      info_data.append(reinterpret_cast<const char*>(&id), 4);
      info_data.append(reinterpret_cast<const char*>(&count), 4);
    }
    std::string info_header;
    ros1_bag::AppendField(&info_header, "op", static_cast<std::uint8_t>(ros1_bag::kOpChunkInfo));
    ros1_bag::AppendField(&info_header, "ver", std::uint32_t{1});
    ros1_bag::AppendField(&info_header, "chunk_pos", chunk_pos);
    ros1_bag::AppendTimeField(&info_header, "start_time", chunk_start_);
    ros1_bag::AppendTimeField(&info_header, "end_time", chunk_end_);
    ros1_bag::AppendField(&info_header, "count", static_cast<std::uint32_t>(chunk_index_.size()));
    std::string info;
    ros1_bag::AppendRecord(&info, info_header, info_data);
    chunk_infos_.push_back(std::move(info));
    chunk_.clear();
    chunk_index_.clear();
    chunk_start_ = std::numeric_limits<TimeNs>::max();
    chunk_end_ = std::numeric_limits<TimeNs>::min();
  }

  const std::vector<MessageTable>& tables_;
  const Ros1BagWriteOptions& options_;
  std::vector<ConnectionOut> connections_;
  std::vector<Ros1Encoder> encoders_;
  std::string out_;
  std::string chunk_;
  std::map<std::uint32_t, std::vector<IndexEntry>> chunk_index_;
  TimeNs chunk_start_ = std::numeric_limits<TimeNs>::max();
  TimeNs chunk_end_ = std::numeric_limits<TimeNs>::min();
  std::vector<std::string> chunk_infos_;
};

}  // namespace

std::string WriteRos1Bag(const std::vector<MessageTable>& tables,
                         const Ros1BagWriteOptions& options) {
  return BagWriter(tables, options).Write();
}

void WriteRos1BagFile(const std::string& path, const std::vector<MessageTable>& tables,
                      const Ros1BagWriteOptions& options) {
  const std::string bytes = WriteRos1Bag(tables, options);
  std::FILE* file = std::fopen(path.c_str(), "wb");
  if (file == nullptr) throw FileError(path, std::string("cannot create: ") + std::strerror(errno));
  const bool ok = std::fwrite(bytes.data(), 1, bytes.size(), file) == bytes.size();
  if (std::fclose(file) != 0 || !ok) throw FileError(path, "cannot write the bag");
}

}  // namespace nav
