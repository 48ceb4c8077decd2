// Parsing of numbers and timestamps in text formats (CSV, NMEA text logs), in place over
// string_views and without allocation. Shared by every text reader so that "1.5", "+1.5",
// "1678937272.7380543" and "2023-03-16T03:27:52.738Z" mean the same everywhere.
#pragma once

#include <cstdint>
#include <optional>
#include <string_view>

#include "nav/core/time.h"

namespace nav {

enum class NumberStatus { kOk, kEmpty, kNonNumeric, kNonFinite };

// Parses the whole field as a double, accepting a leading '+' and surrounding spaces: plain
// decimals of up to 15 significant digits exactly by Clinger's fast path, everything else with
// std::from_chars (both give the correctly rounded double). "nan", "inf" and values that overflow a
// double are kNonFinite.
NumberStatus ParseDoubleField(std::string_view field, double* value);

// Parses a whole field as a signed 64-bit integer (e.g. a ROS stamp in nanoseconds).
bool ParseInt64Field(std::string_view field, std::int64_t* value);

// Decimal seconds since the Unix epoch ("1678937272.7380543", "-3.5", "12") to nanoseconds,
// exactly: the fraction's digits are read as integers (rounded half up at the 10th digit), so a
// CSV `Time` column does not lose the 0.2 us a double would. Exponent forms ("1.6e9") fall back
// to a double. Returns nullopt when the field is not a finite number.
std::optional<TimeNs> ParseSecondsToNanos(std::string_view field);

// ISO-8601 date-time "YYYY-MM-DDTHH:MM:SS[.fff...][Z|+hh:mm|-hh:mm|+hhmm]" (a space may replace
// the 'T'; no zone means UTC) to nanoseconds since the Unix epoch. nullopt when malformed.
std::optional<TimeNs> ParseIso8601ToNanos(std::string_view field);

}  // namespace nav
