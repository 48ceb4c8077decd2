#include "nav/io/text/nmea_log.h"

#include <fstream>
#include <string>

#include <gtest/gtest.h>

#include "common/test_support.h"
#include "nav/core/error.h"
#include "nav/io/text/csv.h"
#include "nav/io/text/csv_writer.h"
#include "nav/io/text/nmea.h"

namespace nav {
namespace {

constexpr const char* kVnymr =
    "$VNYMR,+016.479,+002.878,+001.528,+00.2457,+00.0148,+00.5023,+00.471,-00.248,-09.751,"
    "+00.000720,+00.001521,-00.000014*62";
constexpr const char* kGpgga =
    "$GPGGA,032753.00,4220.21676,N,07105.37628,W,2,12,1.18,13.9,M,-33.2,M,,0000*59";

LogContents Read(const std::string& text) { return ReadNmeaLog(ByteView{"log.txt", text}); }

using testing::ErrorOf;

const MessageTable* TableOf(const LogContents& contents, const std::string& tag) {
  for (const MessageTable& table : contents.tables) {
    if (table.topic == tag) return &table;
  }
  return nullptr;
}

TEST(NmeaLog, WithoutTimestampsOneTablePerSentenceType) {
  const std::string v = kVnymr, g = kGpgga;
  const LogContents contents = Read(v + "\r\n" + v + "\r\n" + g + "\r\n\r\n" + v + "\r\n");
  EXPECT_EQ(contents.format, "nmea-text");
  ASSERT_EQ(contents.tables.size(), 2u);
  const MessageTable* vn = TableOf(contents, "VNYMR");
  const MessageTable* gga = TableOf(contents, "GPGGA");
  ASSERT_TRUE(vn && gga);
  EXPECT_EQ(vn->message_type, "$VNYMR");
  EXPECT_EQ(vn->size(), 3u);
  EXPECT_EQ(gga->size(), 1u);
  EXPECT_TRUE(vn->record_time_ns.empty());
  ASSERT_NE(vn->Find("sentence"), nullptr);
  EXPECT_EQ(vn->Find("sentence")->texts[2], v);  // CR stripped
  EXPECT_TRUE(ParseGga(gga->Find("sentence")->texts[0]).ok());
  EXPECT_EQ(contents.skipped.Total(), 0u);
}

TEST(NmeaLog, UnixTimestampsWithAnySeparatorBecomeRecordTimes) {
  const std::string v = kVnymr, g = kGpgga;
  const LogContents contents = Read("1678937272.738 " + v + "\n" +            // space
                                    "1678937272.7630001," + v + "\n" +        // comma
                                    "1678937273\t" + g + "\n" +               // tab
                                    "1678937272.788, b'" + v + "\\r\\n'\n");  // bytes repr
  const MessageTable* vn = TableOf(contents, "VNYMR");
  const MessageTable* gga = TableOf(contents, "GPGGA");
  ASSERT_TRUE(vn && gga);
  ASSERT_EQ(vn->record_time_ns.size(), 3u);
  EXPECT_EQ(vn->record_time_ns[0], 1678937272738000000LL);
  EXPECT_EQ(vn->record_time_ns[1], 1678937272763000100LL);
  EXPECT_EQ(vn->record_time_ns[2], 1678937272788000000LL);
  EXPECT_EQ(vn->Find("sentence")->texts[2], v);  // unwrapped from the bytes repr
  EXPECT_EQ(gga->record_time_ns[0], 1678937273000000000LL);
  EXPECT_EQ(contents.skipped.Total(), 0u);
}

TEST(NmeaLog, Iso8601Timestamps) {
  const std::string v = kVnymr;
  const LogContents contents =
      Read("2023-03-16T03:27:52.738Z " + v + "\n" + "2023-03-16 03:27:52.763," + v + "\n" +
           "2023-03-15T23:27:52.788-04:00\t" + v + "\n");
  const MessageTable* vn = TableOf(contents, "VNYMR");
  ASSERT_TRUE(vn);
  ASSERT_EQ(vn->size(), 3u);
  EXPECT_EQ(vn->record_time_ns[0], 1678937272738000000LL);
  EXPECT_EQ(vn->record_time_ns[1], 1678937272763000000LL);
  EXPECT_EQ(vn->record_time_ns[2], 1678937272788000000LL);
}

TEST(NmeaLog, MalformedLinesAreCountedAndGoodLinesKept) {
  const std::string v = kVnymr;
  std::string bad_checksum = v;
  bad_checksum.replace(bad_checksum.size() - 2, 2, "00");
  const std::string text =
      "# logger v1.2\n"  // 1 comment: ignored
      "1678937272.738 " +
      v + "\n" +                      // 2 good
      "garbage without a sentence\n"  // 3 no sentence
      "12:30 " +
      v + "\n" +                                    // 4 bad timestamp
      v + "\n" +                                    // 5 missing timestamp
      "1678937272.763 " + bad_checksum + "\n" +     // 6 kept: parser counts
      "1678937272.788 " + v.substr(0, 30) + "\n" +  // 7 truncated: kept
      "1678937272.813 " + v + "\n";                 // 8 good
  const LogContents contents = Read(text);
  const MessageTable* vn = TableOf(contents, "VNYMR");
  ASSERT_TRUE(vn);
  ASSERT_EQ(vn->size(), 4u);
  EXPECT_EQ(vn->record_time_ns[3], 1678937272813000000LL);
  const std::vector<std::string>& s = vn->Find("sentence")->texts;
  EXPECT_EQ(ParseVnymr(s[1]).status, NmeaStatus::kBadChecksum);
  EXPECT_EQ(ParseVnymr(s[2]).status, NmeaStatus::kWrongFieldCount);
  EXPECT_TRUE(ParseVnymr(s[3]).ok());
  EXPECT_EQ(contents.skipped.Count("no sentence"), 1u);
  EXPECT_EQ(contents.skipped.Count("bad timestamp"), 1u);
  EXPECT_EQ(contents.skipped.Count("missing timestamp"), 1u);
  EXPECT_EQ(contents.skipped.Total(), 3u);
  ASSERT_EQ(contents.warnings.size(), 1u);
  const std::string& message = contents.warnings[0].message;
  EXPECT_NE(message.find("skipped 3 lines"), std::string::npos) << message;
  EXPECT_NE(message.find("1 no sentence (line 3)"), std::string::npos) << message;
  EXPECT_NE(message.find("1 bad timestamp (line 4)"), std::string::npos) << message;
  EXPECT_NE(message.find("1 missing timestamp (line 5)"), std::string::npos) << message;
}

TEST(NmeaLog, GluedSentencesOnOneLineAreAllKept) {
  const std::string v = kVnymr, g = kGpgga;
  const LogContents contents = Read("1678937273.0 " + g + v + "\r\n1678937273.025 " + v + "\n");
  const MessageTable* vn = TableOf(contents, "VNYMR");
  const MessageTable* gga = TableOf(contents, "GPGGA");
  ASSERT_TRUE(vn && gga);
  ASSERT_EQ(vn->size(), 2u);
  ASSERT_EQ(gga->size(), 1u);
  EXPECT_EQ(gga->Find("sentence")->texts[0], g);
  EXPECT_EQ(vn->Find("sentence")->texts[0], v);
  EXPECT_EQ(vn->record_time_ns[0], 1678937273000000000LL);  // the line's time
  EXPECT_TRUE(ParseGga(g + v).ok());  // the parser reads the first of glued sentences
}

TEST(NmeaLog, TimestampOnALaterLineOfAnUntimedLogIsCounted) {
  const std::string v = kVnymr;
  const LogContents contents = Read(v + "\n1678937272.738 " + v + "\n" + v + "\n");
  EXPECT_EQ(TableOf(contents, "VNYMR")->size(), 2u);
  EXPECT_EQ(contents.skipped.Count("unexpected timestamp"), 1u);
}

TEST(NmeaLog, FileLevelProblemsThrow) {
  EXPECT_NE(ErrorOf([] { Read(""); }).find("log.txt: empty file"), std::string::npos);
  EXPECT_NE(
      ErrorOf([] { Read(std::string("$VN\x00\x01", 5)); }).find("log.txt: at byte 3: binary data"),
      std::string::npos);
  EXPECT_NE(ErrorOf([] {
              Read("hello\nworld\n");
            }).find("log.txt: no NMEA sentence ('$' + tag) on any line (log.txt: skipped 2 lines"),
            std::string::npos)
      << ErrorOf([] { Read("hello\nworld\n"); });
}

TEST(NmeaLog, LooksLikeNmeaLog) {
  const std::string v = kVnymr;
  EXPECT_TRUE(LooksLikeNmeaLog(v + "\r\n" + v + "\r\n"));
  EXPECT_TRUE(LooksLikeNmeaLog("# header\n1678937272.738 " + v + "\n"));
  EXPECT_TRUE(LooksLikeNmeaLog("2023-03-16T03:27:52Z," + v + "\n"));
  EXPECT_FALSE(LooksLikeNmeaLog("Time,ax,VNYMR\n1.0,2.0,\"" + v + "\"\n"));
  EXPECT_FALSE(LooksLikeNmeaLog("1678937272.738,0.5," + v + "\n"));  // a headerless CSV
  EXPECT_FALSE(LooksLikeNmeaLog(""));
}

TEST(NmeaLogRealData, AmpomahSentencesAsATimestampedTextLog) {
  // GIVEN the raw $VNYMR and $GPGGA sentences of ampomah-i's circles recording, written as a
  // text log "<record time> <sentence>" (each with its original CR/LF) in time order,
  NAV_REQUIRE_SHARED(imu, "ampomah-i/LAB4/Analysis/data_going_in_circles/imu.csv");
  NAV_REQUIRE_SHARED(gnss, "ampomah-i/LAB4/Analysis/data_going_in_circles/gnss.csv");
  const MessageTable vn = ReadCsvFile(imu).tables.at(0);
  const MessageTable gps = ReadCsvFile(gnss).tables.at(0);
  const std::string path = testing::ScratchDir("NmeaLogRealData") + "/circles.log";
  {
    std::ofstream out(path, std::ios::binary);
    std::size_t i = 0, j = 0;
    while (i < vn.size() || j < gps.size()) {
      const bool take_vn =
          j == gps.size() || (i < vn.size() && vn.record_time_ns[i] <= gps.record_time_ns[j]);
      const MessageTable& t = take_vn ? vn : gps;
      const std::size_t row = take_vn ? i++ : j++;
      out << FormatSecondsExact(t.record_time_ns[row]) << ' '
          << t.Find(take_vn ? "VNYMR" : "Message")->texts[row];
    }
  }
  // WHEN it is read back,
  const LogContents contents = ReadNmeaLogFile(path);
  // THEN every sentence is there with its exact time, and every one parses.
  EXPECT_EQ(contents.skipped.Total(), 0u);
  const MessageTable* vnymr = TableOf(contents, "VNYMR");
  const MessageTable* gpgga = TableOf(contents, "GPGGA");
  ASSERT_TRUE(vnymr && gpgga);
  ASSERT_EQ(vnymr->size(), 6982u);
  ASSERT_EQ(gpgga->size(), 175u);
  EXPECT_EQ(vnymr->record_time_ns, vn.record_time_ns);
  EXPECT_EQ(gpgga->record_time_ns, gps.record_time_ns);
  std::size_t valid = 0;
  for (const std::string& s : vnymr->Find("sentence")->texts) valid += ParseVnymr(s).ok();
  for (const std::string& s : gpgga->Find("sentence")->texts) valid += ParseGga(s).ok();
  EXPECT_EQ(valid, 6982u + 175u);
}

}  // namespace
}  // namespace nav
