// Raw sensor sentences: the VectorNav VN-100's $VNYMR and the GPS receiver's $GPGGA / $GNGGA.
//
// Parsing takes the sentence as it is found in real logs and returns the fields raw, in the
// sensor's units and frame (the assembler converts to SI and the vehicle frame):
//   "$VNYMR,+016.479,...,-00.000014*62"          plain, with or without "\r\n"
//   "b'$VNYMR,...*6B\\r\\n'"                      a Python bytes repr (literal backslash escapes)
//   "  1678937272.738 $GPGGA,...*5E  "            embedded after a timestamp, padded with spaces
//   "$VNYMR,...,-00.000014"                       no checksum: accepted, has_checksum = false
// The checksum "*HH" is the XOR of every byte between '$' and '*' (two hex digits, either case).
// VectorNav's 16-bit CRC form "*HHHH" (CRC-16-CCITT as in the VN-100 manual) is verified too.
// docs/formats/csv-nmea.md lists every field with its unit.
#pragma once

#include <cstdint>
#include <string>
#include <string_view>

#include "nav/core/drive.h"

namespace nav {

// What went wrong while parsing a sentence. Stable names (NmeaStatusName) serve as SkipCounts
// kinds so callers count skips by kind.
enum class NmeaStatus {
  kOk,
  kNoSentence,       // no '$' followed by a sentence tag in the text
  kNotThisSentence,  // a sentence, but of another type (e.g. $GPRMC given to ParseGga)
  kBadChecksum,      // "*HH" present but wrong, or malformed (not hex, wrong length, garbage)
  kWrongFieldCount,  // too few or too many fields (e.g. a truncated sentence)
  kNonNumericField,  // a numeric field that does not parse as a number
  kNonFiniteField,   // "nan" / "inf" in a numeric field
  kInvalidField,     // a field that parses but is out of range (hemisphere 'Q', minutes >= 60)
};

// "ok", "no sentence", "other sentence type", "bad checksum", "wrong field count",
// "non-numeric field", "non-finite field", "invalid field".
const char* NmeaStatusName(NmeaStatus status);

// Where the sentence is inside a wrapped text.
struct SentenceSpan {
  std::string_view sentence;  // from '$' up to and including the checksum ("$...*62"), unwrapped
  std::string_view body;      // between '$' and '*' (or the end when there is no checksum)
  std::string_view tag;       // first field without '$': "VNYMR", "GPGGA", "GNGGA"
  bool has_checksum = false;
};

// Finds the first sentence in `text`, stripping the wrappings above. Returns kNoSentence when
// there is none, kBadChecksum when the checksum is malformed or wrong (or followed by anything
// but whitespace, quotes, "\r\n" escapes or the '$' of a glued next sentence), kInvalidField when
// a sentence without checksum is followed by such junk, else kOk (the checksum, if any, is
// verified). `span` is filled whenever a sentence was found.
NmeaStatus FindSentence(std::string_view text, SentenceSpan* span);

// XOR of the bytes of `body` (the NMEA checksum) and VectorNav's CRC-16-CCITT of `body`.
std::uint8_t NmeaChecksum(std::string_view body);
std::uint16_t VectorNavCrc16(std::string_view body);

// $VNYMR: yaw, pitch, roll and the calibrated sensor vectors, VN-100 body frame (x forward,
// y right, z down). Yaw is a compass heading (0 = north, clockwise positive).
struct VnymrSentence {
  double yaw_deg = kNaN;
  double pitch_deg = kNaN;
  double roll_deg = kNaN;
  double mag_gauss[3] = {kNaN, kNaN, kNaN};
  double accel_mps2[3] = {kNaN, kNaN, kNaN};
  double gyro_radps[3] = {kNaN, kNaN, kNaN};
};

// $GPGGA / $GNGGA (any talker "xxGGA"). Empty fields (no fix yet) are NaN / -1.
struct GgaSentence {
  std::string talker = "GP";         // "GP", "GN", ...
  double utc_time_of_day_s = kNaN;   // hhmmss.ss as seconds since UTC midnight
  double latitude_deg = kNaN;        // ddmm.mmmm + N/S, north positive
  double longitude_deg = kNaN;       // dddmm.mmmm + E/W, east positive
  int fix_quality = -1;              // 0 invalid, 1 GPS, 2 DGPS, 4 RTK fixed, 5 RTK float...
  int satellites = -1;               // satellites used
  double hdop = kNaN;                // horizontal dilution of precision [-]
  double altitude_m = kNaN;          // antenna altitude above mean sea level [m]
  double geoid_separation_m = kNaN;  // geoid height above the WGS-84 ellipsoid [m]
  double dgps_age_s = kNaN;          // age of differential corrections [s]
  std::string dgps_station;          // differential reference station id ("0000"), or ""
};

struct VnymrResult {
  NmeaStatus status = NmeaStatus::kNoSentence;
  bool has_checksum = false;
  int bad_field = -1;  // 1-based field index (after the tag) of the first bad field, else -1
  VnymrSentence value;
  bool ok() const { return status == NmeaStatus::kOk; }
};

struct GgaResult {
  NmeaStatus status = NmeaStatus::kNoSentence;
  bool has_checksum = false;
  int bad_field = -1;
  GgaSentence value;
  bool ok() const { return status == NmeaStatus::kOk; }
};

VnymrResult ParseVnymr(std::string_view text);
GgaResult ParseGga(std::string_view text);

// hhmmss.ss as a number (the lab GPS drivers' UTC field: 184137.25, or the text "184137.25"
// read as a number) -> seconds since UTC midnight (3600 hh + 60 mm + ss), by the rule of GGA's
// time field: NaN unless 0 <= hh <= 23, mm <= 59 and ss < 61.
double SecondsOfDayFromHhmmss(double hhmmss);

// Valid sentences with a checksum and without a line ending ("$VNYMR,...*HH"), in the VN-100's
// own fixed-point layout (+016.479 / +00.2457 / +00.471 / +00.000720) and a BU-353S4 style GGA
// (hhmmss.ss, ddmm.mmmmm, hdop %.2f, altitudes %.1f). Values are rounded to those digits.
std::string FormatVnymr(const VnymrSentence& sentence);
std::string FormatGga(const GgaSentence& sentence);
// Same as FormatGga with talker "GP" (the name the simulator and writers use).
std::string FormatGpgga(GgaSentence sentence);

}  // namespace nav
