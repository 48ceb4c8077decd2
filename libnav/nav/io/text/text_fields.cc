#include "nav/io/text/text_fields.h"

#include <charconv>
#include <cmath>
#include <cstdint>

#include "nav/core/strings.h"

namespace nav {
namespace {

bool IsDigit(char c) { return c >= '0' && c <= '9'; }

// Reads exactly `count` digits at text[*pos] into *value.
bool ReadDigits(std::string_view text, std::size_t* pos, int count, int* value) {
  if (*pos + count > text.size()) return false;
  int v = 0;
  for (int i = 0; i < count; ++i) {
    const char c = text[*pos + i];
    if (!IsDigit(c)) return false;
    v = v * 10 + (c - '0');
  }
  *pos += count;
  *value = v;
  return true;
}

bool Expect(std::string_view text, std::size_t* pos, char c) {
  if (*pos >= text.size() || text[*pos] != c) return false;
  ++*pos;
  return true;
}

// Days since 1970-01-01 of a proleptic Gregorian date: shift the year to start in March so the
// leap day is last, then count 365-day years, the leap days (y/4 - y/100 + y/400) and the days
// of the months before (153 m + 2) / 5.
std::int64_t DaysFromCivil(int year, int month, int day) {
  const std::int64_t y = year - (month <= 2 ? 1 : 0);
  const std::int64_t era = (y >= 0 ? y : y - 399) / 400;
  const std::int64_t year_of_era = y - era * 400;
  const std::int64_t shifted_month = month > 2 ? month - 3 : month + 9;
  const std::int64_t day_of_year = (153 * shifted_month + 2) / 5 + day - 1;
  const std::int64_t day_of_era =
      year_of_era * 365 + year_of_era / 4 - year_of_era / 100 + day_of_year;
  return era * 146097 + day_of_era - 719468;
}

int DaysInMonth(int year, int month) {
  static constexpr int kDays[] = {31, 28, 31, 30, 31, 30, 31, 31, 30, 31, 30, 31};
  const bool leap = (year % 4 == 0 && year % 100 != 0) || year % 400 == 0;
  return month == 2 && leap ? 29 : kDays[month - 1];
}

// Clinger's fast path: a plain decimal "-ddd.ddd" whose digits form an integer mantissa
// m <= 2^53 with k <= 22 fraction digits is m / 10^k, both exact doubles, so one correctly
// rounded division yields the correctly rounded value. False when not applicable.
bool ParseSimpleDecimal(std::string_view text, double* value) {
  static constexpr double kPow10[] = {1e0,  1e1,  1e2,  1e3,  1e4,  1e5,  1e6,  1e7,
                                      1e8,  1e9,  1e10, 1e11, 1e12, 1e13, 1e14, 1e15,
                                      1e16, 1e17, 1e18, 1e19, 1e20, 1e21, 1e22};
  constexpr std::uint64_t kMaxExactMantissa = 1ULL << 53;
  const char* p = text.data();
  const char* const end = p + text.size();
  const bool negative = p < end && *p == '-';
  if (negative) ++p;
  const char* const digits_begin = p;
  std::uint64_t mantissa = 0;
  while (p < end && IsDigit(*p)) mantissa = mantissa * 10 + static_cast<unsigned>(*p++ - '0');
  std::ptrdiff_t digits = p - digits_begin;
  std::ptrdiff_t fraction_digits = 0;
  if (p < end && *p == '.') {
    const char* const fraction_begin = ++p;
    while (p < end && IsDigit(*p)) mantissa = mantissa * 10 + static_cast<unsigned>(*p++ - '0');
    fraction_digits = p - fraction_begin;
    digits += fraction_digits;
  }
  // At most 19 digits cannot overflow the uint64 accumulation.
  if (p != end || digits == 0 || digits > 19 || fraction_digits > 22 ||
      mantissa > kMaxExactMantissa) {
    return false;
  }
  double v = static_cast<double>(mantissa);
  if (fraction_digits > 0) v /= kPow10[fraction_digits];
  *value = negative ? -v : v;
  return true;
}

}  // namespace

NumberStatus ParseDoubleField(std::string_view field, double* value) {
  if (!field.empty() && (field.front() == ' ' || field.back() == ' ')) field = Trim(field);
  if (field.empty()) return NumberStatus::kEmpty;
  if (field.front() == '+') field.remove_prefix(1);
  // Up to 16 characters the fast path usually applies; longer fields (17 significant digits, as
  // Python prints doubles) mostly have mantissas over 2^53, and from_chars (Eisel-Lemire) reads
  // them without a first pass that would be thrown away.
  constexpr std::size_t kFastPathMaxChars = 16;
  if (field.size() <= kFastPathMaxChars && ParseSimpleDecimal(field, value)) {
    return NumberStatus::kOk;
  }
  const char* end = field.data() + field.size();
  const auto [ptr, ec] = std::from_chars(field.data(), end, *value);
  if (ec == std::errc::result_out_of_range) {
    // from_chars reports overflow and underflow alike: a negative exponent (1e-400) is a number
    // too small for a double (0), anything else (1e400) does not fit.
    const std::size_t exponent = field.find_first_of("eE");
    const bool underflow = exponent != std::string_view::npos && exponent + 1 < field.size() &&
                           field[exponent + 1] == '-';
    if (ptr != end) return NumberStatus::kNonNumeric;
    if (!underflow) return NumberStatus::kNonFinite;
    *value = 0.0;
    return NumberStatus::kOk;
  }
  if (ec != std::errc() || ptr != end) return NumberStatus::kNonNumeric;
  if (!std::isfinite(*value)) return NumberStatus::kNonFinite;
  return NumberStatus::kOk;
}

bool ParseInt64Field(std::string_view field, std::int64_t* value) {
  field = Trim(field);
  if (!field.empty() && field.front() == '+') field.remove_prefix(1);
  if (field.empty()) return false;
  const char* end = field.data() + field.size();
  const auto [ptr, ec] = std::from_chars(field.data(), end, *value);
  return ec == std::errc() && ptr == end;
}

std::optional<TimeNs> ParseSecondsToNanos(std::string_view field) {
  field = Trim(field);
  std::size_t pos = 0;
  bool negative = false;
  if (pos < field.size() && (field[pos] == '+' || field[pos] == '-')) {
    negative = field[pos] == '-';
    ++pos;
  }
  // t_ns = whole * 1e9 + fraction digits scaled to 9 places (the 10th digit rounds half up).
  std::int64_t whole = 0;
  std::size_t whole_digits = 0;
  while (pos < field.size() && IsDigit(field[pos]) && whole_digits <= 10) {
    whole = whole * 10 + (field[pos] - '0');
    ++pos;
    ++whole_digits;
  }
  std::int64_t fraction = 0;
  std::size_t fraction_digits = 0;
  bool round_up = false;
  if (pos < field.size() && field[pos] == '.') {
    ++pos;
    while (pos < field.size() && IsDigit(field[pos])) {
      if (fraction_digits < 9) {
        fraction = fraction * 10 + (field[pos] - '0');
      } else if (fraction_digits == 9) {
        round_up = field[pos] >= '5';
      }
      ++fraction_digits;
      ++pos;
    }
  }
  const bool simple =
      pos == field.size() && (whole_digits > 0 || fraction_digits > 0) && whole < 9'000'000'000LL;
  if (!simple) {
    // Exponent forms and anything else: through a double (microsecond precision near 2023).
    double seconds = 0.0;
    if (ParseDoubleField(field, &seconds) != NumberStatus::kOk) return std::nullopt;
    if (std::fabs(seconds) > 9.0e9) return std::nullopt;
    return SecondsToNanos(seconds);
  }
  for (std::size_t i = fraction_digits; i < 9; ++i) fraction *= 10;
  const TimeNs nanos = whole * kNanosPerSecond + fraction + (round_up ? 1 : 0);
  return negative ? -nanos : nanos;
}

std::optional<TimeNs> ParseIso8601ToNanos(std::string_view field) {
  field = Trim(field);
  std::size_t pos = 0;
  int year = 0, month = 0, day = 0, hour = 0, minute = 0, second = 0;
  if (!ReadDigits(field, &pos, 4, &year) || !Expect(field, &pos, '-') ||
      !ReadDigits(field, &pos, 2, &month) || !Expect(field, &pos, '-') ||
      !ReadDigits(field, &pos, 2, &day)) {
    return std::nullopt;
  }
  if (pos >= field.size() || (field[pos] != 'T' && field[pos] != ' ' && field[pos] != 't')) {
    return std::nullopt;
  }
  ++pos;
  if (!ReadDigits(field, &pos, 2, &hour) || !Expect(field, &pos, ':') ||
      !ReadDigits(field, &pos, 2, &minute) || !Expect(field, &pos, ':') ||
      !ReadDigits(field, &pos, 2, &second)) {
    return std::nullopt;
  }
  if (month < 1 || month > 12 || day < 1 || day > DaysInMonth(year, month) || hour > 23 ||
      minute > 59 || second > 60) {
    return std::nullopt;
  }
  std::int64_t fraction_ns = 0;
  if (pos < field.size() && (field[pos] == '.' || field[pos] == ',')) {
    ++pos;
    std::int64_t scale = 100'000'000;
    const std::size_t start = pos;
    while (pos < field.size() && IsDigit(field[pos])) {
      fraction_ns += (field[pos] - '0') * scale;
      scale /= 10;
      ++pos;
    }
    if (pos == start) return std::nullopt;
  }
  std::int64_t offset_s = 0;  // local time = UTC + offset
  if (pos < field.size()) {
    const char zone = field[pos++];
    if (zone == 'Z' || zone == 'z') {
      // UTC
    } else if (zone == '+' || zone == '-') {
      int offset_hours = 0, offset_minutes = 0;
      if (!ReadDigits(field, &pos, 2, &offset_hours)) return std::nullopt;
      if (pos < field.size() && field[pos] == ':') ++pos;
      if (!ReadDigits(field, &pos, 2, &offset_minutes)) return std::nullopt;
      offset_s = (zone == '+' ? 1 : -1) * (offset_hours * 3600 + offset_minutes * 60);
    } else {
      return std::nullopt;
    }
  }
  if (pos != field.size()) return std::nullopt;
  const std::int64_t seconds =
      DaysFromCivil(year, month, day) * 86400 + hour * 3600 + minute * 60 + second - offset_s;
  return seconds * kNanosPerSecond + fraction_ns;
}

}  // namespace nav
