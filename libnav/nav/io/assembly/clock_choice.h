// Choosing the time source of a stream. A message may carry several clocks: the container's record
// time (bag record time, CSV "Time"), its header stamp(s) (outer header, imu.header,
// mag_field.header), a plain time column, a GPS UTC field or the GGA sentence's time of day.
// Real logs break each of them somewhere (docs/loading.md, "Clocks"), so every candidate is first
// tested for plausibility (each rule below is one named function), then the plausible ones are
// ranked by monotonicity and interval regularity, then by a fixed preference (header stamps, a
// time column, record time, UTC field, sentence time).
#pragma once

#include <cstddef>
#include <limits>
#include <string>
#include <vector>

#include "nav/core/drive.h"
#include "nav/core/time.h"

namespace nav {

// A row without a usable time in a candidate (e.g. an empty cell).
constexpr TimeNs kNoTime = std::numeric_limits<TimeNs>::min();

enum class ClockKind { kHeader, kTimeColumn, kRecord, kUtcField, kSentence };

struct ClockCandidate {
  std::string name;  // "header.stamp", "imu.header.stamp", "record time", "GGA time of day", ...
  ClockKind kind = ClockKind::kRecord;
  std::vector<TimeNs> times;  // one per row, kNoTime where missing
  std::string problem;        // set by the plausibility rules: why it cannot be used
  std::string problem_code;   // the rule's warning code, e.g. "clock-nsecs-holds-seconds"
};

struct ClockStats {
  std::size_t valid = 0;       // rows with a time
  std::size_t backwards = 0;   // intervals < 0
  std::size_t duplicates = 0;  // intervals == 0
  double median_dt_s = 0.0;
  double regular_fraction = 0.0;  // intervals within 25% of the median interval
  TimeNs first_ns = 0;
  TimeNs last_ns = 0;
};
ClockStats ComputeClockStats(const std::vector<TimeNs>& times);

// --- Plausibility rules (each returns "" when the rule does not apply, else the problem) ---

// ampomah-i imu.header / mag_field.header: the nsecs field holds the seconds value
// (1678937272), so secs + nsecs is ~1.7 s off and jumps; any nsecs >= 1e9 is impossible.
std::string NsecsHoldsSeconds(const std::vector<double>& nsecs);
// A stamp of all zeros (drivers that never fill header.stamp).
std::string ZeroStamps(const std::vector<TimeNs>& times);
// patel-avish and ampomah-i GPS Header.stamp: seconds since UTC midnight (12473, 67297), not
// Unix time: every value is below one day.
std::string SecondsSinceMidnight(const std::vector<TimeNs>& times);
// Anything else outside Unix time of the years 2000..2100.
std::string OutsideUnixEra(const std::vector<TimeNs>& times);
// ampomah-i GPS "UTC" field: a Unix time exactly one day (86400 s) before the record time. A
// clock more than an hour away from the reference (the record time) is rejected.
std::string DisagreesWithReference(const std::vector<TimeNs>& times,
                                   const std::vector<TimeNs>& reference);

// Runs the rules above on every candidate (the record time, when plausible, is the reference).
void ApplyPlausibilityRules(std::vector<ClockCandidate>& candidates);

struct ClockChoice {
  std::size_t index = 0;  // into the candidates
  std::string name;
  std::string reason;  // why this one, and why not the others
  // One warning per candidate that was not usable (code "clock-...": the rule that rejected it);
  // candidates that were fine but less preferred are only named in `reason`.
  std::vector<Warning> rejected;
};

// Chooses among `candidates` (after ApplyPlausibilityRules). `forced` is "auto", "header" or
// "record" (--imu-clock / --gps-clock). Throws nav::Error naming `what` when no clock is usable
// or the forced one does not exist.
ClockChoice ChooseClock(const std::vector<ClockCandidate>& candidates, const std::string& forced,
                        const std::string& what);

// Seconds since UTC midnight placed on the day of `reference_ns` (the nearest such instant): the
// GGA time of day and hhmmss UTC fields need a date from another clock.
TimeNs TimeOfDayNear(double seconds_of_day, TimeNs reference_ns);

}  // namespace nav
