// ReadLogs: sniff each path by its bytes and hand it to the reader of its format; LoadDrive adds
// the format-neutral assembly (nav/io/assembly/drive_assembler.cc).
#include "nav/io/assembly/load.h"

#include <algorithm>
#include <exception>
#include <filesystem>
#include <memory>
#include <string_view>

#include "nav/core/error.h"
#include "nav/core/strings.h"
#include "nav/io/archives/zip_archive.h"
#include "nav/io/assembly/field_aliases.h"
#include "nav/io/file_bytes.h"
#include "nav/io/ros1/ros1_bag.h"
#include "nav/io/ros2/mcap.h"
#include "nav/io/ros2/rosbag2.h"
#include "nav/io/text/csv.h"
#include "nav/io/text/nmea_log.h"

namespace nav {
namespace {

constexpr std::string_view kSqliteMagic = "SQLite format 3";

const char* const kExpected =
    "expected a ROS1 bag (#ROSBAG V2.0), a zip archive, an MCAP file, a rosbag2 folder or .db3 "
    "(SQLite), a CSV export or an NMEA text log";

enum class Format { kRos1Bag, kZip, kMcap, kSqlite, kNmeaText, kCsv, kUnknown };

Format Sniff(std::string_view bytes) {
  if (LooksLikeRos1Bag(bytes)) return Format::kRos1Bag;  // "#ROSBAG V" (the reader checks 2.0)
  if (LooksLikeZip(bytes)) return Format::kZip;
  if (StartsWith(bytes, std::string_view(kMcapMagic, kMcapMagicSize))) return Format::kMcap;
  if (StartsWith(bytes, kSqliteMagic)) return Format::kSqlite;
  if (LooksLikeNmeaLog(bytes)) return Format::kNmeaText;
  if (LooksLikeCsv(bytes)) return Format::kCsv;
  return Format::kUnknown;
}

}  // namespace

void AppendLogContents(LogContents&& part, LogContents& all) {
  for (std::string& file : part.files) all.files.push_back(std::move(file));
  if (all.format.empty()) {
    all.format = part.format;
  } else if (all.format.find(part.format) == std::string::npos) {
    all.format += "+" + part.format;
  }
  for (MessageTable& table : part.tables) all.tables.push_back(std::move(table));
  for (Warning& warning : part.warnings) all.warnings.push_back(std::move(warning));
  all.skipped.Merge(part.skipped);
}

namespace {

// The CSV columns AssembleDrive reads (ColumnsRead::kForAssembly).
std::vector<bool> CsvColumnsForAssembly(const std::vector<CsvColumnSketch>& columns) {
  std::vector<bool> stored(columns.size(), true);
  std::vector<std::string_view> numeric_names;
  for (const CsvColumnSketch& column : columns) {
    if (!column.text) numeric_names.push_back(column.name);
  }
  const bool named_clock = HasNamedClock(numeric_names);
  if (!named_clock) return stored;  // the clock is found by content, among every numeric column
  for (std::size_t c = 0; c < columns.size(); ++c) {
    stored[c] = columns[c].sentence_like || IsAssemblyColumn(columns[c].name);
  }
  return stored;
}

LogContents ReadBytes(const ByteView& view, const LoadOptions& options, ColumnsRead columns,
                      int depth);

// A zip member worth reading: not a directory, not empty, not macOS metadata (those two are named
// in `skipped`).
bool WantedZipMember(const ByteView& zip, const std::string& name, std::uint64_t size,
                     std::vector<Warning>& skipped) {
  if (EndsWith(name, "/")) return false;
  if (StartsWith(name, "__MACOSX/") || size == 0) {
    skipped.push_back(
        {"zip-member-skipped", zip.name + ":" + name + ": skipped (empty or macOS metadata)"});
    return false;
  }
  return true;
}

// A zip archive (patel-avish donut.zip holds donut.bag): every member is sniffed and read like a
// file, one at a time; members of no known format (README, __MACOSX resource forks) are skipped
// with a warning. An archive cut off (no central directory) or with a damaged member is read
// again from its local headers (RecoverZipMembers): what inflates before the cut or the damage is
// kept, as a file cut off there, and a `zip-damaged` warning says what was lost; when nothing can
// be recovered the archive's error stands.
LogContents ReadZip(const ByteView& view, const LoadOptions& options, ColumnsRead columns,
                    int depth) {
  if (depth > 1) throw FileError(view.name, "zip archive nested inside another archive");
  LogContents all;
  std::vector<Warning> skipped_members, recovered;
  const auto read_member = [&](const FileBytes& bytes) {
    if (Sniff(bytes.bytes()) == Format::kUnknown) {
      skipped_members.push_back(
          {"zip-member-skipped", bytes.name() + ": skipped (not a log format)"});
      return;
    }
    AppendLogContents(ReadBytes(bytes.view(), options, columns, depth + 1), all);
  };
  // The archive's own errors (listing, inflating), not those of reading a member's log.
  std::exception_ptr zip_error;
  std::vector<ZipEntry> entries;
  try {
    entries = ListZipEntries(view);
  } catch (const Error&) {
    zip_error = std::current_exception();
  }
  for (const ZipEntry& entry : entries) {
    if (!WantedZipMember(view, entry.name, entry.size, skipped_members)) continue;
    std::unique_ptr<FileBytes> bytes;
    try {
      bytes = ReadZipEntry(view, entry);
    } catch (const Error&) {
      zip_error = std::current_exception();
      break;
    }
    read_member(*bytes);
  }
  if (zip_error) {
    std::string what;
    try {
      std::rethrow_exception(zip_error);
    } catch (const Error& error) {
      what = error.what();
    }
    all = LogContents{};
    skipped_members.clear();
    bool any = false;
    for (RecoveredZipMember& member : RecoverZipMembers(view)) {
      const std::string name = member.bytes->name().substr(view.name.size() + 1);
      if (!WantedZipMember(view, name, member.bytes->bytes().size(), skipped_members)) continue;
      if (!member.damage.empty()) {
        recovered.push_back({"zip-damaged", what + "; member " + name +
                                                " read from its local header: " + member.damage +
                                                ", read as a file cut off there"});
      }
      any = true;
      read_member(*member.bytes);
    }
    if (!any) std::rethrow_exception(zip_error);
    if (recovered.empty()) {
      recovered.push_back(
          {"zip-damaged", what + "; every member read intact from its local header"});
    }
  }
  if (all.tables.empty()) {
    throw FileError(view.name, std::string("zip archive holds no readable log: ") + kExpected);
  }
  all.warnings.insert(all.warnings.begin(), recovered.begin(), recovered.end());
  for (Warning& warning : skipped_members) all.warnings.push_back(std::move(warning));
  all.format = "zip(" + all.format + ")";
  return all;
}

LogContents ReadBytes(const ByteView& view, const LoadOptions& options, ColumnsRead columns,
                      int depth) {
  if (view.bytes.empty()) {
    throw FileError(view.name, std::string("empty file: ") + kExpected);
  }
  switch (Sniff(view.bytes)) {
    case Format::kRos1Bag: {
      Ros1BagReadOptions ros1;
      ros1.msg_paths = options.msg_paths;
      return ReadRos1Bag(view, ros1);
    }
    case Format::kZip:
      return ReadZip(view, options, columns, depth);
    case Format::kMcap:
      return ReadMcap(view, options.msg_paths);
    case Format::kSqlite:
      // SQLite opens files, not memory: a .db3 inside an archive must be extracted first.
      if (depth > 0) {
        throw FileError(view.name,
                        "a rosbag2 .db3 inside an archive: extract it and pass its folder");
      }
      return ReadRosbag2(view.name, options.msg_paths);
    case Format::kNmeaText:
      return ReadNmeaLog(view);
    case Format::kCsv: {
      CsvReadOptions csv;
      csv.threads = options.csv_threads;
      if (columns == ColumnsRead::kForAssembly) csv.select_columns = CsvColumnsForAssembly;
      if (!options.column_map_file.empty())
        csv.column_map = ReadColumnMapFile(options.column_map_file);
      return ReadCsv(view, csv);
    }
    case Format::kUnknown:
      break;
  }
  throw FileErrorAtByte(view.name, 0, std::string("unknown format: ") + kExpected);
}

// A folder without metadata.yaml that still holds rosbag2 storage files (the reader warns).
bool HoldsRosbag2Storage(const std::string& folder) {
  std::error_code error;
  for (const auto& entry : std::filesystem::directory_iterator(folder, error)) {
    const std::string extension = entry.path().extension().string();
    if (entry.is_regular_file(error) && (extension == ".db3" || extension == ".mcap")) return true;
  }
  return false;
}

// The files below `folder` (three levels at most) whose extension names a format nav reads,
// sorted, as "a, b, c (and N more)": what a user who passed a folder of logs probably meant.
std::string LogFilesBelow(const std::string& folder) {
  constexpr std::size_t kListed = 8;
  const std::vector<std::string> extensions = {".bag", ".zip", ".mcap", ".db3",
                                               ".csv", ".txt", ".log",  ".nmea"};
  std::vector<std::string> found;
  std::error_code error;
  std::filesystem::recursive_directory_iterator it(folder, error), end;
  for (; !error && it != end; it.increment(error)) {
    if (it.depth() >= 3) it.disable_recursion_pending();
    const std::string extension = ToLower(it->path().extension().string());
    if (it->is_regular_file(error) &&
        std::find(extensions.begin(), extensions.end(), extension) != extensions.end()) {
      found.push_back(it->path().lexically_relative(folder).string());
    }
  }
  std::sort(found.begin(), found.end());
  std::string list;
  for (std::size_t i = 0; i < found.size() && i < kListed; ++i) {
    AppendToList(list, found[i]);
  }
  if (found.size() > kListed) list += " (and " + std::to_string(found.size() - kListed) + " more)";
  return list;
}

LogContents ReadPath(const std::string& path, const LoadOptions& options, ColumnsRead columns) {
  std::error_code error;
  if (!std::filesystem::exists(path, error)) throw FileError(path, "no such file or directory");
  if (std::filesystem::is_directory(path, error)) {
    if (!std::filesystem::exists(std::filesystem::path(path) / "metadata.yaml", error) &&
        !HoldsRosbag2Storage(path)) {
      const std::string inside = LogFilesBelow(path);
      throw FileError(path,
                      "is a directory but not a rosbag2 folder (no metadata.yaml and no "
                      ".db3 / .mcap file): " +
                          std::string(kExpected) +
                          (inside.empty() ? std::string("; it holds no such file")
                                          : "; pass its log files instead: " + inside));
    }
    return ReadRosbag2(path, options.msg_paths);
  }
  const FileBytes bytes(path);
  return ReadBytes(bytes.view(), options, columns, 0);
}

}  // namespace

LogContents ReadLogs(const std::vector<std::string>& paths, const LoadOptions& options,
                     ColumnsRead columns) {
  if (paths.empty()) throw Error("no log given: " + std::string(kExpected));
  LogContents all;
  for (const std::string& path : paths) AppendLogContents(ReadPath(path, options, columns), all);
  return all;
}

Drive LoadDrive(const std::vector<std::string>& paths, const LoadOptions& options) {
  return AssembleDrive(ReadLogs(paths, options, ColumnsRead::kForAssembly), options);
}

}  // namespace nav
