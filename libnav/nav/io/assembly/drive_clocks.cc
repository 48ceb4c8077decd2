// AssembleDrive, step 2: the clock candidates of a table (drive_parts.h).
#include "nav/io/assembly/drive_parts.h"

namespace nav::assembly {

// ---------------------------------------------------------------------------------------------
// Clock candidates of a table.

namespace {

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

}  // namespace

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

}  // namespace nav::assembly
