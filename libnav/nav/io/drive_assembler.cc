// AssembleDrive: tables -> Drive. The steps, each a function below:
//   1. classify tables (IMU, separate magnetometer, GPS) by their columns or sentences;
//   2. per table, gather its rows in the log's units and the sensor frame, its clock candidates and
//      its raw sentences (parsed with nav/io/nmea.h, filling rows that only have a sentence);
//   3. cross-check decoded fields with the sentences, decide units, choose the clock;
//   4. convert to SI and the vehicle frame, filter the timeline, merge tables by time;
//   5. gaps, rate, segments, and every decision into drive.metadata.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <iterator>
#include <map>
#include <optional>

#include "nav/core/strings.h"
#include "nav/core/units.h"
#include "nav/geo/geodesy.h"
#include "nav/io/clock_choice.h"
#include "nav/io/drive_assembler.h"
#include "nav/io/field_aliases.h"
#include "nav/io/load.h"
#include "nav/io/nmea.h"
#include "nav/io/text_fields.h"

namespace nav {
namespace {

const Eigen::Vector3d kNaNVector = Eigen::Vector3d::Constant(kNaN);

std::string Format(const char* format, double a, double b = 0.0, double c = 0.0) {
  char buffer[256];
  std::snprintf(buffer, sizeof(buffer), format, a, b, c);
  return buffer;
}

std::string Count(std::size_t n) { return std::to_string(n); }

double Median(std::vector<double> values) {
  if (values.empty()) return kNaN;
  std::nth_element(values.begin(), values.begin() + values.size() / 2, values.end());
  return values[values.size() / 2];
}

double Value(const Column* column, std::size_t row) {
  return column && row < column->numbers.size() ? column->numbers[row] : kNaN;
}

Eigen::Vector3d Vector(const FieldColumns& fields, NavField x, std::size_t row) {
  const int i = static_cast<int>(x);
  return {Value(fields.columns[i], row), Value(fields.columns[i + 1], row),
          Value(fields.columns[i + 2], row)};
}

std::string TableName(const MessageTable& table) {
  return table.topic.empty() ? table.source_file : table.topic;
}

// "/imu (lab4_driver/Vectornav)": the table's name and its message type when known.
std::string TableNameAndType(const MessageTable& table) {
  return TableName(table) + (table.message_type.empty() ? "" : " (" + table.message_type + ")");
}

std::string StripSlash(const std::string& name) {
  return !name.empty() && name.front() == '/' ? name.substr(1) : name;
}

// ---------------------------------------------------------------------------------------------
// Clock candidates of a table.

// Times read from a file as doubles: beyond +-4.6e18 ns (year 2116) a value is no time, so that
// neither the conversion nor the difference of any two times overflows int64.
constexpr double kMaxAbsTimeNs = 4.6e18;
TimeNs SecondsOrNoTime(double t_s) {
  return std::isfinite(t_s) && std::fabs(t_s) * 1e9 <= kMaxAbsTimeNs ? SecondsToNanos(t_s)
                                                                     : kNoTime;
}
TimeNs NanosOrNoTime(double t_ns) {
  return std::isfinite(t_ns) && std::fabs(t_ns) <= kMaxAbsTimeNs ? static_cast<TimeNs>(t_ns)
                                                                 : kNoTime;
}
TimeNs StampOrNoTime(double secs, double nsecs) {
  if (!std::isfinite(secs) || !std::isfinite(nsecs) || std::fabs(secs) * 1e9 > kMaxAbsTimeNs ||
      std::fabs(nsecs) > kMaxAbsTimeNs) {
    return kNoTime;
  }
  const TimeNs t = StampToNanos(static_cast<std::int64_t>(secs), static_cast<std::int64_t>(nsecs));
  return std::abs(t) <= static_cast<TimeNs>(kMaxAbsTimeNs) ? t : kNoTime;
}

std::vector<ClockCandidate> StampCandidates(const MessageTable& table) {
  std::vector<ClockCandidate> candidates;
  for (const StampColumns& stamp : FindStampColumns(table)) {
    ClockCandidate candidate{stamp.name, ClockKind::kHeader, {}, "", ""};
    candidate.problem = NsecsHoldsSeconds(stamp.nanoseconds->numbers);
    if (!candidate.problem.empty()) candidate.problem_code = "clock-nsecs-holds-seconds";
    for (std::size_t row = 0; row < table.size(); ++row) {
      const double secs = Value(stamp.seconds, row);
      const double nsecs = Value(stamp.nanoseconds, row);
      candidate.times.push_back(StampOrNoTime(secs, nsecs));
    }
    candidates.push_back(std::move(candidate));
  }
  return candidates;
}

std::optional<ClockCandidate> TimeColumnCandidate(const MessageTable& table,
                                                  const FieldColumns& fields) {
  const Column* seconds = fields.Get(NavField::kTimeSeconds);
  const Column* nanos = fields.Get(NavField::kTimeNanos);
  if (!seconds && !nanos) return std::nullopt;
  ClockCandidate candidate{(nanos ? nanos : seconds)->name, ClockKind::kTimeColumn, {}, "", ""};
  for (std::size_t row = 0; row < table.size(); ++row) {
    const double value = Value(nanos ? nanos : seconds, row);
    if (!std::isfinite(value)) {
      candidate.times.push_back(kNoTime);
    } else if (nanos || value > 1e17) {  // a seconds column holding nanoseconds
      candidate.times.push_back(NanosOrNoTime(value));
    } else {
      candidate.times.push_back(SecondsOrNoTime(value));
    }
  }
  return candidate;
}

std::optional<ClockCandidate> RecordCandidate(const MessageTable& table) {
  if (table.record_time_ns.empty()) return std::nullopt;
  return ClockCandidate{"record time", ClockKind::kRecord, table.record_time_ns, "", ""};
}

bool AllIntegers(const std::vector<double>& values, double lo, double hi) {
  for (double v : values) {
    if (!std::isfinite(v) || v != std::floor(v) || v < lo || v >= hi) return false;
  }
  return !values.empty();
}

// Headerless CSVs (columns col0..colN): with no named clock, a numeric column whose values are
// Unix seconds (2000..2100) is a time column, and when the next column holds integers 0..1e9 and
// this one integers, the pair is a ROS stamp (secs, nsecs); a column of Unix nanoseconds too.
std::vector<ClockCandidate> ContentTimeCandidates(const MessageTable& table) {
  constexpr double kEraStart = 946684800.0, kEraEnd = 4102444800.0;
  std::vector<ClockCandidate> candidates;
  for (std::size_t c = 0; c < table.columns.size(); ++c) {
    const Column& column = table.columns[c];
    if (column.kind != Column::Kind::kNumber || column.numbers.empty()) continue;
    const double median = Median(column.numbers);
    const bool seconds = median >= kEraStart && median <= kEraEnd;
    const bool nanos = median >= kEraStart * 1e9 && median <= kEraEnd * 1e9;
    if (!seconds && !nanos) continue;
    const Column* next = c + 1 < table.columns.size() ? &table.columns[c + 1] : nullptr;
    const bool stamp = seconds && next && next->kind == Column::Kind::kNumber &&
                       AllIntegers(column.numbers, kEraStart, kEraEnd) &&
                       AllIntegers(next->numbers, 0.0, 1e9);
    ClockCandidate candidate{stamp ? column.name + "+" + next->name + " (secs, nsecs by content)"
                                   : column.name + " (time by content)",
                             stamp ? ClockKind::kHeader : ClockKind::kTimeColumn,
                             {},
                             "",
                             ""};
    for (std::size_t row = 0; row < column.numbers.size(); ++row) {
      const double v = column.numbers[row];
      if (!std::isfinite(v)) {
        candidate.times.push_back(kNoTime);
      } else if (stamp) {
        candidate.times.push_back(StampOrNoTime(v, next->numbers[row]));
      } else {
        candidate.times.push_back(nanos ? NanosOrNoTime(v) : SecondsOrNoTime(v));
      }
    }
    candidates.push_back(std::move(candidate));
    if (stamp) ++c;
  }
  return candidates;
}

// Every clock candidate of a table: named ones, else those found by content.
std::vector<ClockCandidate> TableClocks(const MessageTable& table, const FieldColumns& fields) {
  std::vector<ClockCandidate> clocks = StampCandidates(table);
  if (auto column = TimeColumnCandidate(table, fields)) clocks.push_back(*column);
  if (auto record = RecordCandidate(table)) clocks.push_back(*record);
  if (clocks.empty()) clocks = ContentTimeCandidates(table);
  return clocks;
}

// The first plausible time of each row among the candidates so far: the date for time-of-day
// clocks (GGA time, hhmmss UTC fields).
std::vector<TimeNs> DateReference(const std::vector<ClockCandidate>& candidates) {
  std::vector<ClockCandidate> copy = candidates;
  ApplyPlausibilityRules(copy);
  for (ClockKind kind : {ClockKind::kRecord, ClockKind::kTimeColumn, ClockKind::kHeader}) {
    for (const ClockCandidate& candidate : copy) {
      if (candidate.kind == kind && candidate.problem.empty()) return candidate.times;
    }
  }
  return {};
}

// The GPS UTC field of the selected rows as numbers: a numeric column (lab4 ROS1 gps_msg "UTC")
// or the ROS2 drivers' `string utc` ("184137.00", or a Unix time as text) read by the text
// readers' number rule; a cell that is not a number is NaN (that row has no UTC time).
std::optional<Column> UtcFieldNumbers(const MessageTable& table, const FieldColumns& fields,
                                      const std::vector<std::size_t>& rows) {
  const Column* numeric = fields.Get(NavField::kUtcField);
  const Column* text = numeric ? nullptr : FindTextFieldColumn(table, NavField::kUtcField);
  if (!numeric && !text) return std::nullopt;
  Column selected{(numeric ? numeric : text)->name, Column::Kind::kNumber, {}, {}};
  for (std::size_t row : rows) {
    double value = kNaN;
    if (numeric) {
      value = Value(numeric, row);
    } else if (row >= text->texts.size() ||
               ParseDoubleField(text->texts[row], &value) != NumberStatus::kOk) {
      value = kNaN;
    }
    selected.numbers.push_back(value);
  }
  return selected;
}

// lab4 gps_msg "UTC": a Unix time (ampomah-i, one day off) or hhmmss.ss (patel-avish: 184137.0;
// ramirez-adr's ROS2 driver as text), the time of day dated by the reference clock.
ClockCandidate UtcFieldCandidate(const Column& utc, const std::vector<TimeNs>& reference) {
  ClockCandidate candidate{utc.name + " field", ClockKind::kUtcField, {}, "", ""};
  for (std::size_t row = 0; row < utc.numbers.size(); ++row) {
    const double value = utc.numbers[row];
    const double seconds_of_day = SecondsOfDayFromHhmmss(value);
    if (!std::isfinite(value)) {
      candidate.times.push_back(kNoTime);
    } else if (value > 1e8) {
      candidate.times.push_back(SecondsOrNoTime(value));
    } else if (std::isfinite(seconds_of_day) && row < reference.size() &&
               reference[row] != kNoTime) {
      candidate.times.push_back(TimeOfDayNear(seconds_of_day, reference[row]));
    } else {
      candidate.times.push_back(value == 0 ? 0 : kNoTime);
    }
  }
  return candidate;
}

// Every clock quirk found (nsecs holding seconds, seconds since midnight, a day off, bunched record
// time, ...) becomes a warning with the rule's code.
void WarnClock(const ClockChoice& choice, DriveMetadata& metadata) {
  for (const Warning& warning : choice.rejected) metadata.Warn(warning.code, warning.message);
}

// ---------------------------------------------------------------------------------------------
// IMU rows of one table, in the log's units and the sensor frame.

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

// Says what the loader did with sentences in an unusual form (codes <stream>-sentence-no-checksum,
// <stream>-sentence-bytes-repr).
void ReportSentenceForms(const SentenceForms& forms, const std::string& stream,
                         const std::string& sentence, const std::string& what,
                         DriveMetadata& metadata) {
  if (forms.without_checksum > 0) {
    metadata.Warn(stream + "-sentence-no-checksum",
                  what + ": " + std::to_string(forms.without_checksum) + " of " +
                      std::to_string(forms.parsed) + " " + sentence +
                      " sentences have no *hh checksum: parsed without verification");
  }
  if (forms.bytes_repr > 0) {
    metadata.Warn(stream + "-sentence-bytes-repr",
                  what + ": " + std::to_string(forms.bytes_repr) + " of " +
                      std::to_string(forms.parsed) + " " + sentence +
                      " sentences are Python bytes reprs (b'...\\r\\n'): unwrapped and parsed");
  }
}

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

bool IsImuTable(const MessageTable& table, const FieldColumns& fields) {
  return fields.HasVector(NavField::kAccelX) || fields.HasVector(NavField::kGyroX) ||
         FindSentenceColumn(table, "VNYMR") != nullptr;
}

bool IsMagOnlyTable(const MessageTable& table, const FieldColumns& fields) {
  return fields.HasVector(NavField::kMagX) && !IsImuTable(table, fields);
}

bool IsGpsTable(const MessageTable& table, const FieldColumns& fields) {
  return (fields.Has(NavField::kLatitude) && fields.Has(NavField::kLongitude)) ||
         FindSentenceColumn(table, "GGA") != nullptr;
}

// Rows of a sentence-only table that carry `needle`; a table with decoded fields keeps all rows.
std::vector<std::size_t> StreamRows(const MessageTable& table, const Column* sentences,
                                    bool has_decoded, const std::string& needle) {
  std::vector<std::size_t> rows;
  for (std::size_t row = 0; row < table.size(); ++row) {
    if (has_decoded || !sentences ||
        (row < sentences->texts.size() &&
         sentences->texts[row].find(needle) != std::string::npos)) {
      rows.push_back(row);
    }
  }
  return rows;
}

std::vector<ClockCandidate> SelectRows(std::vector<ClockCandidate> clocks,
                                       const std::vector<std::size_t>& rows) {
  for (ClockCandidate& clock : clocks) {
    std::vector<TimeNs> selected;
    for (std::size_t row : rows)
      selected.push_back(row < clock.times.size() ? clock.times[row] : kNoTime);
    clock.times = std::move(selected);
  }
  return clocks;
}

// A vector with one or two of its three columns (a CSV export that lost
// "imu.linear_acceleration.z") is no vector: its rows would all fail as non-finite, so the missing
// column is named.
void WarnIncompleteVectors(const MessageTable& table, const std::string& what,
                           DriveMetadata& metadata) {
  const FieldColumns fields = FindFieldColumns(table);
  const bool sentences = FindSentenceColumn(table, "VNYMR") != nullptr;
  for (const auto& [x, name] :
       {std::pair{NavField::kAccelX, "accelerometer"}, std::pair{NavField::kGyroX, "gyro"},
        std::pair{NavField::kMagX, "magnetometer"}}) {
    std::string present, missing;
    for (int k = 0; k < 3; ++k) {
      const NavField axis = static_cast<NavField>(static_cast<int>(x) + k);
      if (fields.Has(axis)) {
        AppendToList(present, fields.Get(axis)->name);
      } else {
        AppendToList(missing, NavFieldName(axis) + std::string(" (") +
                                  Join(FieldAliases(axis), " / ") + ")");
      }
    }
    if (present.empty() || missing.empty()) continue;
    metadata.Warn(
        "imu-column-missing",
        what + ": " + name + " column(s) " + present + " without " + missing + ": " +
            (sentences ? "the $VNYMR sentence gives the vector" : "no row has a complete vector"));
  }
}

ImuRows GatherImuRows(const MessageTable& table) {
  ImuRows imu;
  imu.table = &table;
  const FieldColumns fields = FindFieldColumns(table);
  const Column* sentences = FindSentenceColumn(table, "VNYMR");
  imu.has_accel = fields.HasVector(NavField::kAccelX);
  imu.has_gyro = fields.HasVector(NavField::kGyroX);
  imu.has_mag = fields.HasVector(NavField::kMagX);
  imu.has_quat = fields.HasVector(NavField::kQuatX) && fields.Has(NavField::kQuatW);
  imu.has_ypr = fields.HasVector(NavField::kYawDeg);
  imu.has_sentence = sentences != nullptr;
  imu.rows = StreamRows(table, sentences, imu.has_accel || imu.has_gyro, "VNYMR");

  std::vector<ClockCandidate> clocks = TableClocks(table, fields);
  imu.clocks = SelectRows(clocks, imu.rows);
  ApplyPlausibilityRules(imu.clocks);

  const bool sentence_only = !imu.has_accel && !imu.has_gyro;
  const std::size_t n = imu.rows.size();
  imu.accel.reserve(n);
  imu.gyro.reserve(n);
  imu.mag.reserve(n);
  imu.quat.reserve(n);
  imu.ypr_deg.reserve(n);
  imu.sentence.reserve(n);
  imu.raw.reserve(sentences ? n : 0);
  for (std::size_t row : imu.rows) {
    imu.accel.push_back(imu.has_accel ? Vector(fields, NavField::kAccelX, row) : kNaNVector);
    imu.gyro.push_back(imu.has_gyro ? Vector(fields, NavField::kGyroX, row) : kNaNVector);
    imu.mag.push_back(imu.has_mag ? Vector(fields, NavField::kMagX, row) : kNaNVector);
    imu.quat.push_back(imu.has_quat ? Eigen::Vector4d(Value(fields.Get(NavField::kQuatX), row),
                                                      Value(fields.Get(NavField::kQuatY), row),
                                                      Value(fields.Get(NavField::kQuatZ), row),
                                                      Value(fields.Get(NavField::kQuatW), row))
                                    : Eigen::Vector4d::Constant(kNaN));
    imu.ypr_deg.push_back(imu.has_ypr ? Vector(fields, NavField::kYawDeg, row) : kNaNVector);
    std::optional<VnymrSentence> parsed;
    if (sentences) {
      const std::string& text = sentences->texts[row];
      imu.raw.push_back(text);
      const VnymrResult result = ParseVnymr(text);
      if (result.ok()) {
        parsed = result.value;
        imu.forms.Count(text, result.has_checksum);
      } else if (!sentence_only && !text.empty()) {
        ++imu.sentence_failures;
        ++imu.sentence_failure_kinds[NmeaStatusName(result.status)];
      } else if (sentence_only) {
        // The row has nothing else: it is skipped below, counted by the parse problem.
        imu.skipped.Add(std::string("imu: $VNYMR ") + NmeaStatusName(result.status));
      }
    }
    imu.sentence.push_back(parsed);
  }
  return imu;
}

// ---------------------------------------------------------------------------------------------
// Units and cross-checks (IMU).

Eigen::Vector3d SentenceVector(const double (&values)[3]) {
  return {values[0], values[1], values[2]};
}

// Median of |decoded| / |sentence| over rows with both (NaN when none).
template <typename Getter>
double SentenceRatio(const ImuRows& imu, const std::vector<Eigen::Vector3d>& decoded, Getter get,
                     double min_norm) {
  std::vector<double> ratios;
  for (std::size_t i = 0; i < decoded.size(); ++i) {
    if (!imu.sentence[i] || !decoded[i].allFinite()) continue;
    const Eigen::Vector3d s = get(*imu.sentence[i]);
    if (s.norm() > min_norm) ratios.push_back(decoded[i].norm() / s.norm());
  }
  return Median(ratios);
}

UnitDecision ForcedUnit(const std::string& unit, bool mag) {
  if (mag) {
    if (unit == "tesla") return {"tesla", 1.0, "forced by --mag-unit", ""};
    if (unit == "gauss") return {"gauss", kGaussToTesla, "forced by --mag-unit", ""};
    if (unit == "microtesla") return {"microtesla", kMicroteslaToTesla, "forced by --mag-unit", ""};
    throw Error("unknown --mag-unit '" + unit + "': expected auto, tesla, gauss or microtesla");
  }
  if (unit == "rad/s") return {"rad/s", 1.0, "forced by --gyro-unit", ""};
  if (unit == "deg/s") return {"deg/s", kDegToRad, "forced by --gyro-unit", ""};
  if (unit == "rad/s-twice") return {"rad/s-twice", kRadToDeg, "forced by --gyro-unit", ""};
  throw Error("unknown --gyro-unit '" + unit + "': expected auto, rad/s, deg/s or rad/s-twice");
}

UnitDecision DecideMagUnit(const ImuRows& imu, const std::string& option) {
  if (option != "auto") return ForcedUnit(option, true);
  const double ratio = SentenceRatio(
      imu, imu.mag, [](const VnymrSentence& s) { return SentenceVector(s.mag_gauss); }, 1e-3);
  if (std::isfinite(ratio)) {
    UnitDecision decision = MagUnitFromSentenceRatio(ratio);
    if (!decision.unit.empty()) return decision;
  }
  std::vector<double> norms;
  for (const Eigen::Vector3d& m : imu.mag) {
    if (m.allFinite()) norms.push_back(m.norm());
  }
  return MagUnitFromMagnitude(Median(norms));
}

UnitDecision DecideGyroUnit(const ImuRows& imu, const std::vector<TimeNs>& times,
                            const std::string& option) {
  if (option != "auto") return ForcedUnit(option, false);
  const double ratio = SentenceRatio(
      imu, imu.gyro, [](const VnymrSentence& s) { return SentenceVector(s.gyro_radps); }, 1e-3);
  if (std::isfinite(ratio)) {
    UnitDecision decision = GyroUnitFromSentenceRatio(ratio);
    if (!decision.unit.empty()) return decision;
  }
  if (imu.has_ypr || imu.has_quat) {
    // The onboard heading: yaw columns, else the quaternion's yaw (its sign convention is unknown,
    // so only the slope's magnitude is used).
    std::vector<double> down, heading;
    for (std::size_t i = 0; i < imu.gyro.size(); ++i) {
      down.push_back(imu.gyro[i].z());
      heading.push_back(imu.has_ypr ? imu.ypr_deg[i].x() * kDegToRad
                                    : QuaternionToYawPitchRoll(imu.quat[i]).x());
    }
    UnitDecision decision = GyroUnitFromHeadingRate(down, heading, times);
    if (!imu.has_ypr && !decision.unit.empty() && decision.unit != "rad/s") {
      // A quaternion built from degrees fed as radians (ampomah-i) turns 57x too fast and looks
      // exactly like a gyro pi/180 too small: from the quaternion alone, warn and change nothing.
      return {"rad/s", 1.0,
              decision.reason +
                  " (against the orientation quaternion, which may itself be "
                  "scaled: not changed; use --gyro-unit to correct the gyro)",
              "gyro-scale-suspected"};
    }
    if (!decision.unit.empty()) return decision;
  }
  std::vector<double> norms, horizontal;
  for (std::size_t i = 0; i < imu.gyro.size(); ++i) {
    if (imu.gyro[i].allFinite()) norms.push_back(imu.gyro[i].norm());
    if (imu.accel[i].allFinite()) horizontal.push_back(imu.accel[i].head<2>().norm());
  }
  return GyroUnitFromMagnitude(norms, horizontal);
}

// Rows where decoded accel / gyro / mag differ from the sentence (after unit conversion) by more
// than the sentence's printed resolution allows.
struct CrossCheck {
  std::size_t compared = 0;
  std::size_t accel = 0, gyro = 0, mag = 0;
};

bool Differs(const Eigen::Vector3d& a, const Eigen::Vector3d& b, double absolute) {
  if (!a.allFinite() || !b.allFinite()) return false;
  return ((a - b).array().abs() > absolute + 1e-3 * b.array().abs()).any();
}

CrossCheck CrossCheckSentences(const ImuRows& imu, double mag_to_tesla, double gyro_to_radps) {
  CrossCheck check;
  for (std::size_t i = 0; i < imu.rows.size(); ++i) {
    if (!imu.sentence[i]) continue;
    const VnymrSentence& s = *imu.sentence[i];
    if (!imu.accel[i].allFinite() && !imu.gyro[i].allFinite() && !imu.mag[i].allFinite()) continue;
    ++check.compared;
    // Tolerances: one unit of the sentence's last printed digit (+00.471, +00.000720, +00.2457).
    check.accel += Differs(imu.accel[i], SentenceVector(s.accel_mps2), 1.5e-3);
    check.gyro += Differs(imu.gyro[i] * gyro_to_radps, SentenceVector(s.gyro_radps), 1.5e-5);
    check.mag +=
        Differs(imu.mag[i] * mag_to_tesla * kTeslaToGauss, SentenceVector(s.mag_gauss), 1.5e-4);
  }
  return check;
}

void ReportCrossCheck(const CrossCheck& check, const std::string& table, DriveMetadata& metadata) {
  if (check.compared == 0) return;
  const std::size_t worst = std::max({check.accel, check.gyro, check.mag});
  if (worst == 0) return;
  metadata.Warn("imu-sentence-mismatch",
                table + ": of " + Count(check.compared) +
                    " rows with both decoded fields and a $VNYMR sentence, the decoded accel "
                    "differs in " +
                    Count(check.accel) + ", gyro in " + Count(check.gyro) + ", mag in " +
                    Count(check.mag) +
                    " (beyond the sentence's printed resolution); the decoded fields are used");
}

// ---------------------------------------------------------------------------------------------
// Onboard attitude of a row: the $VNYMR sentence first, then yaw/pitch/roll columns, then the
// orientation quaternion (assumed to hold the VN-100's NED Euler angles, as lab4 drivers build it).
OnboardAttitude RowOnboard(const ImuRows& imu, std::size_t i, SensorMounting mounting,
                           bool quaternion_usable) {
  if (imu.sentence[i]) {
    const VnymrSentence& s = *imu.sentence[i];
    return OnboardFromVn100(mounting, s.yaw_deg, s.pitch_deg, s.roll_deg);
  }
  if (imu.has_ypr && imu.ypr_deg[i].allFinite()) {
    return OnboardFromVn100(mounting, imu.ypr_deg[i].x(), imu.ypr_deg[i].y(), imu.ypr_deg[i].z());
  }
  if (quaternion_usable && imu.quat[i].allFinite() && imu.quat[i].norm() > 0.5) {
    const Eigen::Vector3d ypr = QuaternionToYawPitchRoll(imu.quat[i]) * kRadToDeg;
    return OnboardFromVn100(mounting, ypr.x(), ypr.y(), ypr.z());
  }
  return {};
}

// ampomah-i rule: check the quaternion against the sentence; a quaternion made from degrees fed as
// radians (or one that disagrees) is not used.
bool QuaternionUsable(const ImuRows& imu, const std::string& table, DriveMetadata& metadata) {
  if (!imu.has_quat) return false;
  std::size_t compared = 0, degrees = 0, disagree = 0;
  for (std::size_t i = 0; i < imu.rows.size() && compared < 200; ++i) {
    if (!imu.sentence[i] || !imu.quat[i].allFinite() || imu.quat[i].norm() < 0.5) continue;
    ++compared;
    const VnymrSentence& s = *imu.sentence[i];
    if (QuaternionFromDegreesAsRadians(imu.quat[i], s.yaw_deg, s.pitch_deg, s.roll_deg)) {
      ++degrees;
      continue;
    }
    const Eigen::Vector3d ypr = QuaternionToYawPitchRoll(imu.quat[i]) * kRadToDeg;
    if (std::abs(WrapAngle((ypr.x() - s.yaw_deg) * kDegToRad)) > 2.0 * kDegToRad) ++disagree;
  }
  if (compared == 0) {
    if (!imu.has_sentence && !imu.has_ypr) {
      metadata.Warn("onboard-from-quaternion",
                    table +
                        ": onboard yaw/pitch/roll taken from imu.orientation, read as the "
                        "VN-100's NED Euler angles (yaw = compass heading)");
    }
    return true;
  }
  if (degrees * 2 > compared) {
    metadata.Warn("onboard-quaternion-degrees",
                  table +
                      ": imu.orientation was built from the $VNYMR angles in degrees fed as "
                      "radians (" +
                      Count(degrees) + " of " + Count(compared) +
                      " rows checked); ignored, the sentence's yaw/pitch/roll are used");
    return false;
  }
  if (disagree * 2 > compared) {
    metadata.Warn("onboard-quaternion-mismatch",
                  table + ": imu.orientation disagrees with the $VNYMR yaw by more than 2 deg in " +
                      Count(disagree) + " of " + Count(compared) +
                      " rows checked; ignored, the sentence's yaw/pitch/roll are used");
    return false;
  }
  return true;
}

// One IMU table turned into samples (SI, vehicle frame), in row order with their times.
struct ImuPart {
  std::vector<ImuSample> samples;
  std::vector<std::string> raw;
  ClockChoice clock;
  UnitDecision mag_unit, gyro_unit;
};

ImuPart BuildImuPart(const ImuRows& imu, const LoadOptions& options, const std::string& what,
                     DriveMetadata& metadata) {
  ImuPart part;
  part.clock = ChooseClock(imu.clocks, options.imu_clock, what);
  WarnClock(part.clock, metadata);
  const std::vector<TimeNs>& times = imu.clocks[part.clock.index].times;
  part.mag_unit = imu.has_mag ? DecideMagUnit(imu, options.mag_unit)
                              : UnitDecision{"gauss", kGaussToTesla, "from $VNYMR (gauss)", ""};
  part.gyro_unit = imu.has_gyro ? DecideGyroUnit(imu, times, options.gyro_unit)
                                : UnitDecision{"rad/s", 1.0, "from $VNYMR (rad/s)", ""};
  ReportCrossCheck(CrossCheckSentences(imu, part.mag_unit.to_si, part.gyro_unit.to_si), what,
                   metadata);
  if (imu.sentence_failures > 0) {
    std::string kinds;
    for (const auto& [kind, n] : imu.sentence_failure_kinds)
      AppendToList(kinds, Count(n) + " " + kind);
    metadata.Warn("imu-sentence-unparsed", what + ": " + Count(imu.sentence_failures) +
                                               " rows have decoded fields but an unusable $VNYMR "
                                               "sentence (" +
                                               kinds + "); their decoded fields are kept");
  }
  ReportSentenceForms(imu.forms, "imu", "$VNYMR", what, metadata);
  const bool quaternion_usable = QuaternionUsable(imu, what, metadata);
  const SensorMounting mounting = options.mounting;
  const bool sentence_only = !imu.has_accel && !imu.has_gyro;

  std::vector<TimeNs> row_times;
  std::vector<ImuSample> rows;
  std::vector<std::string_view> raws;
  row_times.reserve(imu.rows.size());
  rows.reserve(imu.rows.size());
  raws.reserve(imu.has_sentence ? imu.rows.size() : 0);
  SkipCounts skipped = imu.skipped;
  for (std::size_t i = 0; i < imu.rows.size(); ++i) {
    if (sentence_only && !imu.sentence[i]) continue;  // counted while gathering
    Eigen::Vector3d accel = imu.accel[i], gyro = imu.gyro[i] * part.gyro_unit.to_si;
    Eigen::Vector3d mag = imu.mag[i] * part.mag_unit.to_si;
    if (imu.sentence[i]) {  // rows with only a sentence are filled from it
      const VnymrSentence& s = *imu.sentence[i];
      if (!imu.has_accel) accel = SentenceVector(s.accel_mps2);
      if (!imu.has_gyro) gyro = SentenceVector(s.gyro_radps);
      if (!imu.has_mag) mag = SentenceVector(s.mag_gauss) * kGaussToTesla;
    }
    const bool mag_expected = imu.has_mag || imu.sentence[i].has_value();
    if (!accel.allFinite() || !gyro.allFinite() || (mag_expected && !mag.allFinite())) {
      skipped.Add("imu: non-finite field");
      continue;
    }
    ImuSample sample;
    sample.time_ns = times[i];
    sample.accel_mps2 = SensorToVehicle(mounting, accel);
    sample.gyro_radps = SensorToVehicle(mounting, gyro);
    if (mag_expected) sample.mag_tesla = SensorToVehicle(mounting, mag);
    sample.onboard = RowOnboard(imu, i, mounting, quaternion_usable);
    rows.push_back(sample);
    row_times.push_back(times[i]);
    if (imu.has_sentence) raws.push_back(imu.raw[i]);
  }
  const TimelineFilter filter = FilterTimeline(row_times);
  for (const auto& [kind, n] : filter.skipped.counts()) skipped.Add("imu: " + kind, n);
  part.samples.reserve(filter.kept.size());
  part.raw.reserve(imu.has_sentence ? filter.kept.size() : 0);
  for (std::size_t k : filter.kept) {
    part.samples.push_back(rows[k]);
    if (imu.has_sentence) part.raw.emplace_back(raws[k]);
  }
  metadata.skipped.Merge(skipped);
  return part;
}

// ---------------------------------------------------------------------------------------------
// Separate magnetometer topics (sensor_msgs/MagneticField): merged into the IMU by time.

struct MagPart {
  std::vector<TimeNs> times;
  std::vector<Eigen::Vector3d> mag_tesla_vehicle;
};

MagPart BuildMagPart(const MessageTable& table, const LoadOptions& options, const std::string& what,
                     DriveMetadata& metadata) {
  MagPart part;
  ImuRows rows;  // reuse the row gathering for the clock and the unit rule
  rows.table = &table;
  const FieldColumns fields = FindFieldColumns(table);
  for (std::size_t row = 0; row < table.size(); ++row) {
    rows.rows.push_back(row);
    rows.mag.push_back(Vector(fields, NavField::kMagX, row));
    rows.sentence.emplace_back();
  }
  rows.has_mag = true;
  std::vector<ClockCandidate> clocks = TableClocks(table, fields);
  ApplyPlausibilityRules(clocks);
  const ClockChoice clock = ChooseClock(clocks, options.imu_clock, what);
  WarnClock(clock, metadata);
  const UnitDecision unit = DecideMagUnit(rows, options.mag_unit);
  if (!unit.warning.empty()) metadata.Warn(unit.warning, what + ": " + unit.reason);
  const TimelineFilter filter = FilterTimeline(clocks[clock.index].times);
  for (const auto& [kind, n] : filter.skipped.counts()) metadata.skipped.Add("mag: " + kind, n);
  for (std::size_t k : filter.kept) {
    if (!rows.mag[k].allFinite()) {
      metadata.skipped.Add("mag: non-finite field");
      continue;
    }
    part.times.push_back(clocks[clock.index].times[k]);
    part.mag_tesla_vehicle.push_back(SensorToVehicle(options.mounting, rows.mag[k] * unit.to_si));
  }
  metadata.Warn("mag-separate-topic", what + ": magnetometer on its own topic (clock " +
                                          clock.name + "), merged into the IMU by nearest time");
  return part;
}

// Each IMU sample takes the nearest magnetometer sample within half the larger median period.
void MergeMagByTime(const MagPart& mag, ImuSeries& imu, DriveMetadata& metadata) {
  if (mag.times.empty()) return;
  std::vector<TimeNs> imu_times;
  for (const ImuSample& s : imu.samples) imu_times.push_back(s.time_ns);
  const double period_s = std::max(1.0 / std::max(MedianRateHz(imu_times), 1e-9),
                                   1.0 / std::max(MedianRateHz(mag.times), 1e-9));
  const TimeNs window = SecondsToNanos(0.5 * std::min(period_s, 10.0));
  std::size_t unmatched = 0;
  for (ImuSample& sample : imu.samples) {
    auto it = std::lower_bound(mag.times.begin(), mag.times.end(), sample.time_ns);
    std::size_t best = mag.times.size();
    TimeNs best_dt = window + 1;
    for (auto candidate : {it, it == mag.times.begin() ? it : it - 1}) {
      if (candidate == mag.times.end()) continue;
      const TimeNs dt = std::abs(*candidate - sample.time_ns);
      if (dt < best_dt) {
        best_dt = dt;
        best = static_cast<std::size_t>(candidate - mag.times.begin());
      }
    }
    if (best < mag.times.size()) {
      sample.mag_tesla = mag.mag_tesla_vehicle[best];
    } else {
      ++unmatched;
    }
  }
  if (unmatched > 0) {
    metadata.Warn("mag-unmatched", Count(unmatched) +
                                       " IMU samples have no magnetometer sample "
                                       "within half a period; their field is NaN");
  }
}

// ---------------------------------------------------------------------------------------------
// GPS.

struct GpsPart {
  std::vector<GpsFix> fixes;
  std::vector<std::string> raw;
  ClockChoice clock;
};

// NavSatFix status (-1 no fix, 0 fix, 1 SBAS, 2 GBAS) as a GGA quality (0 invalid, 1 GPS, 2 DGPS).
int QualityFromNavSatStatus(double status) {
  if (!std::isfinite(status)) return -1;
  if (status < 0) return 0;
  return status == 0 ? 1 : 2;
}

// The GPS clocks: the table's, then the UTC field and the GGA time of day dated by the first
// plausible of them (patel-avish: UTC = hhmmss; ampomah-i: UTC a day off; GGA hhmmss.ss).
std::vector<ClockCandidate> GpsClockCandidates(const MessageTable& table,
                                               const FieldColumns& fields,
                                               const std::vector<std::size_t>& rows,
                                               const std::vector<GgaResult>& parsed) {
  std::vector<ClockCandidate> clocks = SelectRows(TableClocks(table, fields), rows);
  const std::vector<TimeNs> reference = DateReference(clocks);
  if (const std::optional<Column> utc = UtcFieldNumbers(table, fields, rows)) {
    clocks.push_back(UtcFieldCandidate(*utc, reference));
  }
  if (!parsed.empty() && !reference.empty()) {
    ClockCandidate gga{"GGA time of day", ClockKind::kSentence, {}, "", ""};
    for (std::size_t i = 0; i < rows.size(); ++i) {
      const bool usable = parsed[i].ok() && std::isfinite(parsed[i].value.utc_time_of_day_s) &&
                          reference[i] != kNoTime;
      gga.times.push_back(usable ? TimeOfDayNear(parsed[i].value.utc_time_of_day_s, reference[i])
                                 : kNoTime);
    }
    clocks.push_back(gga);
  }
  return clocks;
}

GpsPart BuildGpsPart(const MessageTable& table, const LoadOptions& options, const std::string& what,
                     DriveMetadata& metadata) {
  GpsPart part;
  const FieldColumns fields = FindFieldColumns(table);
  const Column* sentences = FindSentenceColumn(table, "GGA");
  const bool has_decoded = fields.Has(NavField::kLatitude) && fields.Has(NavField::kLongitude);
  const std::vector<std::size_t> rows = StreamRows(table, sentences, has_decoded, "GGA,");

  std::vector<GgaResult> parsed;
  SentenceForms forms;
  for (std::size_t row : rows) {
    if (!sentences) continue;
    parsed.push_back(ParseGga(sentences->texts[row]));
    if (parsed.back().ok()) forms.Count(sentences->texts[row], parsed.back().has_checksum);
  }
  ReportSentenceForms(forms, "gps", "GGA", what, metadata);
  std::vector<ClockCandidate> clocks = GpsClockCandidates(table, fields, rows, parsed);
  ApplyPlausibilityRules(clocks);
  part.clock = ChooseClock(clocks, options.gps_clock, what);
  WarnClock(part.clock, metadata);
  const std::vector<TimeNs>& times = clocks[part.clock.index].times;

  std::vector<GpsFix> candidates;
  std::vector<TimeNs> candidate_times;
  std::vector<std::string> raws;
  std::size_t mismatched = 0, compared = 0, utm_disagree = 0;
  double worst_utm_m = 0.0;
  for (std::size_t i = 0; i < rows.size(); ++i) {
    const std::size_t row = rows[i];
    GpsFix fix;
    const GgaSentence* gga = !parsed.empty() && parsed[i].ok() ? &parsed[i].value : nullptr;
    if (has_decoded) {
      fix.latitude_deg = Value(fields.Get(NavField::kLatitude), row);
      fix.longitude_deg = Value(fields.Get(NavField::kLongitude), row);
      fix.altitude_m = Value(fields.Get(NavField::kAltitude), row);
      fix.hdop = Value(fields.Get(NavField::kHdop), row);
      const double quality = Value(fields.Get(NavField::kFixQuality), row);
      fix.fix_quality =
          std::isfinite(quality)
              ? static_cast<int>(quality)
              : QualityFromNavSatStatus(Value(fields.Get(NavField::kNavSatStatus), row));
      const double sats = Value(fields.Get(NavField::kSatellites), row);
      if (std::isfinite(sats)) fix.satellites = static_cast<int>(sats);
    } else if (!gga) {
      metadata.skipped.Add(std::string("gps: GGA ") + NmeaStatusName(parsed[i].status));
      continue;
    }
    if (gga) {  // fill what the decoded fields lack; cross-check what both have
      if (has_decoded && std::isfinite(fix.latitude_deg)) {
        ++compared;
        mismatched += std::abs(fix.latitude_deg - gga->latitude_deg) > 1e-6 ||
                      std::abs(fix.longitude_deg - gga->longitude_deg) > 1e-6;
      }
      if (!std::isfinite(fix.latitude_deg)) fix.latitude_deg = gga->latitude_deg;
      if (!std::isfinite(fix.longitude_deg)) fix.longitude_deg = gga->longitude_deg;
      if (!std::isfinite(fix.altitude_m)) fix.altitude_m = gga->altitude_m;
      if (!std::isfinite(fix.hdop)) fix.hdop = gga->hdop;
      if (fix.fix_quality < 0) fix.fix_quality = gga->fix_quality;
      if (fix.satellites < 0) fix.satellites = gga->satellites;
    }
    if (!std::isfinite(fix.latitude_deg) || !std::isfinite(fix.longitude_deg)) {
      metadata.skipped.Add("gps: non-finite field");
      continue;
    }
    if (fix.fix_quality == 0) {
      metadata.skipped.Add("gps: fix quality 0");
      continue;
    }
    if (fix.latitude_deg == 0.0 && fix.longitude_deg == 0.0) {
      metadata.skipped.Add("gps: zero position");
      continue;
    }
    if (std::abs(fix.latitude_deg) > 84.0 || std::abs(fix.longitude_deg) > 180.0) {
      metadata.skipped.Add("gps: position out of range");
      continue;
    }
    // UTM from latitude/longitude (GeographicLib), never from the log; the log's UTM is compared.
    const UtmCoordinate utm = LatLonToUtm(fix.latitude_deg, fix.longitude_deg);
    fix.utm_easting_m = utm.easting_m;
    fix.utm_northing_m = utm.northing_m;
    fix.utm_zone = utm.zone;
    fix.utm_northern = utm.northern;
    const double log_e = Value(fields.Get(NavField::kUtmEasting), row);
    const double log_n = Value(fields.Get(NavField::kUtmNorthing), row);
    if (std::isfinite(log_e) && std::isfinite(log_n)) {
      const double d = std::hypot(log_e - utm.easting_m, log_n - utm.northing_m);
      worst_utm_m = std::max(worst_utm_m, d);
      utm_disagree += d > 1.0;
    }
    candidates.push_back(fix);
    candidate_times.push_back(times[i]);
    raws.push_back(sentences ? sentences->texts[row] : std::string());
  }
  if (mismatched > 0) {
    metadata.Warn("gps-sentence-mismatch",
                  what + ": latitude/longitude differ from the GGA sentence in " +
                      Count(mismatched) + " of " + Count(compared) +
                      " rows; the decoded fields are used");
  }
  if (utm_disagree > 0) {
    metadata.Warn("gps-utm-mismatch",
                  what +
                      ": the log's UTM fields differ from GeographicLib's UTM of its "
                      "latitude/longitude by more than 1 m in " +
                      Count(utm_disagree) + " rows (worst " + Format("%.1f", worst_utm_m) +
                      " m); the computed UTM is used");
  }
  const TimelineFilter filter = FilterTimeline(candidate_times);
  for (const auto& [kind, n] : filter.skipped.counts()) metadata.skipped.Add("gps: " + kind, n);
  for (std::size_t k : filter.kept) {
    GpsFix fix = candidates[k];
    fix.time_ns = candidate_times[k];
    part.fixes.push_back(fix);
    if (sentences) part.raw.push_back(raws[k]);
  }
  return part;
}

// Consecutive fixes at exactly the same position: a receiver repeating a stale fix (or a parked
// car). Kept, counted and reported.
void ReportRepeatedFixes(const GpsSeries& gps, DriveMetadata& metadata) {
  std::size_t repeated = 0;
  for (std::size_t i = 1; i < gps.fixes.size(); ++i) {
    repeated += gps.fixes[i].latitude_deg == gps.fixes[i - 1].latitude_deg &&
                gps.fixes[i].longitude_deg == gps.fixes[i - 1].longitude_deg;
  }
  if (repeated > 0) {
    metadata.Warn("gps-repeated-fix",
                  Count(repeated) +
                      " fixes repeat the previous position exactly (stale fixes or a "
                      "stationary car); kept");
  }
}

// ---------------------------------------------------------------------------------------------
// Selection of tables.

bool TopicMatches(const MessageTable& table, const std::string& wanted) {
  return StripSlash(table.topic) == StripSlash(wanted) || table.source_file == wanted;
}

std::string ListTopics(const LogContents& contents) {
  std::string list;
  for (const MessageTable& table : contents.tables) {
    AppendToList(list, TableNameAndType(table) + (table.size() == 0 ? " (no messages)" : ""));
  }
  return list.empty() ? "none" : list;
}

// What the readers said about a damaged container (truncated, corrupt chunks, skipped records):
// appended to "no stream" errors, which would otherwise hide why the streams are missing.
std::string ReaderRemarks(const LogContents& contents) {
  std::string remarks;
  for (const Warning& warning : contents.warnings) {
    AppendToList(remarks, warning.code + ": " + warning.message, "; ");
  }
  for (const auto& [kind, n] : contents.skipped.counts()) {
    AppendToList(remarks, Count(n) + " skipped: " + kind, "; ");
  }
  return remarks.empty() ? "" : " (the reader reported: " + remarks + ")";
}

// Tables of a stream's type without a single message (a topic recorded but never published, or
// whose messages a damaged file lost) are no stream: they are named, not chosen.
std::vector<const MessageTable*> WithoutEmptyTables(
    const std::vector<const MessageTable*>& candidates, const std::string& stream,
    DriveMetadata& metadata) {
  std::vector<const MessageTable*> kept;
  std::string empty;
  for (const MessageTable* table : candidates) {
    if (table->size() > 0) {
      kept.push_back(table);
    } else {
      AppendToList(empty, TableNameAndType(*table));
    }
  }
  if (!empty.empty()) {
    metadata.Warn(stream + "-topic-empty", stream + " topics without messages, not used: " + empty);
  }
  return kept;
}

// The tables of one stream: the topic requested, else every table of the most frequent topic
// (split files of one recording share it); others are named in a warning.
std::vector<const MessageTable*> SelectTables(const LogContents& contents,
                                              const std::vector<const MessageTable*>& candidates,
                                              const std::string& wanted, const std::string& stream,
                                              DriveMetadata& metadata) {
  std::vector<const MessageTable*> chosen;
  if (!wanted.empty()) {
    bool matched = false;
    std::string empty;  // matching topics without messages
    for (const MessageTable& table : contents.tables) {
      if (!TopicMatches(table, wanted)) continue;
      matched = true;
      if (table.size() == 0) AppendToList(empty, TableNameAndType(table));
      if (std::find(candidates.begin(), candidates.end(), &table) != candidates.end()) {
        chosen.push_back(&table);
      }
    }
    if (matched && chosen.empty() && !empty.empty()) {
      throw Error("--" + stream + "-topic '" + wanted + "' holds no messages (an empty topic: " +
                  empty + "); the log holds: " + ListTopics(contents));
    }
    if (matched && chosen.empty()) {
      throw Error("--" + stream + "-topic '" + wanted + "' holds no " + stream +
                  " data (no matching columns or sentences, see docs/loading.md); the log holds: " +
                  ListTopics(contents));
    }
    if (chosen.empty()) {
      throw Error("--" + stream + "-topic '" + wanted + "' is not in " +
                  (contents.files.empty() ? std::string("the log") : contents.files.front()) +
                  "; it holds: " + ListTopics(contents));
    }
    return chosen;
  }
  std::map<std::string, std::size_t> rows_by_topic;
  for (const MessageTable* table : candidates) rows_by_topic[TableName(*table)] += table->size();
  std::string best;
  std::size_t best_rows = 0;
  for (const auto& [topic, rows] : rows_by_topic) {
    if (rows > best_rows || best.empty()) {
      best = topic;
      best_rows = rows;
    }
  }
  std::string ignored;
  for (const MessageTable* table : candidates) {
    if (TableName(*table) == best) {
      chosen.push_back(table);
    } else {
      AppendToList(ignored, TableName(*table));
    }
  }
  if (!ignored.empty()) {
    metadata.Warn(stream + "-several-topics", "several " + stream + " streams: using " + best +
                                                  ", ignoring " + ignored + " (choose with --" +
                                                  stream + "-topic)");
  }
  return chosen;
}

// ---------------------------------------------------------------------------------------------
// Stream summaries.

// The count, median rate, duration and gaps of a stream's sample times.
void FillStreamTiming(const std::vector<TimeNs>& times, const LoadOptions& options,
                      StreamInfo& info) {
  info.count = times.size();
  info.rate_hz = MedianRateHz(times);
  info.duration_s = times.size() > 1 ? NanosToSeconds(times.back() - times.front()) : 0.0;
  info.gaps = FindGaps(times, options.gap_factor);
}

void FillStreamInfo(const std::vector<const MessageTable*>& tables,
                    const std::vector<TimeNs>& times, const ClockChoice& clock,
                    const LoadOptions& options, StreamInfo& info) {
  for (const MessageTable* table : tables) {
    if (std::find(info.source_files.begin(), info.source_files.end(), table->source_file) ==
        info.source_files.end()) {
      info.source_files.push_back(table->source_file);
    }
  }
  info.topic = TableName(*tables.front());
  info.message_type = tables.front()->message_type;
  info.clock = clock.name;
  info.clock_reason = clock.reason;
  FillStreamTiming(times, options, info);
}

// Merges parts of several tables by time; a time already present is a cross-file duplicate.
template <typename Item>
void SortByTime(std::vector<Item>& items, std::vector<std::string>& raw, TimeNs Item::*time,
                SkipCounts& skipped, const std::string& stream) {
  std::vector<std::size_t> order(items.size());
  for (std::size_t i = 0; i < order.size(); ++i) order[i] = i;
  std::stable_sort(order.begin(), order.end(),
                   [&](std::size_t a, std::size_t b) { return items[a].*time < items[b].*time; });
  std::vector<Item> sorted;
  std::vector<std::string> sorted_raw;
  for (std::size_t k : order) {
    if (!sorted.empty() && sorted.back().*time == items[k].*time) {
      skipped.Add(stream + ": duplicate time stamp across files");
      continue;
    }
    sorted.push_back(items[k]);
    if (!raw.empty()) sorted_raw.push_back(std::move(raw[k]));  // each k once: a permutation
  }
  items = std::move(sorted);
  raw = std::move(sorted_raw);
}

void WarnUnit(const UnitDecision& unit, const std::string& what, DriveMetadata& metadata) {
  if (!unit.warning.empty()) metadata.Warn(unit.warning, what + ": " + unit.reason);
}

// At rest the vehicle-frame accelerometer reads +g on z; a median near -g means the data is
// already in the vehicle frame or the mounting is wrong.
void CheckGravity(const ImuSeries& imu, DriveMetadata& metadata) {
  std::vector<double> z, norm;
  for (const ImuSample& s : imu.samples) {
    z.push_back(s.accel_mps2.z());
    norm.push_back(s.accel_mps2.norm());
  }
  if (z.empty()) return;
  const double median_z = Median(z), median_norm = Median(norm);
  if (median_norm < 0.5 * kStandardGravityMps2 || median_norm > 1.5 * kStandardGravityMps2) {
    metadata.Warn("accel-unit-suspect", Format("median |accel| = %.3g, not about 9.8 m/s^2: the "
                                               "accelerometer may not be in m/s^2",
                                               median_norm));
  } else if (median_z < -0.5 * kStandardGravityMps2) {
    metadata.Warn("imu-frame-suspect",
                  Format("vehicle-frame accel z has median %.2f m/s^2 (should be about +9.8 with "
                         "z up): the data may already be in the vehicle frame (--mounting "
                         "vehicle) or the sensor is mounted upside down",
                         median_z));
  }
}

// "file:topic" (or the file alone for CSVs and text logs): how warnings name a table.
std::string TableLabel(const MessageTable& table) {
  return table.source_file +
         (table.topic.empty() || table.topic == table.source_file ? "" : ":" + table.topic);
}

// ramirez-adr: the VN-100 ran at 1 Hz. Later stages integrate the gyro, so say so loudly.
void WarnLowImuRate(const StreamInfo& imu, const LoadOptions& options, DriveMetadata& metadata) {
  if (imu.count > 1 && imu.rate_hz < options.min_imu_rate_hz) {
    metadata.Warn("imu-low-rate",
                  Format("IMU LOW RATE: the IMU runs at %.2f Hz, below %.0f Hz: gyro integration "
                         "and dead reckoning will be poor (the VN-100 normally runs at 40 Hz)",
                         imu.rate_hz, options.min_imu_rate_hz));
  }
}

void WarnGaps(const std::string& stream, const StreamInfo& info, const LoadOptions& options,
              DriveMetadata& metadata) {
  if (info.gaps.empty()) return;
  double longest = 0.0;
  for (const Gap& gap : info.gaps) longest = std::max(longest, gap.duration_s());
  metadata.Warn(stream + "-gaps", Count(info.gaps.size()) + " " + stream + " gaps longer than " +
                                      Format("%.0f", options.gap_factor) +
                                      " median periods (longest " + Format("%.1f", longest) +
                                      " s)");
}

void AssembleImu(const std::vector<const MessageTable*>& imu_tables,
                 const std::vector<const MessageTable*>& mag_tables, const LoadOptions& options,
                 Drive& drive) {
  DriveMetadata& metadata = drive.metadata;
  ClockChoice first_clock;
  for (const MessageTable* table : imu_tables) {
    const std::string what = TableLabel(*table);
    WarnIncompleteVectors(*table, what, metadata);
    ImuRows rows = GatherImuRows(*table);
    ImuPart part = BuildImuPart(rows, options, what, metadata);
    if (table == imu_tables.front()) {
      first_clock = part.clock;
      metadata.mag_unit_detected = rows.has_mag || rows.has_sentence ? part.mag_unit.unit : "";
      metadata.gyro_unit_detected = part.gyro_unit.unit;
    }
    WarnUnit(part.mag_unit, what, metadata);
    WarnUnit(part.gyro_unit, what, metadata);
    drive.imu.samples.insert(drive.imu.samples.end(), part.samples.begin(), part.samples.end());
    drive.imu.raw_sentences.insert(drive.imu.raw_sentences.end(),
                                   std::make_move_iterator(part.raw.begin()),
                                   std::make_move_iterator(part.raw.end()));
  }
  if (drive.imu.raw_sentences.size() != drive.imu.samples.size()) drive.imu.raw_sentences.clear();
  if (imu_tables.size() > 1) {
    SortByTime(drive.imu.samples, drive.imu.raw_sentences, &ImuSample::time_ns, metadata.skipped,
               "imu");
  }
  for (const MessageTable* table : mag_tables) {
    MergeMagByTime(BuildMagPart(*table, options, TableLabel(*table), metadata), drive.imu,
                   metadata);
    if (metadata.mag_unit_detected.empty()) metadata.mag_unit_detected = "tesla";
  }
  std::vector<TimeNs> times;
  for (const ImuSample& s : drive.imu.samples) times.push_back(s.time_ns);
  FillStreamInfo(imu_tables, times, first_clock, options, metadata.imu);
  CheckGravity(drive.imu, metadata);
  WarnLowImuRate(metadata.imu, options, metadata);
  WarnGaps("imu", metadata.imu, options, metadata);
}

void AssembleGps(const std::vector<const MessageTable*>& gps_tables, const LoadOptions& options,
                 Drive& drive) {
  DriveMetadata& metadata = drive.metadata;
  ClockChoice first_clock;
  for (const MessageTable* table : gps_tables) {
    GpsPart part = BuildGpsPart(*table, options, TableLabel(*table), metadata);
    if (table == gps_tables.front()) first_clock = part.clock;
    drive.gps.fixes.insert(drive.gps.fixes.end(), part.fixes.begin(), part.fixes.end());
    drive.gps.raw_sentences.insert(drive.gps.raw_sentences.end(), part.raw.begin(), part.raw.end());
  }
  if (drive.gps.raw_sentences.size() != drive.gps.fixes.size()) drive.gps.raw_sentences.clear();
  if (gps_tables.size() > 1) {
    SortByTime(drive.gps.fixes, drive.gps.raw_sentences, &GpsFix::time_ns, metadata.skipped, "gps");
  }
  std::vector<TimeNs> times;
  for (const GpsFix& f : drive.gps.fixes) times.push_back(f.time_ns);
  FillStreamInfo(gps_tables, times, first_clock, options, metadata.gps);
  ReportRepeatedFixes(drive.gps, metadata);
  WarnGaps("gps", metadata.gps, options, metadata);
}

void ReportSegments(const Drive& drive, const LoadOptions& options, DriveMetadata& metadata) {
  std::vector<TimeNs> times;
  for (const ImuSample& s : drive.imu.samples) times.push_back(s.time_ns);
  for (const GpsFix& f : drive.gps.fixes) times.push_back(f.time_ns);
  metadata.segments = SplitSegments(times, options.segment_gap_s);
  if (metadata.segments.size() > 1) {
    std::string list;
    for (std::size_t i = 0; i < metadata.segments.size(); ++i) {
      const RecordingSegment& s = metadata.segments[i];
      list += (i ? "; " : "") + Format("%.1f s", NanosToSeconds(s.end_ns - s.start_ns));
      if (i > 0) {
        list += Format(" after a %.0f s pause",
                       NanosToSeconds(s.start_ns - metadata.segments[i - 1].end_ns));
      }
    }
    metadata.Warn(
        "recording-segments",
        Count(metadata.segments.size()) + " recordings in one log, split at pauses longer than " +
            Format("%.0f", options.segment_gap_s) + " s: " + list +
            (options.segment == 0
                 ? "; the estimators treat the log as one recording across the pauses: "
                   "use --segment N (or --calibration-segment / --drive-segment N) to analyse one"
                 : ""));
  }
}

// Keeps the items (and their parallel raw sentences) inside [start, end].
template <typename Item>
void KeepWithin(std::vector<Item>& items, std::vector<std::string>& raw, TimeNs start, TimeNs end) {
  std::vector<Item> kept;
  std::vector<std::string> kept_raw;
  for (std::size_t i = 0; i < items.size(); ++i) {
    if (items[i].time_ns < start || items[i].time_ns > end) continue;
    kept.push_back(items[i]);
    if (i < raw.size()) kept_raw.push_back(std::move(raw[i]));
  }
  items = std::move(kept);
  raw = std::move(kept_raw);
}

// The stream summary of the samples left.
template <typename Item>
void RefreshStreamInfo(const std::vector<Item>& items, const LoadOptions& options,
                       StreamInfo& info) {
  std::vector<TimeNs> times;
  for (const Item& item : items) times.push_back(item.time_ns);
  FillStreamTiming(times, options, info);
}

// --segment N: only the N-th recording of the log is kept; what is left out is reported.
void SelectSegment(const LoadOptions& options, Drive& drive) {
  DriveMetadata& metadata = drive.metadata;
  if (options.segment == 0) return;
  const std::string file = metadata.source_files.empty() ? "log" : metadata.source_files.front();
  if (options.segment < 0 || static_cast<std::size_t>(options.segment) > metadata.segments.size()) {
    throw Error(file + ": recording segment " + std::to_string(options.segment) +
                " (--segment, --calibration-segment or --drive-segment): expected 0 (the whole "
                "log) or 1.." +
                std::to_string(metadata.segments.size()) + ", the log's recording segments");
  }
  const RecordingSegment segment = metadata.segments[static_cast<std::size_t>(options.segment - 1)];
  const std::size_t imu_before = drive.imu.size(), gps_before = drive.gps.size();
  KeepWithin(drive.imu.samples, drive.imu.raw_sentences, segment.start_ns, segment.end_ns);
  KeepWithin(drive.gps.fixes, drive.gps.raw_sentences, segment.start_ns, segment.end_ns);
  if (imu_before > 0) RefreshStreamInfo(drive.imu.samples, options, metadata.imu);
  if (gps_before > 0) RefreshStreamInfo(drive.gps.fixes, options, metadata.gps);
  metadata.Warn("segment-selected", "recording segment " + std::to_string(options.segment) +
                                        " of " + Count(metadata.segments.size()) +
                                        Format(" used (%.1f s); left out: ",
                                               NanosToSeconds(segment.end_ns - segment.start_ns)) +
                                        Count(imu_before - drive.imu.size()) + " IMU samples, " +
                                        Count(gps_before - drive.gps.size()) + " GPS fixes");
  metadata.segments = {segment};
}

void CheckOverlap(const Drive& drive, DriveMetadata& metadata) {
  if (drive.imu.empty() || drive.gps.empty()) return;
  const TimeNs imu0 = drive.imu.samples.front().time_ns, imu1 = drive.imu.samples.back().time_ns;
  const TimeNs gps0 = drive.gps.fixes.front().time_ns, gps1 = drive.gps.fixes.back().time_ns;
  if (gps1 < imu0 || gps0 > imu1) {
    metadata.Warn(
        "streams-do-not-overlap",
        Format("the IMU (%.0f..%.0f s) and ", NanosToSeconds(imu0), NanosToSeconds(imu1)) +
            Format("GPS (%.0f..%.0f s) time ranges do not overlap: the clocks disagree "
                   "(see --imu-clock / --gps-clock)",
                   NanosToSeconds(gps0), NanosToSeconds(gps1)));
  }
}

// When nothing else could check the gyro scale (no $VNYMR, no onboard attitude), compare it with
// the turning the accelerometer and GPS speed show.
void CheckGyroAgainstTurning(const Drive& drive, const LoadOptions& options,
                             DriveMetadata& metadata) {
  if (options.gyro_unit != "auto" || drive.imu.empty() || drive.gps.empty()) return;
  if (!drive.imu.raw_sentences.empty()) return;
  for (const ImuSample& s : drive.imu.samples) {
    if (s.has_onboard()) return;
  }
  const UnitDecision decision = GyroUnitFromTurning(drive.imu, drive.gps);
  if (!decision.warning.empty()) metadata.Warn(decision.warning, decision.reason);
}

// A sensor mounted the other way round than --mounting says: accel x against the GPS speed
// changes (MountingFromSpeedChanges); warned, not changed.
void CheckMountingAgainstGps(const Drive& drive, DriveMetadata& metadata) {
  if (drive.imu.empty() || drive.gps.empty()) return;
  const UnitDecision decision = MountingFromSpeedChanges(drive.imu, drive.gps);
  if (!decision.warning.empty()) metadata.Warn(decision.warning, decision.reason);
}

// Tables that hold no stream (e.g. /rosout) are named, not silently dropped.
void ReportIgnoredTables(const LogContents& contents,
                         const std::vector<std::vector<const MessageTable*>>& used,
                         DriveMetadata& metadata) {
  std::string ignored;
  for (const MessageTable& table : contents.tables) {
    bool is_used = false;
    for (const auto& list : used) {
      is_used = is_used || std::find(list.begin(), list.end(), &table) != list.end();
    }
    if (!is_used) {
      AppendToList(ignored, TableNameAndType(table));
    }
  }
  if (!ignored.empty()) {
    metadata.Warn("table-ignored",
                  "tables without IMU, magnetometer or GPS data, not used: " + ignored);
  }
}

// Sentence-only tables (NMEA text logs, headerless CSVs): rows whose sentence is neither $VNYMR nor
// GGA belong to no stream; they are counted.
void CountForeignSentenceRows(const LogContents& contents, DriveMetadata& metadata) {
  for (const MessageTable& table : contents.tables) {
    const FieldColumns fields = FindFieldColumns(table);
    if (fields.HasVector(NavField::kAccelX) || fields.HasVector(NavField::kGyroX) ||
        fields.Has(NavField::kLatitude)) {
      continue;
    }
    const Column* imu = FindSentenceColumn(table, "VNYMR");
    const Column* gps = FindSentenceColumn(table, "GGA");
    const Column* column = imu ? imu : gps;
    if (!column || (imu && gps && imu != gps)) continue;
    std::size_t foreign = 0;
    for (const std::string& text : column->texts) {
      foreign += text.find("VNYMR") == std::string::npos && text.find("GGA,") == std::string::npos;
    }
    if (foreign > 0) metadata.skipped.Add("row without a $VNYMR or GGA sentence", foreign);
  }
}

}  // namespace

Drive AssembleDrive(const LogContents& contents, const LoadOptions& options) {
  Drive drive;
  DriveMetadata& metadata = drive.metadata;
  metadata.source_files = contents.files;
  metadata.format = contents.format;
  metadata.mounting = options.mounting;
  metadata.warnings = contents.warnings;
  metadata.skipped.Merge(contents.skipped);

  std::vector<const MessageTable*> imu_candidates, mag_candidates, gps_candidates;
  for (const MessageTable& table : contents.tables) {
    const FieldColumns fields = FindFieldColumns(table);
    if (IsImuTable(table, fields)) imu_candidates.push_back(&table);
    if (IsMagOnlyTable(table, fields)) mag_candidates.push_back(&table);
    if (IsGpsTable(table, fields)) gps_candidates.push_back(&table);
  }
  // Empty topics of a stream's type are warned about here, not again as tables without data.
  ReportIgnoredTables(contents, {imu_candidates, mag_candidates, gps_candidates}, metadata);
  imu_candidates = WithoutEmptyTables(imu_candidates, "imu", metadata);
  mag_candidates = WithoutEmptyTables(mag_candidates, "mag", metadata);
  gps_candidates = WithoutEmptyTables(gps_candidates, "gps", metadata);
  const std::vector<const MessageTable*> imu_tables =
      imu_candidates.empty() && options.imu_topic.empty()
          ? imu_candidates
          : SelectTables(contents, imu_candidates, options.imu_topic, "imu", metadata);
  const std::vector<const MessageTable*> gps_tables =
      gps_candidates.empty() && options.gps_topic.empty()
          ? gps_candidates
          : SelectTables(contents, gps_candidates, options.gps_topic, "gps", metadata);
  if (imu_tables.empty() && gps_tables.empty()) {
    throw Error((contents.files.empty() ? std::string("log") : contents.files.front()) +
                ": no IMU or GPS stream found (expected accelerometer/gyro columns, $VNYMR "
                "sentences, latitude/longitude columns or GGA sentences); it holds: " +
                ListTopics(contents) + ReaderRemarks(contents));
  }
  CountForeignSentenceRows(contents, metadata);
  if (!imu_tables.empty()) AssembleImu(imu_tables, mag_candidates, options, drive);
  if (imu_tables.empty()) metadata.Warn("no-imu", "the log has no IMU stream");
  if (!gps_tables.empty()) AssembleGps(gps_tables, options, drive);
  if (gps_tables.empty()) metadata.Warn("no-gps", "the log has no GPS stream");
  CheckGyroAgainstTurning(drive, options, metadata);
  CheckMountingAgainstGps(drive, metadata);
  ReportSegments(drive, options, metadata);
  SelectSegment(options, drive);
  CheckOverlap(drive, metadata);
  if (metadata.skipped.Total() > 0) {
    std::string list;
    for (const auto& [kind, n] : metadata.skipped.counts()) {
      AppendToList(list, Count(n) + " " + kind);
    }
    metadata.Warn("records-skipped", "skipped records: " + list);
  }
  return drive;
}

}  // namespace nav
