// The parts of AssembleDrive (drive_assembler.cc) shared by its files: small helpers, the
// per-table rows and parts of each stream, and the steps each file defines (drive_clocks.cc: clock
// candidates of a table; drive_imu.cc: IMU and magnetometer tables; drive_gps.cc: GPS tables).
// Internal to libnav/nav/io/assembly. Functions only one file uses stay in that file.
#pragma once

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <iterator>
#include <map>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "nav/core/strings.h"
#include "nav/core/units.h"
#include "nav/geo/geodesy.h"
#include "nav/io/assembly/clock_choice.h"
#include "nav/io/assembly/drive_assembler.h"
#include "nav/io/assembly/field_aliases.h"
#include "nav/io/assembly/load.h"
#include "nav/io/message_table.h"
#include "nav/io/text/nmea.h"
#include "nav/io/text/text_fields.h"

namespace nav::assembly {

inline const Eigen::Vector3d kNaNVector = Eigen::Vector3d::Constant(kNaN);

inline std::string Format(const char* format, double a, double b = 0.0, double c = 0.0) {
  char buffer[256];
  std::snprintf(buffer, sizeof(buffer), format, a, b, c);
  return buffer;
}

inline std::string Count(std::size_t n) { return std::to_string(n); }

inline double Median(std::vector<double> values) {
  if (values.empty()) return kNaN;
  std::nth_element(values.begin(), values.begin() + values.size() / 2, values.end());
  return values[values.size() / 2];
}

inline double Value(const Column* column, std::size_t row) {
  return column && row < column->numbers.size() ? column->numbers[row] : kNaN;
}

inline Eigen::Vector3d Vector(const FieldColumns& fields, NavField x, std::size_t row) {
  const int i = static_cast<int>(x);
  return {Value(fields.columns[i], row), Value(fields.columns[i + 1], row),
          Value(fields.columns[i + 2], row)};
}

inline std::string TableName(const MessageTable& table) {
  return table.topic.empty() ? table.source_file : table.topic;
}

// "/imu (lab4_driver/Vectornav)": the table's name and its message type when known.
inline std::string TableNameAndType(const MessageTable& table) {
  return TableName(table) + (table.message_type.empty() ? "" : " (" + table.message_type + ")");
}

inline std::string StripSlash(const std::string& name) {
  return !name.empty() && name.front() == '/' ? name.substr(1) : name;
}

// How a stream's parsed sentences were stored: without the *hh checksum (so unverified) or as a
// Python bytes repr b'...' (unwrapped by nmea.h).
struct SentenceForms {
  std::size_t parsed = 0, without_checksum = 0, bytes_repr = 0;
  void Count(std::string_view text, bool has_checksum) {
    ++parsed;
    without_checksum += !has_checksum;
    const std::size_t start = text.find_first_not_of(" \t\"");
    bytes_repr += start != std::string_view::npos && text.compare(start, 2, "b'") == 0;
  }
};

struct ImuRows {
  const MessageTable* table = nullptr;
  std::vector<std::size_t> rows;  // table rows that belong to the IMU stream
  std::vector<ClockCandidate> clocks;
  std::vector<Eigen::Vector3d> accel, gyro, mag;  // decoded fields (NaN where absent)
  std::vector<Eigen::Vector4d> quat;              // x y z w
  std::vector<Eigen::Vector3d> ypr_deg;           // yaw (heading), pitch, roll columns
  std::vector<std::optional<VnymrSentence>> sentence;
  std::vector<std::string_view> raw;  // the sentences, views into the table's texts
  bool has_accel = false, has_gyro = false, has_mag = false, has_quat = false, has_ypr = false;
  bool has_sentence = false;
  SkipCounts skipped;
  std::size_t sentence_failures = 0;  // rows with decoded fields whose sentence did not parse
  std::map<std::string, std::size_t> sentence_failure_kinds;
  SentenceForms forms;  // how the parsed sentences were stored
};

// One IMU table turned into samples (SI, vehicle frame), in row order with their times.
struct ImuPart {
  std::vector<ImuSample> samples;
  std::vector<std::string> raw;
  ClockChoice clock;
  UnitDecision mag_unit, gyro_unit;
};

struct MagPart {
  std::vector<TimeNs> times;
  std::vector<Eigen::Vector3d> mag_tesla_vehicle;
};

struct GpsPart {
  std::vector<GpsFix> fixes;
  std::vector<std::string> raw;
  ClockChoice clock;
};

std::vector<ClockCandidate> TableClocks(const MessageTable& table, const FieldColumns& fields);
std::vector<TimeNs> DateReference(const std::vector<ClockCandidate>& candidates);
std::optional<Column> UtcFieldNumbers(const MessageTable& table, const FieldColumns& fields,
                                      const std::vector<std::size_t>& rows);
ClockCandidate UtcFieldCandidate(const Column& utc, const std::vector<TimeNs>& reference);
void WarnClock(const ClockChoice& choice, DriveMetadata& metadata);
void ReportSentenceForms(const SentenceForms& forms, const std::string& stream,
                         const std::string& sentence, const std::string& what,
                         DriveMetadata& metadata);
bool IsImuTable(const MessageTable& table, const FieldColumns& fields);
bool IsMagOnlyTable(const MessageTable& table, const FieldColumns& fields);
bool IsGpsTable(const MessageTable& table, const FieldColumns& fields);
std::vector<std::size_t> StreamRows(const MessageTable& table, const Column* sentences,
                                    bool has_decoded, const std::string& needle);
std::vector<ClockCandidate> SelectRows(std::vector<ClockCandidate> clocks,
                                       const std::vector<std::size_t>& rows);
void WarnIncompleteVectors(const MessageTable& table, const std::string& what,
                           DriveMetadata& metadata);
ImuRows GatherImuRows(const MessageTable& table);
ImuPart BuildImuPart(const ImuRows& imu, const LoadOptions& options, const std::string& what,
                     DriveMetadata& metadata);
MagPart BuildMagPart(const MessageTable& table, const LoadOptions& options, const std::string& what,
                     DriveMetadata& metadata);
void MergeMagByTime(const MagPart& mag, ImuSeries& imu, DriveMetadata& metadata);
GpsPart BuildGpsPart(const MessageTable& table, const LoadOptions& options, const std::string& what,
                     DriveMetadata& metadata);
void ReportRepeatedFixes(const GpsSeries& gps, DriveMetadata& metadata);

}  // namespace nav::assembly
