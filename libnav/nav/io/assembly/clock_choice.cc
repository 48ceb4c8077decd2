#include "nav/io/assembly/clock_choice.h"

#include <algorithm>
#include <cmath>
#include <cstdio>

#include "nav/core/error.h"

namespace nav {
namespace {

constexpr TimeNs kSecondsPerDay = 86400;
// 2000-01-01 and 2100-01-01 as Unix seconds.
constexpr TimeNs kEraStartS = 946684800;
constexpr TimeNs kEraEndS = 4102444800;

std::string Format(const char* format, double a, double b = 0.0) {
  char buffer[160];
  std::snprintf(buffer, sizeof(buffer), format, a, b);
  return buffer;
}

std::vector<TimeNs> ValidTimes(const std::vector<TimeNs>& times) {
  std::vector<TimeNs> valid;
  for (TimeNs t : times) {
    if (t != kNoTime) valid.push_back(t);
  }
  return valid;
}

TimeNs Median(std::vector<TimeNs> values) {
  if (values.empty()) return 0;
  std::nth_element(values.begin(), values.begin() + values.size() / 2, values.end());
  return values[values.size() / 2];
}

const char* KindPreferenceName(ClockKind kind) {
  switch (kind) {
    case ClockKind::kHeader:
      return "header stamps are the sensor driver's own time";
    case ClockKind::kTimeColumn:
      return "the log's time column";
    case ClockKind::kRecord:
      return "the container's record time";
    case ClockKind::kUtcField:
      return "the GPS UTC field";
    case ClockKind::kSentence:
      return "the sentence's own time";
  }
  return "";
}

std::string Describe(const ClockStats& stats) {
  return Format("median interval %.1f ms, %.0f%% of intervals within 25%% of it",
                stats.median_dt_s * 1e3, stats.regular_fraction * 100.0) +
         (stats.backwards + stats.duplicates
              ? Format(", %.0f backward and %.0f duplicate steps",
                       static_cast<double>(stats.backwards), static_cast<double>(stats.duplicates))
              : std::string(", monotonic"));
}

bool IsMonotone(const ClockStats& stats) {
  const std::size_t steps = stats.valid > 1 ? stats.valid - 1 : 1;
  return static_cast<double>(stats.backwards + stats.duplicates) <=
         0.01 * static_cast<double>(steps);
}

}  // namespace

ClockStats ComputeClockStats(const std::vector<TimeNs>& times) {
  ClockStats stats;
  const std::vector<TimeNs> valid = ValidTimes(times);
  stats.valid = valid.size();
  if (valid.empty()) return stats;
  stats.first_ns = valid.front();
  stats.last_ns = valid.back();
  std::vector<TimeNs> intervals;
  for (std::size_t i = 1; i < valid.size(); ++i) {
    const TimeNs dt = valid[i] - valid[i - 1];
    if (dt < 0) ++stats.backwards;
    if (dt == 0) ++stats.duplicates;
    intervals.push_back(dt);
  }
  if (intervals.empty()) return stats;
  const TimeNs median = Median(intervals);
  stats.median_dt_s = NanosToSeconds(median);
  std::size_t regular = 0;
  for (TimeNs dt : intervals) {
    if (median > 0 &&
        std::abs(static_cast<double>(dt - median)) <= 0.25 * static_cast<double>(median)) {
      ++regular;
    }
  }
  stats.regular_fraction = static_cast<double>(regular) / static_cast<double>(intervals.size());
  return stats;
}

std::string NsecsHoldsSeconds(const std::vector<double>& nsecs) {
  for (double value : nsecs) {
    if (std::isfinite(value) && value >= 1e9) {
      return Format("its nsecs field holds %.0f, a seconds value (nanoseconds must be < 1e9)",
                    value);
    }
  }
  return "";
}

std::string ZeroStamps(const std::vector<TimeNs>& times) {
  const std::vector<TimeNs> valid = ValidTimes(times);
  if (valid.empty()) return "no row has a value";
  for (TimeNs t : valid) {
    if (t != 0) return "";
  }
  return "every stamp is zero";
}

std::string SecondsSinceMidnight(const std::vector<TimeNs>& times) {
  const std::vector<TimeNs> valid = ValidTimes(times);
  if (valid.empty()) return "";
  for (TimeNs t : valid) {
    if (t < 0 || t > (kSecondsPerDay + 60) * kNanosPerSecond) return "";
  }
  return Format("values %.0f..%.0f s are seconds since UTC midnight, not Unix time",
                NanosToSeconds(*std::min_element(valid.begin(), valid.end())),
                NanosToSeconds(*std::max_element(valid.begin(), valid.end())));
}

std::string OutsideUnixEra(const std::vector<TimeNs>& times) {
  const std::vector<TimeNs> valid = ValidTimes(times);
  if (valid.empty()) return "";
  const TimeNs median_s = Median(valid) / kNanosPerSecond;
  if (median_s >= kEraStartS && median_s <= kEraEndS) return "";
  return Format("median %.0f s is not Unix time of the years 2000..2100",
                static_cast<double>(median_s));
}

std::string DisagreesWithReference(const std::vector<TimeNs>& times,
                                   const std::vector<TimeNs>& reference) {
  std::vector<TimeNs> offsets;
  for (std::size_t i = 0; i < times.size() && i < reference.size(); ++i) {
    if (times[i] != kNoTime && reference[i] != kNoTime) offsets.push_back(times[i] - reference[i]);
  }
  if (offsets.empty()) return "";
  const double offset_s = NanosToSeconds(Median(offsets));
  if (std::abs(offset_s) <= 3600.0) return "";
  return Format("it is %.0f s (%.2f days) off the record time", offset_s, offset_s / 86400.0);
}

void ApplyPlausibilityRules(std::vector<ClockCandidate>& candidates) {
  const std::vector<TimeNs>* reference = nullptr;
  for (ClockCandidate& candidate : candidates) {
    if (!candidate.problem.empty()) continue;
    using Rule = std::string (*)(const std::vector<TimeNs>&);
    const std::pair<Rule, const char*> rules[] = {
        {ZeroStamps, "clock-zero-stamps"},
        {SecondsSinceMidnight, "clock-seconds-since-midnight"},
        {OutsideUnixEra, "clock-not-unix-time"}};
    for (const auto& [rule, code] : rules) {
      candidate.problem = rule(candidate.times);
      if (!candidate.problem.empty()) {
        candidate.problem_code = code;
        break;
      }
    }
    if (candidate.problem.empty() && candidate.kind == ClockKind::kRecord) {
      reference = &candidate.times;
    }
  }
  if (!reference) return;
  for (ClockCandidate& candidate : candidates) {
    if (candidate.problem.empty() && &candidate.times != reference) {
      candidate.problem = DisagreesWithReference(candidate.times, *reference);
      if (!candidate.problem.empty()) candidate.problem_code = "clock-off-by-days";
    }
  }
}

ClockChoice ChooseClock(const std::vector<ClockCandidate>& candidates, const std::string& forced,
                        const std::string& what) {
  std::vector<ClockStats> stats;
  for (const ClockCandidate& candidate : candidates)
    stats.push_back(ComputeClockStats(candidate.times));

  ClockChoice choice;
  bool found = false;
  if (forced == "header" || forced == "record") {
    const bool want_header = forced == "header";
    for (std::size_t i = 0; i < candidates.size() && !found; ++i) {
      const ClockKind kind = candidates[i].kind;
      if (want_header ? kind == ClockKind::kHeader
                      : (kind == ClockKind::kRecord || kind == ClockKind::kTimeColumn)) {
        choice.index = i;
        found = true;
      }
    }
    if (!found) throw Error(what + ": the requested clock '" + forced + "' is not in the log");
    choice.name = candidates[choice.index].name;
    choice.reason = "forced by the --*-clock option";
    if (!candidates[choice.index].problem.empty()) {
      choice.reason += " although " + candidates[choice.index].problem;
    }
    return choice;
  }
  if (forced != "auto") {
    throw Error(what + ": unknown clock '" + forced + "': expected auto, header or record");
  }

  // Among plausible candidates: monotone ones first; then the best regularity (within 0.1 of the
  // best counts as equal), then the fixed preference by kind (candidates arrive in that order).
  double best_regularity = -1.0;
  bool any_monotone = false;
  for (std::size_t i = 0; i < candidates.size(); ++i) {
    if (!candidates[i].problem.empty() || stats[i].valid == 0) continue;
    any_monotone = any_monotone || IsMonotone(stats[i]);
  }
  for (std::size_t i = 0; i < candidates.size(); ++i) {
    if (!candidates[i].problem.empty() || stats[i].valid == 0) continue;
    if (any_monotone && !IsMonotone(stats[i])) continue;
    best_regularity = std::max(best_regularity, stats[i].regular_fraction);
  }
  for (int kind = 0; kind <= static_cast<int>(ClockKind::kSentence) && !found; ++kind) {
    for (std::size_t i = 0; i < candidates.size() && !found; ++i) {
      if (static_cast<int>(candidates[i].kind) != kind) continue;
      if (!candidates[i].problem.empty() || stats[i].valid == 0) continue;
      if (any_monotone && !IsMonotone(stats[i])) continue;
      if (stats[i].regular_fraction + 0.1 < best_regularity) continue;
      choice.index = i;
      found = true;
    }
  }
  if (!found) {
    // No Unix clock at all (a simulator counting from zero, a text log of times of day): the most
    // preferred monotone candidate whose only fault is not being Unix time is used, loudly.
    for (std::size_t i = 0; i < candidates.size() && !found; ++i) {
      const std::string& code = candidates[i].problem_code;
      if ((code == "clock-seconds-since-midnight" || code == "clock-not-unix-time") &&
          stats[i].valid > 0 && IsMonotone(stats[i])) {
        choice.index = i;
        choice.name = candidates[i].name;
        choice.reason = "no clock holds Unix time: using " + candidates[i].name + " although " +
                        candidates[i].problem + " (" + Describe(stats[i]) + ")";
        choice.rejected.push_back(
            {"clock-not-unix-time-used", what + ": " + choice.reason + "; times are not dates"});
        return choice;
      }
    }
    std::string why;
    for (const ClockCandidate& candidate : candidates) {
      why += "; " + candidate.name + ": " +
             (candidate.problem.empty() ? std::string("no values") : candidate.problem);
    }
    throw Error(what + ": no usable clock" +
                (why.empty() ? std::string(" (no time column)") : why));
  }
  const std::size_t c = choice.index;
  choice.name = candidates[c].name;
  choice.reason = std::string(KindPreferenceName(candidates[c].kind)) + ": plausible Unix time, " +
                  Describe(stats[c]);
  for (std::size_t i = 0; i < candidates.size(); ++i) {
    if (i == c) continue;
    choice.reason += "; not " + candidates[i].name + ": ";
    const std::string prefix = what + ": " + candidates[i].name + " not used: ";
    const std::string suffix = "; using " + choice.name;
    if (!candidates[i].problem.empty()) {
      choice.reason += candidates[i].problem;
      choice.rejected.push_back(
          {candidates[i].problem_code.empty() ? "clock-unusable" : candidates[i].problem_code,
           prefix + candidates[i].problem + suffix});
    } else if (stats[i].regular_fraction + 0.1 < best_regularity) {
      choice.reason += "irregular intervals (" + Describe(stats[i]) + ")";
      choice.rejected.push_back(
          {candidates[i].kind == ClockKind::kRecord ? "clock-record-bunched" : "clock-irregular",
           prefix + "irregular intervals (" + Describe(stats[i]) + ")" + suffix});
    } else if (any_monotone && !IsMonotone(stats[i])) {
      choice.reason += "not monotonic (" + Describe(stats[i]) + ")";
      choice.rejected.push_back(
          {"clock-not-monotonic", prefix + "not monotonic (" + Describe(stats[i]) + ")" + suffix});
    } else {
      choice.reason += "also plausible (" + Describe(stats[i]) + "), less preferred";
    }
  }
  return choice;
}

TimeNs TimeOfDayNear(double seconds_of_day, TimeNs reference_ns) {
  const TimeNs day_ns = kSecondsPerDay * kNanosPerSecond;
  const TimeNs midnight = reference_ns - ((reference_ns % day_ns) + day_ns) % day_ns;
  TimeNs t = midnight + SecondsToNanos(seconds_of_day);
  // The nearest instant with that time of day (a fix just before midnight, a record just after).
  if (t - reference_ns > day_ns / 2) t -= day_ns;
  if (reference_ns - t > day_ns / 2) t += day_ns;
  return t;
}

}  // namespace nav
