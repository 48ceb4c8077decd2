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
namespace {

namespace fs = std::filesystem;

constexpr const char* kFormat = "rosbag2-sqlite3";

// ---------------------------------------------------------------------------------------------
// SQLite access

using namespace rosbag2_sqlite;  // NOLINT: Db, Statement, Prepare

// "file:" URI of a path: characters with a meaning in URIs are %-escaped.
std::string FileUri(const std::string& path, bool immutable) {
  std::string uri = "file:";
  for (const char c : fs::absolute(path).string()) {
    if (c == '%' || c == '?' || c == '#' || c == ' ') {
      static const char kHex[] = "0123456789ABCDEF";
      uri += '%';
      uri += kHex[(static_cast<unsigned char>(c) >> 4) & 15];
      uri += kHex[static_cast<unsigned char>(c) & 15];
    } else {
      uri += c;
    }
  }
  return uri + (immutable ? "?immutable=1" : "");
}

Db OpenReadOnly(const std::string& path) {
  sqlite3* raw = nullptr;
  const int rc = sqlite3_open_v2(FileUri(path, true).c_str(), &raw,
                                 SQLITE_OPEN_READONLY | SQLITE_OPEN_URI, nullptr);
  Db db(raw);
  if (rc != SQLITE_OK) {
    throw FileError(path, std::string("cannot open as SQLite3 database: ") +
                              (raw != nullptr ? sqlite3_errmsg(raw) : sqlite3_errstr(rc)));
  }
  return db;
}

// An in-memory database image (e.g. a zip member), read-only: SQLite never writes to `bytes`.
Db OpenReadOnlyBytes(const ByteView& file) {
  sqlite3* raw = nullptr;
  const int rc = sqlite3_open_v2(":memory:", &raw, SQLITE_OPEN_READWRITE, nullptr);
  Db db(raw);
  if (rc != SQLITE_OK) throw FileError(file.name, "SQLite3: cannot open an in-memory database");
  auto* data = reinterpret_cast<unsigned char*>(const_cast<char*>(file.bytes.data()));
  const auto size = static_cast<sqlite3_int64>(file.bytes.size());
  if (sqlite3_deserialize(db.get(), "main", data, size, size, SQLITE_DESERIALIZE_READONLY) !=
      SQLITE_OK) {
    throw FileError(file.name,
                    std::string("cannot open as SQLite3 database: ") + sqlite3_errmsg(db.get()));
  }
  return db;
}

std::string ColumnText(sqlite3_stmt* statement, int column) {
  const unsigned char* text = sqlite3_column_text(statement, column);
  return text == nullptr
             ? std::string()
             : std::string(reinterpret_cast<const char*>(text),
                           static_cast<std::size_t>(sqlite3_column_bytes(statement, column)));
}

bool HasTable(sqlite3* db, const std::string& table, const std::string& path) {
  Statement statement =
      Prepare(db, "SELECT 1 FROM sqlite_master WHERE type='table' AND name=?", path);
  sqlite3_bind_text(statement.get(), 1, table.c_str(), -1, SQLITE_TRANSIENT);
  const int rc = sqlite3_step(statement.get());
  if (rc != SQLITE_ROW && rc != SQLITE_DONE) {
    throw FileError(path, "SQLite3: " + std::string(sqlite3_errmsg(db)) +
                              " (reading the table list): not a readable rosbag2 database");
  }
  return rc == SQLITE_ROW;
}

struct DbTopic {
  std::int64_t id = 0;
  std::string name;
  std::string type;
  std::string serialization_format;
};

struct DbMessage {
  std::int64_t topic_id = 0;
  TimeNs timestamp = 0;
  std::size_t offset = 0;  // into Db3Contents::arena
  std::size_t size = 0;
};

struct Db3Contents {
  std::string path;
  std::vector<DbTopic> topics;
  std::map<std::string, std::pair<std::string, std::string>> definitions;  // type -> (enc, text)
  std::vector<DbMessage> messages;
  std::string arena;  // every message's bytes, back to back
};

// Reads the messages table in id order. When sqlite stops on a corrupt page, the scan resumes
// after ids 1, 2, 4, ... further on (another subtree of the table may still be readable); the
// ids jumped over are counted as unreadable rows.
void ReadMessages(sqlite3* db, Db3Contents& out, LogContents& contents) {
  std::int64_t next_id = std::numeric_limits<std::int64_t>::min();
  std::uint64_t failures = 0;
  std::string first_error;
  for (;;) {
    Statement statement =
        Prepare(db, "SELECT id, topic_id, timestamp, data FROM messages WHERE id >= ? ORDER BY id",
                out.path);
    sqlite3_bind_int64(statement.get(), 1, next_id);
    int rc = SQLITE_OK;
    while ((rc = sqlite3_step(statement.get())) == SQLITE_ROW) {
      const std::int64_t id = sqlite3_column_int64(statement.get(), 0);
      DbMessage message;
      message.topic_id = sqlite3_column_int64(statement.get(), 1);
      message.timestamp = sqlite3_column_int64(statement.get(), 2);
      const void* blob = sqlite3_column_blob(statement.get(), 3);
      const int size = sqlite3_column_bytes(statement.get(), 3);
      message.offset = out.arena.size();
      message.size = static_cast<std::size_t>(std::max(size, 0));
      if (blob != nullptr && size > 0)
        out.arena.append(static_cast<const char*>(blob), message.size);
      out.messages.push_back(message);
      // Never backwards (ids of another type in a damaged schema convert to any integer), and
      // no overflow at the largest id.
      if (id == std::numeric_limits<std::int64_t>::max()) {
        rc = SQLITE_DONE;
        break;
      }
      next_id = std::max(next_id, id + 1);
    }
    if (rc == SQLITE_DONE) break;
    // Corrupt or truncated: keep what was read, try further on.
    if (failures == 0) first_error = sqlite3_errmsg(db);
    ++failures;
    bool resumed = false;
    for (std::int64_t jump = 1; jump > 0 && jump < (std::int64_t{1} << 40); jump *= 2) {
      if (next_id == std::numeric_limits<std::int64_t>::min()) next_id = 0;
      if (next_id > std::numeric_limits<std::int64_t>::max() - jump) break;
      Statement probe =
          Prepare(db, "SELECT id FROM messages WHERE id >= ? ORDER BY id LIMIT 1", out.path);
      sqlite3_bind_int64(probe.get(), 1, next_id + jump);
      const int probe_rc = sqlite3_step(probe.get());
      if (probe_rc == SQLITE_ROW) {
        // Resume only further on: each retry then passes at least one row, so it ends.
        const std::int64_t found = sqlite3_column_int64(probe.get(), 0);
        resumed = found > next_id;
        if (resumed) next_id = found;
        break;
      }
      if (probe_rc == SQLITE_DONE) break;
    }
    if (!resumed) break;
  }
  if (failures > 0) {
    contents.skipped.Add(std::string(kFormat) + ": unreadable message rows", failures);
    contents.warnings.push_back(
        {"corrupt-database", out.path + ": SQLite3 could not read part of the messages table (" +
                                 first_error + "); the " + std::to_string(out.messages.size()) +
                                 " readable messages were kept"});
  }
}

// True when the schema (table list) can be read.
bool SchemaReadable(sqlite3* db) {
  sqlite3_stmt* raw = nullptr;
  if (sqlite3_prepare_v2(db, "SELECT count(*) FROM sqlite_master", -1, &raw, nullptr) !=
      SQLITE_OK) {
    return false;
  }
  Statement statement(raw);
  return sqlite3_step(statement.get()) == SQLITE_ROW;
}

// Reads one database; `open` opens it read-only (again when recovery needs a second connection).
Db3Contents ReadDb3(const std::string& path, const std::function<Db()>& open,
                    LogContents& contents) {
  Db3Contents out;
  out.path = path;
  Db db = open();
  if (!SchemaReadable(db.get())) {
    // A truncated file: its header counts more pages than the file holds, which SQLite treats as
    // corruption unless writable_schema is on (then it uses the pages that exist). The connection
    // stays read-only; nothing is written.
    const std::string first_error = sqlite3_errmsg(db.get());
    db = open();
    sqlite3_exec(db.get(), "PRAGMA writable_schema=ON", nullptr, nullptr, nullptr);
    if (!SchemaReadable(db.get())) {
      throw FileError(path, "SQLite3: " + first_error + ": not a readable rosbag2 database");
    }
    contents.warnings.push_back(
        {"corrupt-database", path + ": SQLite3 reports '" + first_error +
                                 "' (truncated file?): read in recovery mode, keeping every "
                                 "row SQLite can still read"});
  }
  if (!HasTable(db.get(), "topics", path) || !HasTable(db.get(), "messages", path)) {
    throw FileError(path, "SQLite3 database without the rosbag2 tables 'topics' and 'messages'");
  }
  {
    Statement statement =
        Prepare(db.get(), "SELECT id, name, type, serialization_format FROM topics", path);
    int rc = SQLITE_OK;
    while ((rc = sqlite3_step(statement.get())) == SQLITE_ROW) {
      out.topics.push_back({sqlite3_column_int64(statement.get(), 0),
                            ColumnText(statement.get(), 1), ColumnText(statement.get(), 2),
                            ColumnText(statement.get(), 3)});
    }
    if (rc != SQLITE_DONE) {
      throw FileError(path, "SQLite3: " + std::string(sqlite3_errmsg(db.get())) +
                                " (reading the topics table)");
    }
  }
  if (HasTable(db.get(), "message_definitions", path)) {
    Statement statement = Prepare(
        db.get(),
        "SELECT topic_type, encoding, encoded_message_definition FROM message_definitions", path);
    int rc = SQLITE_OK;
    while ((rc = sqlite3_step(statement.get())) == SQLITE_ROW) {
      out.definitions[ColumnText(statement.get(), 0)] = {ColumnText(statement.get(), 1),
                                                         ColumnText(statement.get(), 2)};
    }
    if (rc != SQLITE_DONE) {
      contents.warnings.push_back(
          {"corrupt-database", path + ": message_definitions table unreadable (" +
                                   sqlite3_errmsg(db.get()) + "): other sources used"});
    }
  }
  ReadMessages(db.get(), out, contents);
  return out;
}

// ---------------------------------------------------------------------------------------------
// zstd compression (rosbag2's compression_format: zstd)

// Decompresses a whole zstd stream (one or more frames; sizes may be unknown, as rosbag2's
// streaming FILE compression writes them). Output is capped at 32768 times the input (zstd's
// largest expansion) so a damaged size cannot exhaust memory. Throws naming the file.
std::string ZstdDecompressAll(const ByteView& file) {
  std::unique_ptr<ZSTD_DStream, decltype(&ZSTD_freeDStream)> stream(ZSTD_createDStream(),
                                                                    &ZSTD_freeDStream);
  if (!stream) throw FileError(file.name, "zstd: cannot create a decompression stream");
  ZSTD_initDStream(stream.get());
  const std::uint64_t cap = std::uint64_t{file.bytes.size()} * 32768 + (1u << 20);
  std::string out;
  ZSTD_inBuffer in{file.bytes.data(), file.bytes.size(), 0};
  std::size_t last = 1;
  while (in.pos < in.size) {
    const std::size_t chunk = ZSTD_DStreamOutSize();
    const std::size_t used = out.size();
    out.resize(used + chunk);
    ZSTD_outBuffer buffer{out.data() + used, chunk, 0};
    last = ZSTD_decompressStream(stream.get(), &buffer, &in);
    out.resize(used + buffer.pos);
    if (ZSTD_isError(last)) {
      throw FileErrorAtByte(
          file.name, in.pos,
          std::string("zstd: ") + ZSTD_getErrorName(last) + " (compressed rosbag2 file damaged?)");
    }
    if (out.size() > cap) throw FileError(file.name, "zstd: expands beyond any real database");
    if (buffer.pos == 0 && in.pos == in.size) break;
  }
  if (last != 0) {
    throw FileErrorAtByte(file.name, file.bytes.size(),
                          "zstd stream ends early (file cut off?): decompress what is left with "
                          "`zstd -d` and read the .db3");
  }
  return out;
}

// rosbag2 MESSAGE compression: each message's data is one zstd frame. A message that does not
// decompress is skipped and counted.
void DecompressMessages(Db3Contents& db, LogContents& contents) {
  std::string arena;
  std::vector<DbMessage> kept;
  kept.reserve(db.messages.size());
  std::uint64_t failed = 0;
  std::string buffer;
  for (const DbMessage& message : db.messages) {
    const std::string_view data = std::string_view(db.arena).substr(message.offset, message.size);
    const unsigned long long size = ZSTD_getFrameContentSize(data.data(), data.size());
    if (size == ZSTD_CONTENTSIZE_ERROR || size == ZSTD_CONTENTSIZE_UNKNOWN ||
        size > std::uint64_t{data.size()} * 32768 + 65536) {
      ++failed;
      continue;
    }
    // Decompressed into a buffer that grows with the real output (DecompressZstd), not to the
    // size the frame header claims.
    std::string error;
    if (!DecompressZstd(data, static_cast<std::size_t>(size), &buffer, &error) ||
        buffer.size() != size) {
      ++failed;
      continue;
    }
    DbMessage out = message;
    out.offset = arena.size();
    out.size = buffer.size();
    arena += buffer;
    kept.push_back(out);
  }
  if (failed > 0) {
    contents.skipped.Add(std::string(kFormat) + ": message not decompressible (zstd)", failed);
    contents.warnings.push_back({"rosbag2-bad-compressed-message",
                                 db.path + ": " + std::to_string(failed) +
                                     " zstd-compressed messages do not decompress: skipped"});
  }
  db.messages = std::move(kept);
  db.arena = std::move(arena);
}

// ---------------------------------------------------------------------------------------------
// Resolving the files of a recording

struct Recording {
  std::string folder;
  bool has_metadata = false;
  Rosbag2Metadata metadata;
  std::string metadata_path;
  std::vector<std::string> files;
};

std::string ReadText(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw FileError(path, "cannot open");
  std::ostringstream text;
  text << in.rdbuf();
  return text.str();
}

// Storage files of a folder without metadata.yaml, in split order (name_0, name_1, ..., name_10).
std::vector<std::string> StorageFilesIn(const std::string& folder) {
  std::vector<std::string> files;
  std::error_code error;
  for (const fs::directory_entry& entry : fs::directory_iterator(folder, error)) {
    const std::string name = entry.path().filename().string();
    if (entry.is_regular_file(error) && (EndsWith(name, ".db3") || EndsWith(name, ".mcap"))) {
      files.push_back(entry.path().string());
    }
  }
  auto split_index = [](const std::string& path) {
    const std::string stem = fs::path(path).stem().string();
    const std::size_t underscore = stem.rfind('_');
    if (underscore == std::string::npos) return std::make_pair(stem, -1L);
    try {
      return std::make_pair(stem.substr(0, underscore), std::stol(stem.substr(underscore + 1)));
    } catch (const std::exception&) {
      return std::make_pair(stem, -1L);
    }
  };
  std::sort(files.begin(), files.end(), [&](const std::string& a, const std::string& b) {
    return split_index(a) < split_index(b);
  });
  return files;
}

Recording FindRecording(const std::string& path, LogContents& contents) {
  Recording recording;
  std::error_code error;
  if (!fs::exists(path, error)) throw FileError(path, "does not exist");
  std::string metadata_path;
  if (fs::is_directory(path, error)) {
    recording.folder = path;
    metadata_path = (fs::path(path) / "metadata.yaml").string();
  } else if (fs::path(path).filename() == "metadata.yaml") {
    recording.folder = fs::path(path).parent_path().string();
    metadata_path = path;
  } else {
    // One storage file given: read it alone.
    recording.folder = fs::path(path).parent_path().string();
    recording.files.push_back(path);
    const fs::path sibling =
        fs::path(recording.folder.empty() ? "." : recording.folder) / "metadata.yaml";
    if (!fs::exists(sibling, error)) {
      contents.warnings.push_back(
          {"rosbag2-no-metadata", path + ": no metadata.yaml next to it: read without it (message "
                                         "counts not cross-checked)"});
    } else {
      contents.warnings.push_back(
          {"rosbag2-single-file", path + ": read alone; give its folder to read every split file "
                                         "listed in metadata.yaml and cross-check counts"});
    }
    return recording;
  }
  if (fs::exists(metadata_path, error)) {
    recording.has_metadata = true;
    recording.metadata_path = metadata_path;
    recording.metadata = ParseRosbag2Metadata(ReadText(metadata_path), metadata_path);
    for (const std::string& relative : recording.metadata.relative_file_paths) {
      // Old rosbag2 versions stored "<folder>/<file>"; try the path as given, then its name.
      fs::path candidate = fs::path(recording.folder) / relative;
      if (!fs::exists(candidate, error)) {
        candidate = fs::path(recording.folder) / fs::path(relative).filename();
      }
      if (!fs::exists(candidate, error)) {
        contents.warnings.push_back(
            {"rosbag2-missing-file", metadata_path + ": lists " + relative +
                                         ", which is missing: the other files are read"});
        contents.skipped.Add(std::string(kFormat) + ": missing split file");
        continue;
      }
      recording.files.push_back(candidate.string());
    }
    if (recording.files.empty()) {
      throw FileError(metadata_path,
                      "none of the storage files it lists (relative_file_paths) "
                      "exists in " +
                          recording.folder);
    }
    return recording;
  }
  recording.files = StorageFilesIn(path);
  if (recording.files.empty()) {
    throw FileError(path, "not a rosbag2 recording: no metadata.yaml and no .db3 or .mcap file");
  }
  contents.warnings.push_back(
      {"rosbag2-no-metadata", path + ": no metadata.yaml: read its " +
                                  std::to_string(recording.files.size()) +
                                  " storage file(s) without it (counts not cross-checked)"});
  return recording;
}

// ---------------------------------------------------------------------------------------------
// Definitions

// Makes `type` (pkg/msg/Type) known to `registry`: from the bag's message_definitions, else
// nav's built-ins, else .msg files. Throws naming the type, the topic and --msg-path.
void ResolveType(const std::string& type, const std::string& topic, const Db3Contents& db,
                 const std::vector<std::string>& msg_paths, MessageRegistry& registry,
                 LogContents& contents) {
  const std::string name = NormaliseRosTypeName(type);
  auto embedded = db.definitions.find(type);
  if (embedded == db.definitions.end()) embedded = db.definitions.find(name);
  if (embedded != db.definitions.end()) {
    const auto& [encoding, text] = embedded->second;
    if (encoding == "ros2msg" && !text.empty()) {
      registry.AddConnectionDefinition(name, text,
                                       db.path + ": message_definitions (" + type + ")");
      registry.CheckComplete(name);
      return;
    }
    contents.warnings.push_back(
        {"rosbag2-definition-encoding",
         db.path + ": message definition of " + type + " has encoding '" + encoding +
             "' (nav reads ros2msg): built-in types and --msg-path folders used instead"});
  }
  try {
    registry.CheckComplete(name);
    return;
  } catch (const Error&) {
  }
  try {
    registry.LoadFromPaths(name, msg_paths);
  } catch (const Error& error) {
    const std::size_t slash = name.find('/');
    const std::string file = slash == std::string::npos ? name + ".msg"
                                                        : name.substr(0, slash) + "/msg/" +
                                                              name.substr(slash + 1) + ".msg";
    throw FileError(db.path, "topic " + topic + ": no message definition for type " + type +
                                 (db.definitions.empty() ? " (the bag has no message_definitions "
                                                           "table)"
                                                         : " (not in the bag's "
                                                           "message_definitions)") +
                                 " and it is not a built-in standard type; give the folder "
                                 "holding " +
                                 file + " with --msg-path DIR (" + error.what() + ")");
  }
}

// One topic merged over split files.
struct TopicData {
  std::string type;
  std::string first_file;
  std::vector<RawMessage> messages;
};

// Merges the topics of `databases` (split files) by name and decodes them into tables.
void DecodeDatabases(const std::vector<Db3Contents>& databases,
                     const std::vector<std::string>& msg_paths,
                     std::map<std::string, std::uint64_t>& read_counts, std::uint64_t& total,
                     LogContents& contents) {
  MessageRegistry registry(RosDialect::kRos2);
  AddRos2StandardTypes(registry);
  std::map<std::string, TopicData> topics;
  std::vector<std::string> order;                  // topic names in order of first appearance
  std::map<std::string, std::string> definitions;  // topic -> concatenated text
  for (const Db3Contents& db : databases) {
    std::map<std::int64_t, std::string> topic_names;
    for (const DbTopic& topic : db.topics) {
      topic_names[topic.id] = topic.name;
      if (topics.find(topic.name) == topics.end()) order.push_back(topic.name);
      TopicData& data = topics[topic.name];
      if (data.first_file.empty()) data.first_file = db.path;
      if (!data.type.empty() && data.type != topic.type) {
        throw FileError(db.path, "topic " + topic.name + " has type " + topic.type + " here but " +
                                     data.type + " in " + data.first_file);
      }
      data.type = topic.type;
      if (topic.serialization_format != "cdr") {
        throw FileError(db.path, "topic " + topic.name + " has serialization_format '" +
                                     topic.serialization_format + "': nav reads cdr");
      }
    }
    std::uint64_t orphans = 0;
    for (const DbMessage& message : db.messages) {
      const auto name = topic_names.find(message.topic_id);
      if (name == topic_names.end()) {
        ++orphans;
        continue;
      }
      topics[name->second].messages.push_back(
          {message.timestamp, std::string_view(db.arena).substr(message.offset, message.size)});
      ++read_counts[name->second];
      ++total;
    }
    if (orphans > 0) {
      contents.skipped.Add(std::string(kFormat) + ": message of unknown topic_id", orphans);
    }
  }
  // A type without a definition: an error when no topic with messages can be decoded (nothing
  // would be read); otherwise the other topics are kept and that topic's messages are skipped,
  // counted and reported with the same text (a bag recorded with -a holds /rosout etc.).
  std::vector<std::pair<std::string, std::size_t>> missing;  // error text, messages
  std::size_t decodable_topics = 0;
  for (const Db3Contents& db : databases) {
    for (const DbTopic& topic : db.topics) {
      if (definitions.count(topic.name) != 0) continue;
      const TopicData& data = topics[topic.name];
      try {
        ResolveType(topic.type, topic.name, db, msg_paths, registry, contents);
        definitions[topic.name] = Ros2FullDefinition(registry, topic.type);
        if (!data.messages.empty()) ++decodable_topics;
      } catch (const Error& error) {
        definitions[topic.name] = "";
        if (data.messages.empty()) {
          contents.warnings.push_back(
              {"rosbag2-no-definition", std::string(error.what()) + " (topic has no messages)"});
        } else {
          missing.emplace_back(error.what(), data.messages.size());
        }
      }
    }
  }
  if (!missing.empty() && decodable_topics == 0) throw Error(missing.front().first);
  for (const auto& [what, count] : missing) {
    contents.warnings.push_back(
        {"rosbag2-no-definition", what + ": its " + std::to_string(count) + " messages skipped"});
    contents.skipped.Add(std::string(kFormat) + ": message of a type without definition", count);
  }
  for (const std::string& name : order) {
    const auto def = definitions.find(name);
    if (def == definitions.end()) continue;  // from MCAP storage: already decoded
    TopicData& data = topics[name];
    MessageTable table;
    table.source_file = data.first_file;
    table.topic = name;
    table.message_type = data.type;
    table.message_definition = def->second;
    if (def->second.empty()) continue;  // no definition: reported above
    {
      const CdrCodec codec(registry, data.type);
      codec.PrepareTable(table);
      DecodeTopicMessages(
          [&codec](std::string_view bytes, TimeNs time, MessageTable& t, std::string* error) {
            return codec.AppendRow(bytes, time, t, error);
          },
          codec.type(), data.messages, kFormat, table, contents);
    }
    contents.tables.push_back(std::move(table));
  }
}

void CrossCheckCounts(const Recording& recording,
                      const std::map<std::string, std::uint64_t>& read_counts, std::uint64_t total,
                      LogContents& contents) {
  if (!recording.has_metadata) return;
  const Rosbag2Metadata& metadata = recording.metadata;
  if (metadata.message_count != total) {
    contents.warnings.push_back(
        {"rosbag2-count-mismatch", recording.metadata_path + ": message_count " +
                                       std::to_string(metadata.message_count) + " but " +
                                       std::to_string(total) + " messages were read"});
  }
  for (const Rosbag2Metadata::Topic& topic : metadata.topics) {
    const auto it = read_counts.find(topic.name);
    const std::uint64_t read = it == read_counts.end() ? 0 : it->second;
    if (read != topic.message_count) {
      contents.warnings.push_back(
          {"rosbag2-count-mismatch", recording.metadata_path + ": topic " + topic.name + " has " +
                                         std::to_string(topic.message_count) +
                                         " messages in metadata.yaml but " + std::to_string(read) +
                                         " were read"});
    }
  }
}

void AppendMcapContents(LogContents&& part, LogContents& contents) {
  contents.warnings.insert(contents.warnings.end(), part.warnings.begin(), part.warnings.end());
  contents.skipped.Merge(part.skipped);
  for (MessageTable& table : part.tables) {
    auto same = std::find_if(contents.tables.begin(), contents.tables.end(),
                             [&](const MessageTable& t) { return t.topic == table.topic; });
    if (same == contents.tables.end()) {
      contents.tables.push_back(std::move(table));
      continue;
    }
    // Concatenate rows of the same topic from the next split file (files are in time order).
    same->record_time_ns.insert(same->record_time_ns.end(), table.record_time_ns.begin(),
                                table.record_time_ns.end());
    for (Column& column : table.columns) {
      Column* target = same->Find(column.name);
      if (target == nullptr) continue;
      target->numbers.insert(target->numbers.end(), column.numbers.begin(), column.numbers.end());
      target->texts.insert(target->texts.end(), column.texts.begin(), column.texts.end());
    }
    for (Column& column : same->columns) {
      if (column.kind == Column::Kind::kNumber) {
        column.numbers.resize(same->record_time_ns.size(), kNaN);
      } else {
        column.texts.resize(same->record_time_ns.size());
      }
    }
  }
}

}  // namespace

LogContents ReadRosbag2(const std::string& path_or_folder,
                        const std::vector<std::string>& msg_paths) {
  LogContents contents;
  contents.format = kFormat;
  const Recording recording = FindRecording(path_or_folder, contents);
  std::string compression_mode;  // "", "FILE" or "MESSAGE" (zstd)
  if (recording.has_metadata && !recording.metadata.compression_mode.empty()) {
    compression_mode = ToUpper(recording.metadata.compression_mode);
    if (recording.metadata.compression_format != "zstd" ||
        (compression_mode != "FILE" && compression_mode != "MESSAGE")) {
      throw FileError(recording.metadata_path,
                      "compressed rosbag2 recording (compression_mode " +
                          recording.metadata.compression_mode + ", format " +
                          recording.metadata.compression_format +
                          ") is not supported: nav reads zstd FILE and MESSAGE compression");
    }
  }
  std::vector<Db3Contents> databases;
  std::map<std::string, std::uint64_t> read_counts;  // for the metadata cross-check
  std::uint64_t total = 0;
  for (const std::string& file : recording.files) {
    contents.files.push_back(file);
    if (EndsWith(file, ".mcap")) {
      const FileBytes bytes(file);
      LogContents part = ReadMcap(bytes.view(), msg_paths);
      for (const MessageTable& table : part.tables) {
        read_counts[table.topic] += table.size();
        total += table.size();
      }
      AppendMcapContents(std::move(part), contents);
      contents.format = "rosbag2-mcap";
      continue;
    }
    if (compression_mode == "FILE" || EndsWith(file, ".zstd")) {
      // The whole database is one zstd stream: decompress it into memory and read it there.
      const FileBytes compressed(file);
      const std::string decompressed = ZstdDecompressAll(compressed.view());
      const ByteView image{file, decompressed};
      databases.push_back(ReadDb3(
          file, [&image] { return OpenReadOnlyBytes(image); }, contents));
    } else {
      databases.push_back(ReadDb3(
          file, [&file] { return OpenReadOnly(file); }, contents));
    }
    if (compression_mode == "MESSAGE") DecompressMessages(databases.back(), contents);
  }

  DecodeDatabases(databases, msg_paths, read_counts, total, contents);
  CrossCheckCounts(recording, read_counts, total, contents);
  return contents;
}

LogContents ReadRosbag2Db3(const ByteView& file, const std::vector<std::string>& msg_paths) {
  LogContents contents;
  contents.format = kFormat;
  contents.files.push_back(file.name);
  std::vector<Db3Contents> databases;
  databases.push_back(ReadDb3(
      file.name, [&file] { return OpenReadOnlyBytes(file); }, contents));
  std::map<std::string, std::uint64_t> read_counts;
  std::uint64_t total = 0;
  DecodeDatabases(databases, msg_paths, read_counts, total, contents);
  return contents;
}

}  // namespace nav
