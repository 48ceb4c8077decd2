#include "nav/io/text/nmea.h"

#include <cctype>
#include <cmath>
#include <cstdio>
#include <string>

#include <gtest/gtest.h>

namespace nav {
namespace {

// Real sentences from ampomah-i (circles imu.csv row 1, gnss.csv row 1).
constexpr const char* kRealVnymr =
    "$VNYMR,+016.479,+002.878,+001.528,+00.2457,+00.0148,+00.5023,+00.471,-00.248,-09.751,"
    "+00.000720,+00.001521,-00.000014*62";
constexpr const char* kRealGpgga =
    "$GPGGA,032753.00,4220.21676,N,07105.37628,W,2,12,1.18,13.9,M,-33.2,M,,0000*59";

// Replaces the checksum of `sentence` ("...*HH") by the correct one for its body.
std::string WithChecksum(const std::string& sentence_without_checksum) {
  char buffer[4];
  std::snprintf(buffer, sizeof(buffer), "*%02X",
                NmeaChecksum(std::string_view(sentence_without_checksum).substr(1)));
  return sentence_without_checksum + buffer;
}

TEST(Nmea, ParsesRealVnymrFieldsRawInSensorUnitsAndFrame) {
  const VnymrResult r = ParseVnymr(std::string(kRealVnymr) + "\r\n");
  ASSERT_EQ(r.status, NmeaStatus::kOk) << NmeaStatusName(r.status);
  EXPECT_TRUE(r.has_checksum);
  EXPECT_DOUBLE_EQ(r.value.yaw_deg, 16.479);
  EXPECT_DOUBLE_EQ(r.value.pitch_deg, 2.878);
  EXPECT_DOUBLE_EQ(r.value.roll_deg, 1.528);
  EXPECT_DOUBLE_EQ(r.value.mag_gauss[0], 0.2457);
  EXPECT_DOUBLE_EQ(r.value.mag_gauss[1], 0.0148);
  EXPECT_DOUBLE_EQ(r.value.mag_gauss[2], 0.5023);
  EXPECT_DOUBLE_EQ(r.value.accel_mps2[0], 0.471);
  EXPECT_DOUBLE_EQ(r.value.accel_mps2[1], -0.248);
  EXPECT_DOUBLE_EQ(r.value.accel_mps2[2], -9.751);  // FRD: z down reads -g at rest
  EXPECT_DOUBLE_EQ(r.value.gyro_radps[0], 0.000720);
  EXPECT_DOUBLE_EQ(r.value.gyro_radps[1], 0.001521);
  EXPECT_DOUBLE_EQ(r.value.gyro_radps[2], -0.000014);
}

TEST(Nmea, ParsesRealGpggaToSignedDegreesAndSecondsOfDay) {
  const GgaResult r = ParseGga(kRealGpgga);
  ASSERT_EQ(r.status, NmeaStatus::kOk) << NmeaStatusName(r.status);
  EXPECT_EQ(r.value.talker, "GP");
  EXPECT_DOUBLE_EQ(r.value.utc_time_of_day_s, 3 * 3600 + 27 * 60 + 53.0);
  EXPECT_NEAR(r.value.latitude_deg, 42.0 + 20.21676 / 60.0, 1e-12);
  EXPECT_NEAR(r.value.longitude_deg, -(71.0 + 5.37628 / 60.0), 1e-12);
  EXPECT_EQ(r.value.fix_quality, 2);
  EXPECT_EQ(r.value.satellites, 12);
  EXPECT_DOUBLE_EQ(r.value.hdop, 1.18);
  EXPECT_DOUBLE_EQ(r.value.altitude_m, 13.9);
  EXPECT_DOUBLE_EQ(r.value.geoid_separation_m, -33.2);
  EXPECT_TRUE(std::isnan(r.value.dgps_age_s));
  EXPECT_EQ(r.value.dgps_station, "0000");
  // The MANIFEST's decoded first fix: 42.336946, -71.089605.
  EXPECT_NEAR(r.value.latitude_deg, 42.336946, 1e-6);
  EXPECT_NEAR(r.value.longitude_deg, -71.089605, 1e-6);
}

TEST(Nmea, AcceptsGnggaAndSouthernWesternHemispheres) {
  const std::string s = WithChecksum(
      "$GNGGA,235959.50,3351.12345,S,15112.54321,E,1,07,0.9,5.0,M,"
      "22.1,M,3.5,0123");
  const GgaResult r = ParseGga(s);
  ASSERT_TRUE(r.ok()) << NmeaStatusName(r.status);
  EXPECT_EQ(r.value.talker, "GN");
  EXPECT_DOUBLE_EQ(r.value.utc_time_of_day_s, 23 * 3600 + 59 * 60 + 59.5);
  EXPECT_NEAR(r.value.latitude_deg, -(33.0 + 51.12345 / 60.0), 1e-12);
  EXPECT_NEAR(r.value.longitude_deg, 151.0 + 12.54321 / 60.0, 1e-12);
  EXPECT_DOUBLE_EQ(r.value.dgps_age_s, 3.5);
}

TEST(Nmea, GgaWithoutFixHasEmptyFieldsAsNaN) {
  const std::string s = WithChecksum("$GPGGA,000102.00,,,,,0,00,99.99,,,,,,");
  const GgaResult r = ParseGga(s);
  ASSERT_TRUE(r.ok()) << NmeaStatusName(r.status);
  EXPECT_EQ(r.value.fix_quality, 0);
  EXPECT_EQ(r.value.satellites, 0);
  EXPECT_TRUE(std::isnan(r.value.latitude_deg));
  EXPECT_TRUE(std::isnan(r.value.longitude_deg));
  EXPECT_TRUE(std::isnan(r.value.altitude_m));
  EXPECT_DOUBLE_EQ(r.value.utc_time_of_day_s, 62.0);
}

TEST(Nmea, AcceptsTheWrappingsOfRealLogs) {
  const std::string plain = kRealVnymr;
  const std::string wrapped[] = {
      plain,
      plain + "\r\n",
      plain + "\n",
      "  " + plain + " \t",
      "b'" + plain + "\\r\\n'",             // Python bytes repr, literal backslashes
      "b\"" + plain + "\\r\\n\"",           // same with double quotes
      "1678937272.738 " + plain + "\r\n",   // after a Unix timestamp
      "2023-03-16T03:27:52.738Z," + plain,  // after an ISO-8601 timestamp and a comma
      "\"" + plain + "\r\n\"",              // a quoted CSV field with CR/LF inside
  };
  for (const std::string& text : wrapped) {
    const VnymrResult r = ParseVnymr(text);
    EXPECT_EQ(r.status, NmeaStatus::kOk) << text << ": " << NmeaStatusName(r.status);
    EXPECT_TRUE(r.has_checksum) << text;
    EXPECT_DOUBLE_EQ(r.value.gyro_radps[2], -0.000014) << text;
    SentenceSpan span;
    ASSERT_EQ(FindSentence(text, &span), NmeaStatus::kOk) << text;
    EXPECT_EQ(span.sentence, plain) << text;
    EXPECT_EQ(span.tag, "VNYMR");
  }
}

TEST(Nmea, SentenceWithoutChecksumIsAcceptedAndSaysSo) {
  std::string s = kRealVnymr;
  s.resize(s.find('*'));
  for (const std::string& text : {s, s + "\r\n", "b'" + s + "\\r\\n'"}) {
    const VnymrResult r = ParseVnymr(text);
    EXPECT_EQ(r.status, NmeaStatus::kOk) << text;
    EXPECT_FALSE(r.has_checksum) << text;
    EXPECT_DOUBLE_EQ(r.value.accel_mps2[2], -9.751);
  }
}

TEST(Nmea, BadChecksumIsReportedDistinctly) {
  std::string s = kRealVnymr;
  s.replace(s.size() - 2, 2, "63");
  const VnymrResult r = ParseVnymr(s);
  EXPECT_EQ(r.status, NmeaStatus::kBadChecksum);
  EXPECT_TRUE(r.has_checksum);
  EXPECT_STREQ(NmeaStatusName(r.status), "bad checksum");
  // A corrupted body with the original checksum.
  std::string corrupted = kRealVnymr;
  corrupted[10] = '7';
  EXPECT_EQ(ParseVnymr(corrupted).status, NmeaStatus::kBadChecksum);
  // Malformed checksums: one digit, not hex, garbage after it.
  std::string one_digit = kRealVnymr;
  one_digit.pop_back();
  EXPECT_EQ(ParseVnymr(one_digit).status, NmeaStatus::kBadChecksum);
  EXPECT_EQ(ParseVnymr(std::string(kRealVnymr) + "x").status, NmeaStatus::kBadChecksum);
  std::string not_hex = kRealVnymr;
  not_hex.back() = 'G';
  EXPECT_EQ(ParseVnymr(not_hex).status, NmeaStatus::kBadChecksum);
  // Lower-case hex is fine.
  const std::string lower = WithChecksum(
      "$GPGGA,032753.00,4220.21676,N,07105.37628,W,2,12,1.18,"
      "13.9,M,-33.2,M,,0000");
  std::string lowered = lower;
  for (std::size_t i = lowered.size() - 2; i < lowered.size(); ++i) {
    lowered[i] = static_cast<char>(std::tolower(static_cast<unsigned char>(lowered[i])));
  }
  EXPECT_EQ(ParseGga(lowered).status, NmeaStatus::kOk) << lowered;
}

TEST(Nmea, VectorNavCrc16IsVerified) {
  std::string body = std::string(kRealVnymr).substr(1);
  body.resize(body.find('*'));
  char buffer[8];
  std::snprintf(buffer, sizeof(buffer), "*%04X", VectorNavCrc16(body));
  EXPECT_EQ(ParseVnymr("$" + body + buffer).status, NmeaStatus::kOk);
  std::snprintf(buffer, sizeof(buffer), "*%04X", (VectorNavCrc16(body) + 1) & 0xffff);
  EXPECT_EQ(ParseVnymr("$" + body + buffer).status, NmeaStatus::kBadChecksum);
  // The CRC-16-CCITT (XModem) check value of "123456789" is 0x31C3.
  EXPECT_EQ(VectorNavCrc16("123456789"), 0x31C3);
}

TEST(Nmea, TruncatedSentenceIsWrongFieldCount) {
  const std::string truncated = std::string(kRealVnymr).substr(0, 40);  // cut mid-record, no '*'
  const VnymrResult r = ParseVnymr(truncated);
  EXPECT_EQ(r.status, NmeaStatus::kWrongFieldCount);
  EXPECT_FALSE(r.has_checksum);
  const std::string extra = WithChecksum("$VNYMR,1,2,3,4,5,6,7,8,9,10,11,12,13");
  EXPECT_EQ(ParseVnymr(extra).status, NmeaStatus::kWrongFieldCount);
  EXPECT_EQ(ParseGga(WithChecksum("$GPGGA,032753.00,4220.21676,N")).status,
            NmeaStatus::kWrongFieldCount);
}

TEST(Nmea, NonNumericAndNonFiniteFieldsNameTheField) {
  const VnymrResult r = ParseVnymr(WithChecksum("$VNYMR,1,2,3,4,5,6,7,8,abc,10,11,12"));
  EXPECT_EQ(r.status, NmeaStatus::kNonNumericField);
  EXPECT_EQ(r.bad_field, 9);
  const VnymrResult empty = ParseVnymr(WithChecksum("$VNYMR,1,2,3,4,5,6,7,8,,10,11,12"));
  EXPECT_EQ(empty.status, NmeaStatus::kNonNumericField);
  const VnymrResult nan = ParseVnymr(WithChecksum("$VNYMR,1,2,nan,4,5,6,7,8,9,10,11,12"));
  EXPECT_EQ(nan.status, NmeaStatus::kNonFiniteField);
  EXPECT_EQ(nan.bad_field, 3);
  EXPECT_EQ(ParseVnymr(WithChecksum("$VNYMR,1,2,3,4,5,6,7,8,9,10,11,-inf")).status,
            NmeaStatus::kNonFiniteField);
  EXPECT_EQ(ParseVnymr(WithChecksum("$VNYMR,1,2,3,4,5,6,7,8,9,10,11,1e999")).status,
            NmeaStatus::kNonFiniteField);
  EXPECT_EQ(ParseVnymr(WithChecksum("$VNYMR,1,2,3,4,5,6,7,8,9,10,11,1.2.3")).status,
            NmeaStatus::kNonNumericField);
  const GgaResult gga =
      ParseGga(WithChecksum("$GPGGA,032753.00,42x0.21676,N,07105.37628,W,2,12,"
                            "1.18,13.9,M,-33.2,M,,0000"));
  EXPECT_EQ(gga.status, NmeaStatus::kNonNumericField);
  EXPECT_EQ(gga.bad_field, 2);
}

TEST(Nmea, InvalidGgaFieldsAreRejected) {
  const char* bad[] = {
      "$GPGGA,032753.00,4260.00000,N,07105.37628,W,2,12,1.18,13.9,M,-33.2,M,,0000",  // 60 min
      "$GPGGA,032753.00,4220.21676,Q,07105.37628,W,2,12,1.18,13.9,M,-33.2,M,,0000",  // hemisph.
      "$GPGGA,252753.00,4220.21676,N,07105.37628,W,2,12,1.18,13.9,M,-33.2,M,,0000",  // hour 25
      "$GPGGA,032753.00,4220.21676,N,18105.37628,W,2,12,1.18,13.9,M,-33.2,M,,0000",  // lon>180
      "$GPGGA,032753.00,4220.21676,N,07105.37628,W,2,12,1.18,13.9,F,-33.2,M,,0000",  // feet
  };
  for (const char* s : bad) {
    EXPECT_EQ(ParseGga(WithChecksum(s)).status, NmeaStatus::kInvalidField) << s;
  }
}

TEST(Nmea, OtherSentencesAndNoSentenceAreDistinguished) {
  EXPECT_EQ(ParseVnymr(kRealGpgga).status, NmeaStatus::kNotThisSentence);
  EXPECT_EQ(ParseGga(kRealVnymr).status, NmeaStatus::kNotThisSentence);
  EXPECT_EQ(ParseGga("$GPRMC,032753.00,A,4220.21676,N*00").status, NmeaStatus::kNotThisSentence);
  EXPECT_EQ(ParseVnymr("").status, NmeaStatus::kNoSentence);
  EXPECT_EQ(ParseVnymr("1678937272.738, nothing here $ 5").status, NmeaStatus::kNoSentence);
  EXPECT_STREQ(NmeaStatusName(NmeaStatus::kNotThisSentence), "other sentence type");
}

TEST(Nmea, FormattingReproducesRealSentencesByteForByte) {
  const VnymrResult vn = ParseVnymr(kRealVnymr);
  ASSERT_TRUE(vn.ok());
  EXPECT_EQ(FormatVnymr(vn.value), kRealVnymr);
  const GgaResult gga = ParseGga(kRealGpgga);
  ASSERT_TRUE(gga.ok());
  EXPECT_EQ(FormatGpgga(gga.value), kRealGpgga);
  const std::string driving =
      "$GPGGA,033135.00,4220.21922,N,07105.37225,W,2,12,1.20,14.2,M,-33.2,M,,0000*5E";
  EXPECT_EQ(FormatGpgga(ParseGga(driving).value), driving);
}

TEST(Nmea, FormatThenParseRoundTripsToTheSentenceDigits) {
  VnymrSentence in;
  in.yaw_deg = -123.4567;
  in.pitch_deg = 0.0004;
  in.roll_deg = 179.9996;
  in.mag_gauss[0] = -0.123456;
  in.mag_gauss[1] = 0.5;
  in.mag_gauss[2] = 1.23456;
  in.accel_mps2[0] = 12.3456;
  in.accel_mps2[1] = -0.0005;
  in.accel_mps2[2] = -9.80665;
  in.gyro_radps[0] = 0.1234567;
  in.gyro_radps[1] = -1.5;
  in.gyro_radps[2] = 3.0e-7;
  const std::string s = FormatVnymr(in);
  const VnymrResult r = ParseVnymr(s);
  ASSERT_TRUE(r.ok()) << s;
  EXPECT_TRUE(r.has_checksum);
  EXPECT_NEAR(r.value.yaw_deg, in.yaw_deg, 0.5e-3);
  EXPECT_NEAR(r.value.roll_deg, in.roll_deg, 0.5e-3);
  for (int i = 0; i < 3; ++i) {
    EXPECT_NEAR(r.value.mag_gauss[i], in.mag_gauss[i], 0.5e-4) << i;
    EXPECT_NEAR(r.value.accel_mps2[i], in.accel_mps2[i], 0.5e-3) << i;
    EXPECT_NEAR(r.value.gyro_radps[i], in.gyro_radps[i], 0.5e-6) << i;
  }

  GgaSentence fix;
  fix.utc_time_of_day_s = 86399.994;  // rounds to 23:59:59.99
  fix.latitude_deg = -42.99999999;    // 59.9999994' rounds up to the next whole degree
  fix.longitude_deg = 7.5;
  fix.fix_quality = 1;
  fix.satellites = 9;
  fix.hdop = 0.8;
  fix.altitude_m = -12.34;
  fix.geoid_separation_m = -33.2;
  const std::string g = FormatGpgga(fix);
  EXPECT_NE(g.find(",4300.00000,S,00730.00000,E,"), std::string::npos) << g;
  EXPECT_NE(g.find(",235959.99,"), std::string::npos) << g;
  const GgaResult back = ParseGga(g);
  ASSERT_TRUE(back.ok()) << g;
  EXPECT_NEAR(back.value.latitude_deg, fix.latitude_deg, 1e-5 / 60.0);
  EXPECT_NEAR(back.value.longitude_deg, fix.longitude_deg, 1e-12);
  EXPECT_NEAR(back.value.utc_time_of_day_s, 86399.99, 1e-9);
  EXPECT_EQ(back.value.fix_quality, 1);
  EXPECT_EQ(back.value.satellites, 9);
  EXPECT_DOUBLE_EQ(back.value.hdop, 0.8);
  EXPECT_DOUBLE_EQ(back.value.altitude_m, -12.3);
  // An empty fix formats as empty fields and parses back as NaN.
  const GgaResult empty = ParseGga(FormatGpgga(GgaSentence()));
  ASSERT_TRUE(empty.ok()) << FormatGpgga(GgaSentence());
  EXPECT_TRUE(std::isnan(empty.value.latitude_deg));
  EXPECT_EQ(empty.value.fix_quality, -1);
}

}  // namespace
}  // namespace nav
