// WriteRosbag2: tables as a rosbag2 recording (nav/io/ros2/rosbag2.h).
#include "nav/io/ros2/rosbag2.h"

#include <sqlite3.h>
#include <zstd.h>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <functional>
#include <limits>
#include <map>
#include <memory>
#include <sstream>

#include "nav/core/error.h"
#include "nav/core/strings.h"
#include "nav/io/codecs/cdr.h"
#include "nav/io/codecs/decompress.h"
#include "nav/io/codecs/message_definition.h"
#include "nav/io/codecs/ros2_standard_types.h"
#include "nav/io/file_bytes.h"
#include "nav/io/ros2/mcap.h"
#include "nav/io/ros2/ros_topic_decoder.h"
#include "nav/io/ros2/sqlite_handles.h"

namespace nav {

// ---------------------------------------------------------------------------------------------
// Writing

namespace {

namespace fs = std::filesystem;
using namespace rosbag2_sqlite;  // NOLINT: Db, Statement, Prepare

void Exec(sqlite3* db, const std::string& sql, const std::string& path) {
  char* message = nullptr;
  if (sqlite3_exec(db, sql.c_str(), nullptr, nullptr, &message) != SQLITE_OK) {
    const std::string what = message != nullptr ? message : "unknown error";
    sqlite3_free(message);
    throw FileError(path, "SQLite3: " + what + " (in: " + sql + ")");
  }
}

void Step(sqlite3* db, sqlite3_stmt* statement, const std::string& path) {
  if (sqlite3_step(statement) != SQLITE_DONE) {
    throw FileError(path, "SQLite3: " + std::string(sqlite3_errmsg(db)));
  }
  sqlite3_reset(statement);
}

struct OutMessage {
  TimeNs time_ns;
  std::size_t table;
  std::size_t row;
};

struct FileSummary {
  std::string name;
  TimeNs start_ns = 0;
  TimeNs end_ns = 0;
  std::uint64_t count = 0;
};

std::string MetadataYaml(const std::vector<MessageTable>& tables,
                         const std::vector<std::uint64_t>& counts,
                         const std::vector<FileSummary>& files) {
  TimeNs start = files.empty() ? 0 : files.front().start_ns;
  TimeNs end = start;
  std::uint64_t total = 0;
  for (const FileSummary& file : files) {
    start = std::min(start, file.start_ns);
    end = std::max(end, file.end_ns);
    total += file.count;
  }
  std::ostringstream y;
  y << "rosbag2_bagfile_information:\n"
    << "  version: 5\n"
    << "  storage_identifier: sqlite3\n"
    << "  duration:\n    nanoseconds: " << (end - start) << "\n"
    << "  starting_time:\n    nanoseconds_since_epoch: " << start << "\n"
    << "  message_count: " << total << "\n"
    << "  topics_with_message_count:\n";
  for (std::size_t i = 0; i < tables.size(); ++i) {
    y << "    - topic_metadata:\n"
      << "        name: " << tables[i].topic << "\n"
      << "        type: " << Ros2TypeName(tables[i].message_type) << "\n"
      << "        serialization_format: cdr\n"
      << "        offered_qos_profiles: \"\"\n"
      << "      message_count: " << counts[i] << "\n";
  }
  y << "  compression_format: \"\"\n  compression_mode: \"\"\n  relative_file_paths:\n";
  for (const FileSummary& file : files) y << "    - " << file.name << "\n";
  y << "  files:\n";
  for (const FileSummary& file : files) {
    y << "    - path: " << file.name << "\n"
      << "      starting_time:\n        nanoseconds_since_epoch: " << file.start_ns << "\n"
      << "      duration:\n        nanoseconds: " << (file.end_ns - file.start_ns) << "\n"
      << "      message_count: " << file.count << "\n";
  }
  return y.str();
}

}  // namespace

void WriteRosbag2(const std::string& folder, const std::vector<MessageTable>& tables,
                  const Rosbag2WriteOptions& options) {
  std::error_code error;
  fs::create_directories(folder, error);
  if (error) throw FileError(folder, "cannot create folder: " + error.message());
  const std::string metadata_path = (fs::path(folder) / "metadata.yaml").string();
  if (fs::exists(metadata_path, error)) {
    throw FileError(folder, "already holds a rosbag2 recording (metadata.yaml)");
  }
  std::string base = fs::path(folder).filename().string();
  if (base.empty()) base = fs::path(folder).parent_path().filename().string();

  // Codecs and the merged time order of every message.
  std::vector<CdrCodec> codecs;
  std::vector<CdrCodec::RowEncoder> encoders;
  std::vector<std::string> definitions;
  std::vector<OutMessage> order;
  for (std::size_t t = 0; t < tables.size(); ++t) {
    const MessageTable& table = tables[t];
    const MessageRegistry registry = RegistryForTable(table, RosDialect::kRos2);
    codecs.emplace_back(registry, table.message_type);
    definitions.push_back(Ros2FullDefinition(registry, table.message_type));
    if (table.record_time_ns.size() != table.size()) {
      throw Error("topic " + table.topic + ": record_time_ns has " +
                  std::to_string(table.record_time_ns.size()) + " values for " +
                  std::to_string(table.size()) + " rows: a bag needs a time per message");
    }
    for (std::size_t row = 0; row < table.size(); ++row) {
      order.push_back({table.record_time_ns[row], t, row});
    }
  }
  for (std::size_t t = 0; t < tables.size(); ++t)
    encoders.push_back(codecs[t].BindForEncoding(tables[t]));
  std::stable_sort(order.begin(), order.end(),
                   [](const OutMessage& a, const OutMessage& b) { return a.time_ns < b.time_ns; });

  std::vector<FileSummary> files;
  std::vector<std::uint64_t> counts(tables.size(), 0);
  std::size_t next = 0;
  std::string bytes;
  do {
    FileSummary summary;
    summary.name = base + "_" + std::to_string(files.size()) + ".db3";
    const std::string path = (fs::path(folder) / summary.name).string();
    fs::remove(path, error);
    sqlite3* raw = nullptr;
    if (sqlite3_open_v2(path.c_str(), &raw, SQLITE_OPEN_READWRITE | SQLITE_OPEN_CREATE, nullptr) !=
        SQLITE_OK) {
      const std::string what = raw != nullptr ? sqlite3_errmsg(raw) : "out of memory";
      sqlite3_close_v2(raw);
      throw FileError(path, "cannot create SQLite3 database: " + what);
    }
    Db db(raw);
    Exec(db.get(), "PRAGMA journal_mode=OFF; PRAGMA synchronous=OFF; BEGIN;", path);
    Exec(db.get(),
         "CREATE TABLE schema(schema_version INTEGER PRIMARY KEY,ros_distro TEXT NOT NULL);"
         "CREATE TABLE metadata(id INTEGER PRIMARY KEY,metadata_version INTEGER NOT NULL,"
         "metadata TEXT NOT NULL);"
         "CREATE TABLE topics(id INTEGER PRIMARY KEY,name TEXT NOT NULL,type TEXT NOT NULL,"
         "serialization_format TEXT NOT NULL,offered_qos_profiles TEXT NOT NULL);"
         "CREATE TABLE messages(id INTEGER PRIMARY KEY,topic_id INTEGER NOT NULL,"
         "timestamp INTEGER NOT NULL, data BLOB NOT NULL);"
         "CREATE INDEX timestamp_idx ON messages (timestamp ASC);",
         path);
    {
      Statement schema = Prepare(db.get(), "INSERT INTO schema VALUES (3, ?)", path);
      sqlite3_bind_text(schema.get(), 1, options.ros_distro.c_str(), -1, SQLITE_TRANSIENT);
      Step(db.get(), schema.get(), path);
    }
    if (options.write_message_definitions) {
      Exec(db.get(),
           "CREATE TABLE message_definitions(id INTEGER PRIMARY KEY,topic_type TEXT NOT NULL,"
           "encoding TEXT NOT NULL,encoded_message_definition TEXT NOT NULL,"
           "type_description_hash TEXT NOT NULL);",
           path);
      Statement insert = Prepare(db.get(),
                                 "INSERT INTO message_definitions (topic_type, encoding, "
                                 "encoded_message_definition, type_description_hash) VALUES "
                                 "(?, 'ros2msg', ?, '')",
                                 path);
      std::vector<std::string> written;
      for (std::size_t t = 0; t < tables.size(); ++t) {
        const std::string type = Ros2TypeName(tables[t].message_type);
        if (std::find(written.begin(), written.end(), type) != written.end()) continue;
        written.push_back(type);
        sqlite3_bind_text(insert.get(), 1, type.c_str(), -1, SQLITE_TRANSIENT);
        sqlite3_bind_text(insert.get(), 2, definitions[t].c_str(), -1, SQLITE_TRANSIENT);
        Step(db.get(), insert.get(), path);
      }
    }
    {
      Statement insert = Prepare(db.get(),
                                 "INSERT INTO topics (id, name, type, serialization_format, "
                                 "offered_qos_profiles) VALUES (?, ?, ?, 'cdr', '')",
                                 path);
      for (std::size_t t = 0; t < tables.size(); ++t) {
        const std::string type = Ros2TypeName(tables[t].message_type);
        sqlite3_bind_int64(insert.get(), 1, static_cast<std::int64_t>(t + 1));
        sqlite3_bind_text(insert.get(), 2, tables[t].topic.c_str(), -1, SQLITE_TRANSIENT);
        sqlite3_bind_text(insert.get(), 3, type.c_str(), -1, SQLITE_TRANSIENT);
        Step(db.get(), insert.get(), path);
      }
    }
    Statement insert = Prepare(
        db.get(), "INSERT INTO messages (topic_id, timestamp, data) VALUES (?, ?, ?)", path);
    const std::size_t stop =
        options.max_messages_per_file == 0
            ? order.size()
            : std::min<std::size_t>(order.size(), next + options.max_messages_per_file);
    if (next < stop) summary.start_ns = summary.end_ns = order[next].time_ns;
    for (; next < stop; ++next) {
      const OutMessage& message = order[next];
      bytes.clear();
      encoders[message.table].Encode(message.row, &bytes);
      sqlite3_bind_int64(insert.get(), 1, static_cast<std::int64_t>(message.table + 1));
      sqlite3_bind_int64(insert.get(), 2, message.time_ns);
      sqlite3_bind_blob(insert.get(), 3, bytes.data(), static_cast<int>(bytes.size()),
                        SQLITE_TRANSIENT);
      Step(db.get(), insert.get(), path);
      summary.end_ns = std::max(summary.end_ns, message.time_ns);
      summary.start_ns = std::min(summary.start_ns, message.time_ns);
      ++summary.count;
      ++counts[message.table];
    }
    insert.reset();
    Exec(db.get(), "COMMIT;", path);
    files.push_back(summary);
  } while (next < order.size());

  std::ofstream out(metadata_path, std::ios::binary);
  out << MetadataYaml(tables, counts, files);
  if (!out) throw FileError(metadata_path, "cannot write");
}

}  // namespace nav
