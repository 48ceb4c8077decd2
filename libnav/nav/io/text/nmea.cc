#include "nav/io/text/nmea.h"

#include <array>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <cstdlib>

#include "nav/io/text/text_fields.h"

namespace nav {
namespace {

constexpr std::size_t kMaxFields = 24;
constexpr int kVnymrFields = 12;  // after the tag: yaw pitch roll, mag xyz, accel xyz, gyro xyz
constexpr int kGgaFields = 14;    // after the tag: time .. dgps station

bool IsTagChar(char c) {
  return (c >= 'A' && c <= 'Z') || (c >= 'a' && c <= 'z') || (c >= '0' && c <= '9');
}

bool IsHex(char c) {
  return (c >= '0' && c <= '9') || (c >= 'A' && c <= 'F') || (c >= 'a' && c <= 'f');
}

int HexValue(char c) {
  if (c >= '0' && c <= '9') return c - '0';
  if (c >= 'A' && c <= 'F') return c - 'A' + 10;
  return c - 'a' + 10;
}

// Characters that end a sentence body when there is no checksum: line endings, the quotes and
// backslash escapes of a Python bytes repr, whitespace padding.
constexpr bool EndsBody(char c) {
  return c == '*' || c == '\r' || c == '\n' || c == '\\' || c == '\'' || c == '"' || c == ' ' ||
         c == '\t' || c == '$' || c == '\0';
}

// EndsBody as a table, for the scan over every byte of a sentence body.
constexpr std::array<bool, 256> MakeBodyEnds() {
  std::array<bool, 256> ends{};
  for (int c = 0; c < 256; ++c) ends[static_cast<std::size_t>(c)] = EndsBody(static_cast<char>(c));
  return ends;
}
constexpr std::array<bool, 256> kBodyEnds = MakeBodyEnds();

// True when `rest` holds only what may follow a sentence: whitespace, CR/LF, quotes, and the
// literal escapes "\r" "\n" of a bytes repr, up to the end or to the '$' of another sentence
// (loggers that lost a line ending glue sentences together).
bool IsTrailer(std::string_view rest) {
  for (std::size_t i = 0; i < rest.size(); ++i) {
    const char c = rest[i];
    if (c == '$') return true;
    if (c == ' ' || c == '\t' || c == '\r' || c == '\n' || c == '\'' || c == '"') continue;
    if (c == '\\' && i + 1 < rest.size() && (rest[i + 1] == 'r' || rest[i + 1] == 'n')) {
      ++i;
      continue;
    }
    return false;
  }
  return true;
}

// Splits the body at commas; returns the number of fields (tag included), or kMaxFields + 1
// when there are more than kMaxFields.
std::size_t SplitFields(std::string_view body, std::array<std::string_view, kMaxFields>* fields) {
  // One pass over the bytes (fields are a few characters: a memchr call per field costs more).
  const char* const data = body.data();
  const std::size_t size = body.size();
  std::size_t count = 0;
  std::size_t start = 0;
  for (std::size_t i = 0; i < size; ++i) {
    if (data[i] != ',') continue;
    if (count == kMaxFields) return kMaxFields + 1;
    (*fields)[count++] = std::string_view(data + start, i - start);
    start = i + 1;
  }
  if (count == kMaxFields) return kMaxFields + 1;
  (*fields)[count++] = std::string_view(data + start, size - start);
  return count;
}

// Parses a whole field as a double ("+016.479", "-1e-05"). Empty fields are non-numeric here.
NmeaStatus ParseNumber(std::string_view field, double* value) {
  switch (ParseDoubleField(field, value)) {
    case NumberStatus::kOk:
      return NmeaStatus::kOk;
    case NumberStatus::kNonFinite:
      return NmeaStatus::kNonFiniteField;
    case NumberStatus::kEmpty:
    case NumberStatus::kNonNumeric:
      break;
  }
  return NmeaStatus::kNonNumericField;
}

// As ParseNumber, but an empty field is NaN (GGA leaves fields empty before a fix).
NmeaStatus ParseOptionalNumber(std::string_view field, double* value) {
  if (field.empty()) {
    *value = kNaN;
    return NmeaStatus::kOk;
  }
  return ParseNumber(field, value);
}

NmeaStatus ParseOptionalInt(std::string_view field, int* value) {
  if (field.empty()) {
    *value = -1;
    return NmeaStatus::kOk;
  }
  const char* end = field.data() + field.size();
  const auto [ptr, ec] = std::from_chars(field.data(), end, *value);
  if (ec != std::errc() || ptr != end) return NmeaStatus::kNonNumericField;
  if (*value < 0) return NmeaStatus::kInvalidField;
  return NmeaStatus::kOk;
}

// 3600 hh + 60 mm + ss, or NaN outside 00:00:00 .. 23:59:60.999 (a leap second).
double SecondsOfDay(int hours, int minutes, double seconds) {
  if (hours < 0 || hours > 23 || minutes < 0 || minutes > 59 || !(seconds >= 0.0) ||
      seconds >= 61.0) {
    return kNaN;
  }
  return hours * 3600.0 + minutes * 60.0 + seconds;
}

// hhmmss(.sss) -> seconds since UTC midnight: 3600 hh + 60 mm + ss.
NmeaStatus ParseTimeOfDay(std::string_view field, double* seconds) {
  if (field.empty()) {
    *seconds = kNaN;
    return NmeaStatus::kOk;
  }
  if (field.size() < 6) return NmeaStatus::kInvalidField;
  for (int i = 0; i < 4; ++i) {
    if (field[i] < '0' || field[i] > '9') return NmeaStatus::kNonNumericField;
  }
  const int hours = (field[0] - '0') * 10 + (field[1] - '0');
  const int minutes = (field[2] - '0') * 10 + (field[3] - '0');
  double secs = 0.0;
  if (field[4] == '+' || field[4] == '-') return NmeaStatus::kNonNumericField;
  const NmeaStatus status = ParseNumber(field.substr(4), &secs);
  if (status != NmeaStatus::kOk) return status;
  *seconds = SecondsOfDay(hours, minutes, secs);
  return std::isnan(*seconds) ? NmeaStatus::kInvalidField : NmeaStatus::kOk;
}

// (d)ddmm.mmmm + hemisphere -> signed degrees: sign * (dd + mm.mmmm / 60).
NmeaStatus ParseAngle(std::string_view value_field, std::string_view hemisphere, char positive,
                      char negative, double max_degrees, double* degrees) {
  if (value_field.empty() && hemisphere.empty()) {
    *degrees = kNaN;
    return NmeaStatus::kOk;
  }
  if (hemisphere.size() != 1 || (hemisphere[0] != positive && hemisphere[0] != negative)) {
    return NmeaStatus::kInvalidField;
  }
  if (!value_field.empty() && (value_field[0] == '+' || value_field[0] == '-')) {
    return NmeaStatus::kInvalidField;
  }
  double value = 0.0;
  const NmeaStatus status = ParseNumber(value_field, &value);
  if (status != NmeaStatus::kOk) return status;
  const double whole_degrees = std::floor(value / 100.0);
  const double minutes = value - 100.0 * whole_degrees;
  if (minutes >= 60.0) return NmeaStatus::kInvalidField;
  const double magnitude = whole_degrees + minutes / 60.0;
  if (magnitude > max_degrees) return NmeaStatus::kInvalidField;
  *degrees = hemisphere[0] == positive ? magnitude : -magnitude;
  return NmeaStatus::kOk;
}

// The unit field after an altitude: "M" (metres), or empty when the altitude is empty.
NmeaStatus CheckMetres(std::string_view unit) {
  return unit.empty() || unit == "M" ? NmeaStatus::kOk : NmeaStatus::kInvalidField;
}

// Common start of ParseVnymr / ParseGga: finds the sentence, checks its tag, then its checksum
// and field count. Returns kOk with the fields split, or the first problem.
template <typename Result, typename TagMatches>
bool FindFields(std::string_view text, int expected_fields, TagMatches tag_matches, Result* result,
                std::array<std::string_view, kMaxFields>* fields) {
  SentenceSpan span;
  const NmeaStatus found = FindSentence(text, &span);
  result->has_checksum = span.has_checksum;
  if (found == NmeaStatus::kNoSentence) {
    result->status = found;
    return false;
  }
  if (!tag_matches(span.tag)) {
    result->status = NmeaStatus::kNotThisSentence;
    return false;
  }
  if (found != NmeaStatus::kOk) {
    result->status = found;
    return false;
  }
  const std::size_t count = SplitFields(span.body, fields);
  if (count != static_cast<std::size_t>(expected_fields) + 1) {
    result->status = NmeaStatus::kWrongFieldCount;
    return false;
  }
  return true;
}

void AppendChecksum(std::string* sentence) {
  const std::uint8_t checksum = NmeaChecksum(std::string_view(*sentence).substr(1));
  char buffer[4];
  std::snprintf(buffer, sizeof(buffer), "*%02X", checksum);
  sentence->append(buffer);
}

// Appends ",<value>" in printf `format`, or "," alone when the value is NaN (an empty field).
void AppendField(std::string* out, const char* format, double value) {
  out->push_back(',');
  if (!std::isfinite(value)) return;
  char buffer[48];
  std::snprintf(buffer, sizeof(buffer), format, value);
  out->append(buffer);
}

// Appends ",ddmm.mmmmm,H": the angle rounded to 1e-5 minutes, split into degrees and minutes
// with integers so that 59.999996' never prints as 60.00000'.
void AppendAngle(std::string* out, double degrees, int degree_digits, char positive,
                 char negative) {
  if (!std::isfinite(degrees)) {
    out->append(",,");
    return;
  }
  constexpr long long kUnitsPerMinute = 100000;
  constexpr long long kUnitsPerDegree = 60 * kUnitsPerMinute;
  const long long units = std::llround(std::fabs(degrees) * 60.0 * kUnitsPerMinute);
  const long long whole = units / kUnitsPerDegree;
  const long long rest = units % kUnitsPerDegree;
  char buffer[48];
  std::snprintf(buffer, sizeof(buffer), ",%0*lld%02lld.%05lld,%c", degree_digits, whole,
                rest / kUnitsPerMinute, rest % kUnitsPerMinute, degrees < 0 ? negative : positive);
  out->append(buffer);
}

}  // namespace

double SecondsOfDayFromHhmmss(double hhmmss) {
  if (!(hhmmss >= 0.0 && hhmmss < 240000.0)) return kNaN;
  const int hours = static_cast<int>(std::floor(hhmmss / 10000.0));
  const int minutes = static_cast<int>(std::floor(std::fmod(hhmmss, 10000.0) / 100.0));
  return SecondsOfDay(hours, minutes, std::fmod(hhmmss, 100.0));
}

const char* NmeaStatusName(NmeaStatus status) {
  switch (status) {
    case NmeaStatus::kOk:
      return "ok";
    case NmeaStatus::kNoSentence:
      return "no sentence";
    case NmeaStatus::kNotThisSentence:
      return "other sentence type";
    case NmeaStatus::kBadChecksum:
      return "bad checksum";
    case NmeaStatus::kWrongFieldCount:
      return "wrong field count";
    case NmeaStatus::kNonNumericField:
      return "non-numeric field";
    case NmeaStatus::kNonFiniteField:
      return "non-finite field";
    case NmeaStatus::kInvalidField:
      return "invalid field";
  }
  return "unknown";
}

std::uint8_t NmeaChecksum(std::string_view body) {
  // XOR of every byte between '$' and '*'.
  std::uint8_t checksum = 0;
  for (const char c : body) checksum ^= static_cast<std::uint8_t>(c);
  return checksum;
}

std::uint16_t VectorNavCrc16(std::string_view body) {
  // CRC-16-CCITT (polynomial 0x1021, initial value 0) in the byte-wise form of the VN-100
  // manual.
  std::uint16_t crc = 0;
  for (const char c : body) {
    crc = static_cast<std::uint16_t>((crc >> 8) | (crc << 8));
    crc ^= static_cast<std::uint8_t>(c);
    crc ^= static_cast<std::uint16_t>((crc & 0xff) >> 4);
    crc ^= static_cast<std::uint16_t>(crc << 12);
    crc ^= static_cast<std::uint16_t>((crc & 0x00ff) << 5);
  }
  return crc;
}

NmeaStatus FindSentence(std::string_view text, SentenceSpan* span) {
  *span = SentenceSpan();
  std::size_t start = text.find('$');
  while (start != std::string_view::npos &&
         (start + 1 >= text.size() || !IsTagChar(text[start + 1]))) {
    start = text.find('$', start + 1);
  }
  if (start == std::string_view::npos) return NmeaStatus::kNoSentence;
  // One pass finds the body's end and its XOR checksum.
  std::size_t end = start + 1;
  std::uint8_t checksum = 0;
  while (end < text.size()) {
    const auto c = static_cast<unsigned char>(text[end]);
    if (kBodyEnds[c]) break;
    checksum ^= c;
    ++end;
  }
  span->body = text.substr(start + 1, end - start - 1);
  span->tag = span->body.substr(0, span->body.find(','));
  for (const char c : span->tag) {
    if (!IsTagChar(c)) return NmeaStatus::kNoSentence;
  }
  if (end == text.size() || text[end] != '*') {
    span->sentence = text.substr(start, end - start);
    return IsTrailer(text.substr(end)) ? NmeaStatus::kOk : NmeaStatus::kInvalidField;
  }
  span->has_checksum = true;
  std::size_t digits = 0;
  while (end + 1 + digits < text.size() && digits < 5 && IsHex(text[end + 1 + digits])) ++digits;
  span->sentence = text.substr(start, end + 1 + digits - start);
  if (!IsTrailer(text.substr(end + 1 + digits))) return NmeaStatus::kBadChecksum;
  unsigned value = 0;
  for (std::size_t i = 0; i < digits; ++i) value = value * 16 + HexValue(text[end + 1 + i]);
  if (digits == 2) {
    return value == checksum ? NmeaStatus::kOk : NmeaStatus::kBadChecksum;
  }
  if (digits == 4) {
    return value == VectorNavCrc16(span->body) ? NmeaStatus::kOk : NmeaStatus::kBadChecksum;
  }
  return NmeaStatus::kBadChecksum;
}

VnymrResult ParseVnymr(std::string_view text) {
  VnymrResult result;
  std::array<std::string_view, kMaxFields> fields;
  const auto is_vnymr = [](std::string_view tag) { return tag == "VNYMR"; };
  if (!FindFields(text, kVnymrFields, is_vnymr, &result, &fields)) return result;
  double values[kVnymrFields];
  for (int i = 0; i < kVnymrFields; ++i) {
    const NmeaStatus status = ParseNumber(fields[i + 1], &values[i]);
    if (status != NmeaStatus::kOk) {
      result.status = status;
      result.bad_field = i + 1;
      return result;
    }
  }
  VnymrSentence& s = result.value;
  s.yaw_deg = values[0];
  s.pitch_deg = values[1];
  s.roll_deg = values[2];
  for (int axis = 0; axis < 3; ++axis) {
    s.mag_gauss[axis] = values[3 + axis];
    s.accel_mps2[axis] = values[6 + axis];
    s.gyro_radps[axis] = values[9 + axis];
  }
  result.status = NmeaStatus::kOk;
  return result;
}

GgaResult ParseGga(std::string_view text) {
  GgaResult result;
  std::array<std::string_view, kMaxFields> fields;
  const auto is_gga = [](std::string_view tag) {
    return tag.size() == 5 && tag.substr(2) == "GGA";
  };
  if (!FindFields(text, kGgaFields, is_gga, &result, &fields)) return result;
  GgaSentence& s = result.value;
  // Each step parses one field; the first failure names that field.
  const auto check = [&result](NmeaStatus status, int field) {
    if (status == NmeaStatus::kOk) return true;
    result.status = status;
    result.bad_field = field;
    return false;
  };
  s.talker = std::string(fields[0].substr(0, 2));
  if (!check(ParseTimeOfDay(fields[1], &s.utc_time_of_day_s), 1)) return result;
  if (!check(ParseAngle(fields[2], fields[3], 'N', 'S', 90.0, &s.latitude_deg), 2)) return result;
  if (!check(ParseAngle(fields[4], fields[5], 'E', 'W', 180.0, &s.longitude_deg), 4)) {
    return result;
  }
  if (!check(ParseOptionalInt(fields[6], &s.fix_quality), 6)) return result;
  if (!check(ParseOptionalInt(fields[7], &s.satellites), 7)) return result;
  if (!check(ParseOptionalNumber(fields[8], &s.hdop), 8)) return result;
  if (!check(ParseOptionalNumber(fields[9], &s.altitude_m), 9)) return result;
  if (!check(CheckMetres(fields[10]), 10)) return result;
  if (!check(ParseOptionalNumber(fields[11], &s.geoid_separation_m), 11)) return result;
  if (!check(CheckMetres(fields[12]), 12)) return result;
  if (!check(ParseOptionalNumber(fields[13], &s.dgps_age_s), 13)) return result;
  s.dgps_station = std::string(fields[14]);
  result.status = NmeaStatus::kOk;
  return result;
}

std::string FormatVnymr(const VnymrSentence& sentence) {
  std::string out = "$VNYMR";
  out.reserve(128);
  AppendField(&out, "%+08.3f", sentence.yaw_deg);
  AppendField(&out, "%+08.3f", sentence.pitch_deg);
  AppendField(&out, "%+08.3f", sentence.roll_deg);
  for (const double v : sentence.mag_gauss) AppendField(&out, "%+08.4f", v);
  for (const double v : sentence.accel_mps2) AppendField(&out, "%+07.3f", v);
  for (const double v : sentence.gyro_radps) AppendField(&out, "%+010.6f", v);
  AppendChecksum(&out);
  return out;
}

std::string FormatGga(const GgaSentence& sentence) {
  std::string out = "$" + sentence.talker + "GGA";
  out.reserve(96);
  out.push_back(',');
  if (std::isfinite(sentence.utc_time_of_day_s)) {
    // Centiseconds since midnight, split with integers (hhmmss.ss).
    const long long cs = std::llround(sentence.utc_time_of_day_s * 100.0) % (24LL * 360000);
    char buffer[32];
    std::snprintf(buffer, sizeof(buffer), "%02lld%02lld%02lld.%02lld", cs / 360000, cs / 6000 % 60,
                  cs / 100 % 60, cs % 100);
    out.append(buffer);
  }
  AppendAngle(&out, sentence.latitude_deg, 2, 'N', 'S');
  AppendAngle(&out, sentence.longitude_deg, 3, 'E', 'W');
  out.push_back(',');
  if (sentence.fix_quality >= 0) out.append(std::to_string(sentence.fix_quality));
  out.push_back(',');
  if (sentence.satellites >= 0) {
    char buffer[16];
    std::snprintf(buffer, sizeof(buffer), "%02d", sentence.satellites);
    out.append(buffer);
  }
  AppendField(&out, "%.2f", sentence.hdop);
  AppendField(&out, "%.1f", sentence.altitude_m);
  out.append(std::isfinite(sentence.altitude_m) ? ",M" : ",");
  AppendField(&out, "%.1f", sentence.geoid_separation_m);
  out.append(std::isfinite(sentence.geoid_separation_m) ? ",M" : ",");
  AppendField(&out, "%.1f", sentence.dgps_age_s);
  out.push_back(',');
  out.append(sentence.dgps_station);
  AppendChecksum(&out);
  return out;
}

std::string FormatGpgga(GgaSentence sentence) {
  sentence.talker = "GP";
  return FormatGga(sentence);
}

}  // namespace nav
