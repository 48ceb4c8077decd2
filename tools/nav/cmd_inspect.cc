// nav inspect FILE... [--json]: what a log holds and what the loader made of it: its tables
// (topics, message types, rows), then per stream the count, rate, duration, gaps, the clock chosen
// and why, units and frame, recording segments, skipped records and every warning.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <ctime>
#include <iostream>
#include <optional>
#include <sstream>

#include <nlohmann/json.hpp>

#include "command.h"
#include "command_api.h"
#include "nav/core/error.h"
#include "nav/core/strings.h"
#include "nav/io/assembly/load.h"

namespace nav::cli {
namespace {

std::string Printf(const char* format, double value) {
  char buffer[64];
  std::snprintf(buffer, sizeof(buffer), format, value);
  return buffer;
}

// "2023-03-16 03:27:52.727 UTC"
std::string FormatUtc(TimeNs t_ns) {
  const std::time_t seconds = static_cast<std::time_t>(t_ns / kNanosPerSecond);
  std::tm tm{};
  gmtime_r(&seconds, &tm);
  char buffer[64];
  std::snprintf(buffer, sizeof(buffer), "%04d-%02d-%02d %02d:%02d:%02d.%03d UTC", tm.tm_year + 1900,
                tm.tm_mon + 1, tm.tm_mday, tm.tm_hour, tm.tm_min, tm.tm_sec,
                static_cast<int>((t_ns % kNanosPerSecond) / 1000000));
  return buffer;
}

std::string FrameDescription(SensorMounting mounting) {
  switch (mounting) {
    case SensorMounting::kForwardFrd:
      return "sensor x forward, y right, z down (VN-100 FRD) -> vehicle x forward, y left, z up";
    case SensorMounting::kBackwardFrd:
      return "sensor x backward, y left, z down (VN-100 turned 180 deg) -> vehicle x forward, y "
             "left, z up";
    case SensorMounting::kVehicleFlu:
      return "already in the vehicle frame (x forward, y left, z up)";
  }
  return "";
}

void PrintStream(std::ostream& out, const char* name, const StreamInfo& info, TimeNs first) {
  out << name << ": " << info.topic
      << (info.message_type.empty() ? "" : " (" + info.message_type + ")") << " from "
      << Join(info.source_files) << "\n";
  out << "  count " << info.count << ", rate " << Printf("%.2f", info.rate_hz) << " Hz, duration "
      << Printf("%.2f", info.duration_s) << " s, starts " << FormatUtc(first) << "\n";
  out << "  clock: " << info.clock << " (" << info.clock_reason << ")\n";
  out << "  gaps: " << (info.gaps.empty() ? "none" : std::to_string(info.gaps.size())) << "\n";
  for (std::size_t i = 0; i < info.gaps.size() && i < 10; ++i) {
    out << "    " << Printf("%.3f", info.gaps[i].duration_s()) << " s after "
        << FormatUtc(info.gaps[i].start_ns) << "\n";
  }
  if (info.gaps.size() > 10) out << "    ... " << info.gaps.size() - 10 << " more\n";
}

// The table's columns, those the reader read past (MessageTable::unread_columns) included.
std::size_t ColumnCount(const MessageTable& table) {
  return table.columns.size() + table.unread_columns.size();
}

void PrintText(std::ostream& out, const LogContents& contents, const Drive& drive) {
  const DriveMetadata& m = drive.metadata;
  out << "log: " << Join(m.source_files) << "\nformat: " << m.format << "\n";
  out << "tables:\n";
  for (const MessageTable& table : contents.tables) {
    out << "  " << (table.topic.empty() ? table.source_file : table.topic)
        << (table.message_type.empty() ? "" : " (" + table.message_type + ")") << ": "
        << table.size() << " messages, " << ColumnCount(table) << " columns\n";
  }
  if (!drive.imu.empty()) {
    PrintStream(out, "IMU", m.imu, drive.imu.samples.front().time_ns);
    out << "  units: magnetometer " << (m.mag_unit_detected.empty() ? "none" : m.mag_unit_detected)
        << " -> tesla, gyro " << m.gyro_unit_detected << " -> rad/s, accelerometer m/s^2\n";
    out << "  frame: mounting " << SensorMountingName(m.mounting) << ": "
        << FrameDescription(m.mounting) << "\n";
    out << "  raw sentences kept: " << drive.imu.raw_sentences.size() << "\n";
  }
  if (!drive.gps.empty()) {
    PrintStream(out, "GPS", m.gps, drive.gps.fixes.front().time_ns);
    out << "  raw sentences kept: " << drive.gps.raw_sentences.size() << "\n";
  }
  out << "segments: " << m.segments.size() << "\n";
  for (std::size_t i = 0; i < m.segments.size(); ++i) {
    const RecordingSegment& s = m.segments[i];
    out << "  " << i + 1 << ": " << FormatUtc(s.start_ns) << " .. " << FormatUtc(s.end_ns) << " ("
        << Printf("%.1f", NanosToSeconds(s.end_ns - s.start_ns)) << " s)\n";
  }
  out << "skipped: " << (m.skipped.Total() == 0 ? "none" : std::to_string(m.skipped.Total()))
      << "\n";
  for (const auto& [kind, count] : m.skipped.counts()) out << "  " << count << " " << kind << "\n";
  out << "warnings: " << (m.warnings.empty() ? "none" : std::to_string(m.warnings.size())) << "\n";
  for (const Warning& w : m.warnings) out << "  [" << w.code << "] " << w.message << "\n";
}

// JSON numbers: non-finite values are null (JSON has no NaN).
nlohmann::ordered_json Number(double value) {
  return std::isfinite(value) ? nlohmann::ordered_json(value) : nlohmann::ordered_json();
}

nlohmann::ordered_json GapsJson(const std::vector<Gap>& gaps) {
  nlohmann::ordered_json list = nlohmann::ordered_json::array();
  for (const Gap& gap : gaps) {
    list.push_back({{"start_ns", gap.start_ns},
                    {"end_ns", gap.end_ns},
                    {"duration_s", Number(gap.duration_s())}});
  }
  return list;
}

nlohmann::ordered_json StreamJson(const StreamInfo& info, TimeNs first) {
  return {{"topic", info.topic},
          {"message_type", info.message_type},
          {"source_files", info.source_files},
          {"count", static_cast<std::int64_t>(info.count)},
          {"rate_hz", Number(info.rate_hz)},
          {"duration_s", Number(info.duration_s)},
          {"start_ns", first},
          {"start_utc", FormatUtc(first)},
          {"clock", info.clock},
          {"clock_reason", info.clock_reason},
          {"gaps", GapsJson(info.gaps)}};
}

nlohmann::ordered_json TablesJson(const LogContents& contents) {
  nlohmann::ordered_json tables = nlohmann::ordered_json::array();
  for (const MessageTable& table : contents.tables) {
    tables.push_back({{"source_file", table.source_file},
                      {"topic", table.topic},
                      {"message_type", table.message_type},
                      {"messages", static_cast<std::int64_t>(table.size())},
                      {"columns", static_cast<std::int64_t>(ColumnCount(table))}});
  }
  return tables;
}

// The drive's quirks: recording segments, skipped rows by kind, warnings.
void AddQuirksJson(const DriveMetadata& m, nlohmann::ordered_json& json) {
  nlohmann::ordered_json segments = nlohmann::ordered_json::array();
  for (const RecordingSegment& s : m.segments) {
    segments.push_back({{"start_ns", s.start_ns},
                        {"end_ns", s.end_ns},
                        {"duration_s", Number(NanosToSeconds(s.end_ns - s.start_ns))}});
  }
  json["segments"] = std::move(segments);
  nlohmann::ordered_json skipped = nlohmann::ordered_json::object();
  for (const auto& [kind, count] : m.skipped.counts()) {
    skipped[kind] = static_cast<std::int64_t>(count);
  }
  json["skipped"] = std::move(skipped);
  nlohmann::ordered_json warnings = nlohmann::ordered_json::array();
  for (const Warning& w : m.warnings)
    warnings.push_back({{"code", w.code}, {"message", w.message}});
  json["warnings"] = std::move(warnings);
}

nlohmann::ordered_json DriveJson(const LogContents& contents, const Drive& drive) {
  const DriveMetadata& m = drive.metadata;
  nlohmann::ordered_json json;
  json["source_files"] = m.source_files;
  json["format"] = m.format;
  json["tables"] = TablesJson(contents);
  json["imu"] = drive.imu.empty() ? nlohmann::ordered_json()
                                  : StreamJson(m.imu, drive.imu.samples.front().time_ns);
  json["gps"] = drive.gps.empty() ? nlohmann::ordered_json()
                                  : StreamJson(m.gps, drive.gps.fixes.front().time_ns);
  json["units"] = {{"magnetometer", m.mag_unit_detected}, {"gyro", m.gyro_unit_detected}};
  json["mounting"] = SensorMountingName(m.mounting);
  json["frame"] = FrameDescription(m.mounting);
  AddQuirksJson(m, json);
  return json;
}

// Which files are one recording. "one": all; "each": every file alone; "auto": files are merged
// when they complement each other (one holds only IMU, the other only GPS, as ampomah-i's imu.csv
// and gnss.csv) and their time ranges overlap; every other file is its own recording.
struct FileSummary {
  bool imu = false, gps = false;
  TimeNs first = 0, last = 0;
};

FileSummary Summarise(const Drive& drive) {
  FileSummary summary;
  summary.imu = !drive.imu.empty();
  summary.gps = !drive.gps.empty();
  std::vector<TimeNs> ends;
  if (summary.imu) ends = {drive.imu.samples.front().time_ns, drive.imu.samples.back().time_ns};
  if (summary.gps) {
    ends.push_back(drive.gps.fixes.front().time_ns);
    ends.push_back(drive.gps.fixes.back().time_ns);
  }
  // A file whose stream lost every row (all fixes quality 0, every IMU row unreadable) holds no
  // time range: it complements nothing and stands alone.
  if (ends.empty()) return summary;
  summary.first = *std::min_element(ends.begin(), ends.end());
  summary.last = *std::max_element(ends.begin(), ends.end());
  return summary;
}

// One recording: its files, read once, and the Drive assembled from them.
struct Recording {
  LogContents contents;
  Drive drive;
};

std::vector<Recording> ReadEach(const std::vector<std::string>& files, const LoadOptions& load) {
  std::vector<Recording> singles;
  for (const std::string& file : files) {
    Recording& single = singles.emplace_back();
    single.contents = ReadLogs({file}, load, ColumnsRead::kForAssembly);
    single.drive = AssembleDrive(single.contents, load);
  }
  return singles;
}

// "auto" on two files, one holding only IMU tables and the other only GPS tables (a bagpy export's
// imu.csv and gps.csv): without --segment (or a topic choice, which a file alone may not hold)
// each stream is assembled from its own file's tables alone, whether the files are assembled
// apart or together, so the Drive of both gives each file's summary, and is the recording when
// their times overlap. One assembly instead of three; nullopt when the files are not such a pair
// or their times do not overlap (the caller then reads them again, one by one).
std::optional<Recording> ReadImuAndGpsPair(const std::vector<std::string>& files,
                                           const LoadOptions& load) {
  if (files.size() != 2 || load.segment != 0 || !load.imu_topic.empty() || !load.gps_topic.empty())
    return std::nullopt;
  Recording pair;
  std::vector<StreamKinds> kinds;
  for (const std::string& file : files) {
    LogContents contents = ReadLogs({file}, load, ColumnsRead::kForAssembly);
    kinds.push_back(FindStreamKinds(contents));
    AppendLogContents(std::move(contents), pair.contents);
  }
  const auto only = [](const StreamKinds& k, bool imu) {
    return !k.mag && k.imu == imu && k.gps == !imu;
  };
  if (!(only(kinds[0], true) && only(kinds[1], false)) &&
      !(only(kinds[0], false) && only(kinds[1], true))) {
    return std::nullopt;
  }
  pair.drive = AssembleDrive(pair.contents, load);
  const Drive& d = pair.drive;
  if (d.imu.empty() || d.gps.empty()) return std::nullopt;
  const TimeNs imu_first = d.imu.samples.front().time_ns, imu_last = d.imu.samples.back().time_ns;
  const TimeNs gps_first = std::min(d.gps.fixes.front().time_ns, d.gps.fixes.back().time_ns);
  const TimeNs gps_last = std::max(d.gps.fixes.front().time_ns, d.gps.fixes.back().time_ns);
  if (gps_first > std::max(imu_first, imu_last) || std::min(imu_first, imu_last) > gps_last) {
    return std::nullopt;
  }
  return pair;
}

// Reads every file once. "auto" assembles each file alone to see what it holds and when; a file
// that stands alone keeps that Drive, a merged group is assembled again from its files' tables.
std::vector<Recording> ReadRecordings(const std::vector<std::string>& files,
                                      const std::string& mode, const LoadOptions& load) {
  if (mode != "auto" && mode != "each" && mode != "one")
    throw Error("unknown --recordings '" + mode + "': expected auto, each or one");
  std::vector<Recording> recordings;
  if (mode == "one" || (mode == "auto" && files.size() == 1)) {
    Recording& all = recordings.emplace_back();
    all.contents = ReadLogs(files, load, ColumnsRead::kForAssembly);
    all.drive = AssembleDrive(all.contents, load);
    return recordings;
  }
  if (mode == "auto") {
    if (std::optional<Recording> pair = ReadImuAndGpsPair(files, load)) {
      recordings.push_back(std::move(*pair));
      return recordings;
    }
  }
  std::vector<Recording> singles = ReadEach(files, load);
  if (mode == "each") return singles;
  std::vector<std::vector<std::size_t>> groups;
  std::vector<FileSummary> group_summaries;
  for (std::size_t i = 0; i < singles.size(); ++i) {
    const FileSummary f = Summarise(singles[i].drive);
    bool placed = false;
    for (std::size_t g = 0; g < groups.size() && !placed; ++g) {
      FileSummary& s = group_summaries[g];
      const bool complementary = (f.imu && !f.gps && !s.imu) || (f.gps && !f.imu && !s.gps);
      const bool overlap = f.first <= s.last && s.first <= f.last;
      if (complementary && overlap) {
        groups[g].push_back(i);
        s.imu = s.imu || f.imu;
        s.gps = s.gps || f.gps;
        s.first = std::min(s.first, f.first);
        s.last = std::max(s.last, f.last);
        placed = true;
      }
    }
    if (!placed) {
      groups.push_back({i});
      group_summaries.push_back(f);
    }
  }
  for (const std::vector<std::size_t>& group : groups) {
    if (group.size() == 1) {
      recordings.push_back(std::move(singles[group.front()]));
      continue;
    }
    Recording& merged = recordings.emplace_back();
    for (const std::size_t i : group)
      AppendLogContents(std::move(singles[i].contents), merged.contents);
    merged.drive = AssembleDrive(merged.contents, load);
  }
  return recordings;
}

}  // namespace

std::string InspectJson(const LogContents& contents, const Drive& drive) {
  return DriveJson(contents, drive)
      .dump(2, ' ', false, nlohmann::ordered_json::error_handler_t::replace);
}

int RunInspect(const std::vector<std::string>& args) {
  LoadOptions load;
  std::string mounting;
  std::vector<std::string> files;
  bool json = false;
  std::string recordings_mode;
  po::options_description options("Inspect");
  options.add_options()("file", po::value<std::vector<std::string>>(&files)->composing(),
                        "log files or rosbag2 folders (also positional)")(
      "json", po::bool_switch(&json),
      "print JSON instead of text (an object per recording; an array when there are several)")(
      "recordings", po::value<std::string>(&recordings_mode)->default_value("auto"),
      "which files are one recording: auto (files holding only IMU and only GPS whose times "
      "overlap are merged by time, every other file stands alone), each (every file alone), one "
      "(all files merged)");
  options.add(LoadOptionsDescription(load, mounting));
  po::positional_options_description positional;
  positional.add("file", -1);
  po::variables_map values;
  if (!ParseCommandLine("inspect", "FILE... [options]", args, options, positional, values)) {
    return 0;
  }
  FinishLoadOptions(mounting, load);
  if (files.empty()) throw Error("no log given: nav inspect FILE... (see nav inspect --help)");
  const std::vector<Recording> recordings = ReadRecordings(files, recordings_mode, load);
  // JSON: one object for one recording, an array of them for several.
  nlohmann::ordered_json json_out = nlohmann::ordered_json::array();
  for (std::size_t i = 0; i < recordings.size(); ++i) {
    if (json) {
      json_out.push_back(DriveJson(recordings[i].contents, recordings[i].drive));
    } else {
      if (i > 0) std::cout << "\n";
      PrintText(std::cout, recordings[i].contents, recordings[i].drive);
    }
  }
  if (json)
    std::cout << (recordings.size() > 1 ? json_out : json_out.at(0))
                     .dump(2, ' ', false, nlohmann::ordered_json::error_handler_t::replace)
              << "\n";
  return 0;
}

}  // namespace nav::cli
