// nav inspect FILE... [--json]: what a log holds and what the loader made of it: its tables
// (topics, message types, rows), then per stream the count, rate, duration, gaps, the clock chosen
// and why, units and frame, recording segments, skipped records and every warning.
#include <algorithm>
#include <cstdio>
#include <ctime>
#include <iostream>
#include <sstream>

#include "command.h"
#include "command_api.h"
#include "json_writer.h"
#include "nav/core/error.h"
#include "nav/core/strings.h"
#include "nav/io/load.h"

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

void PrintText(std::ostream& out, const LogContents& contents, const Drive& drive) {
  const DriveMetadata& m = drive.metadata;
  out << "log: " << Join(m.source_files) << "\nformat: " << m.format << "\n";
  out << "tables:\n";
  for (const MessageTable& table : contents.tables) {
    out << "  " << (table.topic.empty() ? table.source_file : table.topic)
        << (table.message_type.empty() ? "" : " (" + table.message_type + ")") << ": "
        << table.size() << " messages, " << table.columns.size() << " columns\n";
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

void JsonStream(JsonWriter& json, const StreamInfo& info, TimeNs first) {
  json.BeginObject();
  json.Key("topic").String(info.topic).Key("message_type").String(info.message_type);
  json.Key("source_files").BeginArray();
  for (const std::string& file : info.source_files) json.String(file);
  json.EndArray();
  json.Key("count").Integer(static_cast<std::int64_t>(info.count));
  json.Key("rate_hz").Number(info.rate_hz).Key("duration_s").Number(info.duration_s);
  json.Key("start_ns").Integer(first).Key("start_utc").String(FormatUtc(first));
  json.Key("clock").String(info.clock).Key("clock_reason").String(info.clock_reason);
  json.Key("gaps").BeginArray();
  for (const Gap& gap : info.gaps) {
    json.BeginObject().Key("start_ns").Integer(gap.start_ns).Key("end_ns").Integer(gap.end_ns);
    json.Key("duration_s").Number(gap.duration_s()).EndObject();
  }
  json.EndArray().EndObject();
}

void WriteJson(JsonWriter& json, const LogContents& contents, const Drive& drive) {
  const DriveMetadata& m = drive.metadata;
  json.BeginObject();
  json.Key("source_files").BeginArray();
  for (const std::string& file : m.source_files) json.String(file);
  json.EndArray();
  json.Key("format").String(m.format);
  json.Key("tables").BeginArray();
  for (const MessageTable& table : contents.tables) {
    json.BeginObject().Key("source_file").String(table.source_file);
    json.Key("topic").String(table.topic).Key("message_type").String(table.message_type);
    json.Key("messages").Integer(static_cast<std::int64_t>(table.size()));
    json.Key("columns").Integer(static_cast<std::int64_t>(table.columns.size())).EndObject();
  }
  json.EndArray();
  json.Key("imu");
  if (drive.imu.empty()) {
    json.Null();
  } else {
    JsonStream(json, m.imu, drive.imu.samples.front().time_ns);
  }
  json.Key("gps");
  if (drive.gps.empty()) {
    json.Null();
  } else {
    JsonStream(json, m.gps, drive.gps.fixes.front().time_ns);
  }
  json.Key("units").BeginObject().Key("magnetometer").String(m.mag_unit_detected);
  json.Key("gyro").String(m.gyro_unit_detected).EndObject();
  json.Key("mounting").String(SensorMountingName(m.mounting));
  json.Key("frame").String(FrameDescription(m.mounting));
  json.Key("segments").BeginArray();
  for (const RecordingSegment& s : m.segments) {
    json.BeginObject().Key("start_ns").Integer(s.start_ns).Key("end_ns").Integer(s.end_ns);
    json.Key("duration_s").Number(NanosToSeconds(s.end_ns - s.start_ns)).EndObject();
  }
  json.EndArray();
  json.Key("skipped").BeginObject();
  for (const auto& [kind, count] : m.skipped.counts()) {
    json.Key(kind).Integer(static_cast<std::int64_t>(count));
  }
  json.EndObject();
  json.Key("warnings").BeginArray();
  for (const Warning& w : m.warnings) {
    json.BeginObject().Key("code").String(w.code).Key("message").String(w.message).EndObject();
  }
  json.EndArray().EndObject();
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

std::vector<std::vector<std::string>> GroupRecordings(const std::vector<std::string>& files,
                                                      const std::string& mode,
                                                      const LoadOptions& load) {
  std::vector<std::vector<std::string>> groups;
  if (mode == "one") return {files};
  if (mode == "each" || files.size() == 1) {
    for (const std::string& file : files) groups.push_back({file});
    return groups;
  }
  if (mode != "auto")
    throw Error("unknown --recordings '" + mode + "': expected auto, each or one");
  std::vector<FileSummary> summaries;
  for (const std::string& file : files) summaries.push_back(Summarise(LoadDrive({file}, load)));
  std::vector<FileSummary> group_summaries;
  for (std::size_t i = 0; i < files.size(); ++i) {
    const FileSummary& f = summaries[i];
    bool placed = false;
    for (std::size_t g = 0; g < groups.size() && !placed; ++g) {
      FileSummary& s = group_summaries[g];
      const bool complementary = (f.imu && !f.gps && !s.imu) || (f.gps && !f.imu && !s.gps);
      const bool overlap = f.first <= s.last && s.first <= f.last;
      if (complementary && overlap) {
        groups[g].push_back(files[i]);
        s.imu = s.imu || f.imu;
        s.gps = s.gps || f.gps;
        s.first = std::min(s.first, f.first);
        s.last = std::max(s.last, f.last);
        placed = true;
      }
    }
    if (!placed) {
      groups.push_back({files[i]});
      group_summaries.push_back(f);
    }
  }
  return groups;
}

}  // namespace

std::string InspectJson(const LogContents& contents, const Drive& drive) {
  JsonWriter json;
  WriteJson(json, contents, drive);
  return json.str();
}

int RunInspect(const std::vector<std::string>& args) {
  LoadOptions load;
  std::string mounting;
  std::vector<std::string> files;
  bool json = false;
  std::string recordings;
  po::options_description options("Inspect");
  options.add_options()("file", po::value<std::vector<std::string>>(&files)->composing(),
                        "log files or rosbag2 folders (also positional)")(
      "json", po::bool_switch(&json),
      "print JSON instead of text (an object per recording; an array when there are several)")(
      "recordings", po::value<std::string>(&recordings)->default_value("auto"),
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
  const std::vector<std::vector<std::string>> groups = GroupRecordings(files, recordings, load);
  // JSON: one object for one recording, an array of them for several.
  JsonWriter json_out;
  if (json && groups.size() > 1) json_out.BeginArray();
  for (std::size_t i = 0; i < groups.size(); ++i) {
    const LogContents contents = ReadLogs(groups[i], load);
    const Drive drive = AssembleDrive(contents, load);
    if (json) {
      WriteJson(json_out, contents, drive);
    } else {
      if (i > 0) std::cout << "\n";
      PrintText(std::cout, contents, drive);
    }
  }
  if (json && groups.size() > 1) json_out.EndArray();
  if (json) std::cout << json_out.str();
  return 0;
}

}  // namespace nav::cli
