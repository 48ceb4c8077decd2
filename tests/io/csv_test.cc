#include "nav/io/text/csv.h"

#include <charconv>
#include <cmath>
#include <cstring>
#include <random>
#include <string>

#include <gtest/gtest.h>

#include "common/test_support.h"
#include "nav/core/error.h"
#include "nav/io/text/csv_writer.h"
#include "nav/io/text/nmea.h"
#include "nav/io/text/text_fields.h"

namespace nav {
namespace {

LogContents Read(const std::string& text, const CsvReadOptions& options = {}) {
  return ReadCsv(ByteView{"test.csv", text}, options);
}

using testing::ColumnNamed;
using testing::ErrorOf;

constexpr const char* kVnymr =
    "$VNYMR,+016.479,+002.878,+001.528,+00.2457,+00.0148,+00.5023,+00.471,-00.248,-09.751,"
    "+00.000720,+00.001521,-00.000014*62";

TEST(TextFields, SecondsToNanosIsExactAndIso8601IsUtc) {
  EXPECT_EQ(ParseSecondsToNanos("1678937272.7380543"), 1678937272738054300LL);
  EXPECT_EQ(ParseSecondsToNanos("1678937272.0000000015"), 1678937272000000002LL);  // half up
  EXPECT_EQ(ParseSecondsToNanos(" 12 "), 12 * kNanosPerSecond);
  EXPECT_EQ(ParseSecondsToNanos("-1.5"), -1500000000LL);
  EXPECT_EQ(ParseSecondsToNanos(".25"), 250000000LL);
  EXPECT_EQ(ParseSecondsToNanos("1.6789e9"), 1678900000LL * kNanosPerSecond);
  EXPECT_FALSE(ParseSecondsToNanos("12:30"));
  EXPECT_FALSE(ParseSecondsToNanos(""));
  EXPECT_FALSE(ParseSecondsToNanos("nan"));
  EXPECT_EQ(ParseIso8601ToNanos("2023-03-16T03:27:52Z"), 1678937272LL * kNanosPerSecond);
  EXPECT_EQ(ParseIso8601ToNanos("2023-03-16 03:27:52.738"), 1678937272738000000LL);
  EXPECT_EQ(ParseIso8601ToNanos("2023-03-15T23:27:52.5-04:00"), 1678937272500000000LL);
  EXPECT_EQ(ParseIso8601ToNanos("2000-02-29T12:00:00+0000"), 951825600LL * kNanosPerSecond);
  EXPECT_EQ(ParseIso8601ToNanos("1969-12-31T23:59:59Z"), -kNanosPerSecond);
  EXPECT_FALSE(ParseIso8601ToNanos("2023-02-29T00:00:00Z"));  // not a leap year
  EXPECT_FALSE(ParseIso8601ToNanos("2023-03-16T03:27"));
  EXPECT_FALSE(ParseIso8601ToNanos("1678937272.738"));
  double v = 0.0;
  EXPECT_EQ(ParseDoubleField("+1.5", &v), NumberStatus::kOk);
  EXPECT_DOUBLE_EQ(v, 1.5);
  EXPECT_EQ(ParseDoubleField("1e-400", &v), NumberStatus::kOk);
  EXPECT_EQ(v, 0.0);
  EXPECT_EQ(ParseDoubleField("1e400", &v), NumberStatus::kNonFinite);
  EXPECT_EQ(ParseDoubleField("inf", &v), NumberStatus::kNonFinite);
  EXPECT_EQ(ParseDoubleField("1,5", &v), NumberStatus::kNonNumeric);
  EXPECT_EQ(ParseDoubleField("  ", &v), NumberStatus::kEmpty);
}

TEST(TextFields, FastDecimalPathAgreesWithFromCharsBitForBit) {
  // Random decimals of 1-19 digits with 0-19 of them after the point, both signs: the fast
  // path (m / 10^k) must give exactly the double std::from_chars gives.
  std::mt19937_64 rng(3);
  for (int trial = 0; trial < 200000; ++trial) {
    const int digits = 1 + static_cast<int>(rng() % 19);
    const int fraction = static_cast<int>(rng() % (digits + 1));
    std::string text = rng() % 2 ? "-" : "";
    for (int i = 0; i < digits; ++i) {
      if (i == digits - fraction) text += i == 0 ? "0." : ".";
      text += static_cast<char>('0' + rng() % 10);
    }
    double expected = 0.0;
    std::from_chars(text.data(), text.data() + text.size(), expected);
    double actual = 1.0;
    ASSERT_EQ(ParseDoubleField(text, &actual), NumberStatus::kOk) << text;
    ASSERT_EQ(std::memcmp(&expected, &actual, sizeof(double)), 0) << text;
  }
}

TEST(Csv, BagpyExportExpandsTuplesAndKeepsQuotedSentencesWithCrLf) {
  // GIVEN a bagpy message_by_topic export: Time in seconds, covariance tuples as quoted strings,
  // and the raw sentence quoted with its CR/LF inside the quotes.
  const std::string text =
      "Time,header.seq,header.stamp.secs,header.stamp.nsecs,header.frame_id,"
      "imu.orientation_covariance,imu.angular_velocity.z,VNYMR\n"
      "1678937272.7380543,2739,1678937272,727392196,imu1_frame,"
      "\"(0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0)\",-1e-05,\"" +
      std::string(kVnymr) +
      "\r\n\"\n"
      "1678937272.781,2740,1678937272,752392196,imu1_frame,"
      "\"(1.5, 0.0, 0.0, 0.0, 2e-3, 0.0, 0.0, 0.0, -1)\",0.0002,\"" +
      std::string(kVnymr) + "\r\n\"\n";
  const LogContents contents = Read(text);
  EXPECT_EQ(contents.format, "bagpy-csv");
  ASSERT_EQ(contents.tables.size(), 1u);
  const MessageTable& table = contents.tables[0];
  EXPECT_EQ(table.topic, "test");
  ASSERT_EQ(table.size(), 2u);
  EXPECT_EQ(table.record_time_ns[0], 1678937272738054300LL);
  EXPECT_EQ(table.record_time_ns[1], 1678937272781000000LL);
  EXPECT_EQ(table.Find("Time"), nullptr);  // it is the record time
  EXPECT_EQ(table.columns.size(), 15u);    // the 9-tuple became 9 columns
  EXPECT_EQ(ColumnNamed(table, "header.stamp.nsecs").numbers[1], 752392196.0);
  EXPECT_EQ(ColumnNamed(table, "header.frame_id").kind, Column::Kind::kText);
  EXPECT_EQ(ColumnNamed(table, "header.frame_id").texts[0], "imu1_frame");
  // Named like the bag reader's fixed arrays, so a bag and its CSV export give the same names.
  EXPECT_EQ(table.Find("imu.orientation_covariance"), nullptr);
  EXPECT_EQ(table.columns[4].name, "imu.orientation_covariance[0]");
  EXPECT_EQ(ColumnNamed(table, "imu.orientation_covariance[0]").numbers[0], 0.0);
  EXPECT_EQ(ColumnNamed(table, "imu.orientation_covariance[0]").numbers[1], 1.5);
  EXPECT_EQ(ColumnNamed(table, "imu.orientation_covariance[4]").numbers[1], 2e-3);
  EXPECT_EQ(ColumnNamed(table, "imu.orientation_covariance[8]").numbers[1], -1.0);
  EXPECT_DOUBLE_EQ(ColumnNamed(table, "imu.angular_velocity.z").numbers[0], -1e-05);
  const Column& sentence = ColumnNamed(table, "VNYMR");
  ASSERT_EQ(sentence.kind, Column::Kind::kText);
  EXPECT_EQ(sentence.texts[1], std::string(kVnymr) + "\r\n");
  EXPECT_TRUE(ParseVnymr(sentence.texts[1]).ok());
  EXPECT_EQ(contents.skipped.Total(), 0u);
}

TEST(Csv, BagpyTimeInIntegerNanosecondsIsAccepted) {
  const LogContents contents = Read("Time,ax\n1678937272738054301,1\n1678937272.5,2\n");
  ASSERT_EQ(contents.tables[0].size(), 2u);
  EXPECT_EQ(contents.tables[0].record_time_ns[0], 1678937272738054301LL);
  EXPECT_EQ(contents.tables[0].record_time_ns[1], 1678937272500000000LL);
}

TEST(Csv, CrLfLineEndingsAndEscapedQuotes) {
  const std::string text = "t,name,ax\r\n0.5,\"say \"\"hi\"\", twice\",1.25\r\n1.0,plain,-2\r\n";
  const LogContents contents = Read(text);
  const MessageTable& table = contents.tables[0];
  ASSERT_EQ(table.size(), 2u);
  EXPECT_EQ(ColumnNamed(table, "name").texts[0], "say \"hi\", twice");
  EXPECT_EQ(ColumnNamed(table, "name").texts[1], "plain");
  EXPECT_DOUBLE_EQ(ColumnNamed(table, "ax").numbers[1], -2.0);
  EXPECT_TRUE(table.record_time_ns.empty());
}

TEST(Csv, HeaderlessWithSpilledSentenceAndGarbageCovariance) {
  // GIVEN a headerless CSV (pandas to_csv(header=False)) where the raw sentence was written
  // unquoted and spills over 13 fields, a covariance tuple spills over 3, and a covariance
  // column holds numpy reprs and garbage.
  std::string sentence_no_checksum = kVnymr;
  sentence_no_checksum.resize(sentence_no_checksum.find('*'));
  const std::string text = "1678937272.738,0.471,-0.248,-9.751," + std::string(kVnymr) +
                           ",(0.0, 0.0, 0.0),[0. 0. 0.]\n"
                           "1678937272.763,0.5,-0.25,-9.8,b'" +
                           std::string(kVnymr) +
                           "\\r\\n',(0.0, 1.0, 0.0),[0. 0. 0.]\n"
                           "1678937272.788,0.52,-0.26,-9.79," +
                           sentence_no_checksum + ",(0.0, 0.0, 2.0),<memory at 0x7f3a>\n";
  const LogContents contents = Read(text);
  EXPECT_EQ(contents.format, "csv");
  const MessageTable& table = contents.tables[0];
  ASSERT_EQ(table.size(), 3u) << (contents.warnings.empty() ? ""
                                                            : contents.warnings.back().message);
  ASSERT_EQ(table.columns.size(), 9u);
  EXPECT_EQ(table.columns[0].name, "col0");
  EXPECT_DOUBLE_EQ(ColumnNamed(table, "col0").numbers[2], 1678937272.788);
  EXPECT_DOUBLE_EQ(ColumnNamed(table, "col3").numbers[1], -9.8);
  const Column& sentence = ColumnNamed(table, "sentence");
  EXPECT_EQ(table.columns[4].name, "sentence");
  EXPECT_EQ(sentence.texts[0], kVnymr);
  EXPECT_EQ(sentence.texts[1], "b'" + std::string(kVnymr) + "\\r\\n'");
  EXPECT_EQ(sentence.texts[2], sentence_no_checksum);
  for (const std::string& s : sentence.texts) EXPECT_TRUE(ParseVnymr(s).ok()) << s;
  EXPECT_EQ(ColumnNamed(table, "col5[1]").numbers[1], 1.0);  // the re-joined tuple, expanded
  EXPECT_EQ(ColumnNamed(table, "col5[2]").numbers[2], 2.0);
  EXPECT_EQ(ColumnNamed(table, "col6").kind, Column::Kind::kText);  // garbage: kept as text
  EXPECT_EQ(ColumnNamed(table, "col6").texts[2], "<memory at 0x7f3a>");
  EXPECT_EQ(contents.skipped.Total(), 0u);
  bool headerless = false, rejoined = false;
  for (const Warning& w : contents.warnings) {
    headerless |= w.code == "csv-headerless";
    rejoined |= w.code == "csv-sentence-rejoined" && w.message.find(" 3 rows") != std::string::npos;
  }
  EXPECT_TRUE(headerless);
  EXPECT_TRUE(rejoined);
}

TEST(Csv, TupleValuesThatDoNotFitBecomeNaNAndTheRowIsKept) {
  // GIVEN 20 good rows, then one tuple of the wrong size and one with a non-number: the columns
  // stay tuple columns (90% of the values fit), the two bad values become NaN, rows are kept.
  std::string text = "Time,cov,numpy,mixed\n";
  for (int i = 0; i < 20; ++i) {
    text += std::to_string(i) + ",\"(1.0, 2.0, 3.0)\",[0. 1. 2.]," +
            (i % 4 == 0 ? "\"(1, 2, 3)\"" : "\"(1, 2)\"") + "\n";
  }
  text += "20,\"(1.0, 2.0)\",[0.  1.5e-3  nan],\"(1, 2)\"\n";  // line 22: cov has 2 elements
  text += "21,\"(4.0, oops, 6.0)\",,\"(1, 2)\"\n";             // line 23: not numeric
  text += "22,\"(7.0, 8.0, 9.0)\",[3. 4. 5.],\"(1, 2)\"\n";
  const LogContents contents = Read(text);
  const MessageTable& table = contents.tables[0];
  ASSERT_EQ(table.size(), 23u);
  EXPECT_EQ(contents.skipped.Total(), 0u);
  EXPECT_EQ(ColumnNamed(table, "cov[2]").numbers[0], 3.0);
  EXPECT_TRUE(std::isnan(ColumnNamed(table, "cov[0]").numbers[20]));
  EXPECT_TRUE(std::isnan(ColumnNamed(table, "cov[1]").numbers[21]));
  EXPECT_EQ(ColumnNamed(table, "cov[1]").numbers[22], 8.0);
  EXPECT_EQ(ColumnNamed(table, "numpy[1]").numbers[20], 1.5e-3);
  EXPECT_TRUE(std::isnan(ColumnNamed(table, "numpy[2]").numbers[20]));  // "nan" element
  EXPECT_TRUE(std::isnan(ColumnNamed(table, "numpy[0]").numbers[21]));  // empty
  EXPECT_EQ(ColumnNamed(table, "mixed").kind, Column::Kind::kText);     // 25% of another size: text
  EXPECT_EQ(ColumnNamed(table, "mixed").texts[0], "(1, 2, 3)");
  bool reported = false;
  for (const Warning& w : contents.warnings) {
    reported |= w.code == "csv-tuple-mismatch" &&
                w.message.find("2 rows had a tuple") != std::string::npos &&
                w.message.find("(lines 22, 23)") != std::string::npos;
  }
  EXPECT_TRUE(reported);
}

TEST(Csv, SpilledSentenceWithoutChecksumStopsAtItsFieldCount) {
  std::string bare = kVnymr;
  bare.resize(bare.find('*'));
  const LogContents contents = Read("1.0," + bare + ",note*1,7\n2.0," + bare + ",note*2,8\n");
  const MessageTable& table = contents.tables[0];
  ASSERT_EQ(table.size(), 2u);
  ASSERT_EQ(table.columns.size(), 4u);
  EXPECT_EQ(ColumnNamed(table, "sentence").texts[1], bare);
  EXPECT_EQ(ColumnNamed(table, "col2").texts[1], "note*2");
  EXPECT_EQ(ColumnNamed(table, "col3").numbers[1], 8.0);
}

TEST(Csv, HeaderlessAllNumericAndSentenceOnlyRows) {
  const LogContents numeric = Read("0.0,1,2\n0.025,3,4\n");
  ASSERT_EQ(numeric.tables[0].size(), 2u);
  EXPECT_EQ(numeric.tables[0].columns[2].name, "col2");
  EXPECT_DOUBLE_EQ(numeric.tables[0].columns[2].numbers[1], 4.0);
  // A file of sentences only is CSV-shaped too: one text column.
  const LogContents sentences = Read(std::string(kVnymr) + "\n" + kVnymr + "\n");
  ASSERT_EQ(sentences.tables[0].columns.size(), 1u);
  EXPECT_EQ(sentences.tables[0].columns[0].name, "sentence");
  EXPECT_EQ(sentences.tables[0].size(), 2u);
}

TEST(Csv, PlainShortNamesAreKeptAsWritten) {
  const LogContents contents = Read(
      "t,ax,ay,az,gx,gy,gz,mx,my,mz,lat,lon,alt\n"
      "0.000,0.1,0.2,-9.8,0.01,0.02,0.03,0.2,0.01,0.5,42.3,-71.08,14.2\n"
      "0.025,0.1,0.2,-9.8,0.01,0.02,0.03,0.2,0.01,0.5,,,\n");
  EXPECT_EQ(contents.format, "csv");
  const MessageTable& table = contents.tables[0];
  ASSERT_EQ(table.columns.size(), 13u);
  EXPECT_EQ(table.columns[0].name, "t");
  EXPECT_EQ(table.columns[12].name, "alt");
  EXPECT_DOUBLE_EQ(ColumnNamed(table, "t").numbers[1], 0.025);
  EXPECT_TRUE(std::isnan(ColumnNamed(table, "lat").numbers[1]));  // empty -> NaN, row kept
  EXPECT_TRUE(table.record_time_ns.empty());
}

TEST(Csv, DuplicateAndEmptyHeaderNamesAreMadeUnique) {
  const LogContents contents = Read(",x,x,y\n0,1,2,3\n1,4,5,6\n");
  const MessageTable& table = contents.tables[0];
  ASSERT_EQ(table.columns.size(), 4u);
  EXPECT_EQ(table.columns[0].name, "col0");  // pandas' unnamed index column
  EXPECT_EQ(table.columns[1].name, "x");
  EXPECT_EQ(table.columns[2].name, "x_2");
  EXPECT_DOUBLE_EQ(table.columns[2].numbers[1], 5.0);
}

TEST(Csv, RostopicEchoExportSplitsStampAndStripsFieldPrefix) {
  const std::string text =
      "%time,field.header.seq,field.header.stamp,field.header.frame_id,"
      "field.orientation_covariance0,field.orientation_covariance1,field.angular_velocity.z\n"
      "1678937272738054301,2739,1678937272727392196,imu1_frame,0.0,0.5,-1e-05\n"
      "1678937272763054302,2740,1678937272752392196,imu1_frame,0.0,0.5,0.25\n";
  const LogContents contents = Read(text);
  EXPECT_EQ(contents.format, "rostopic-csv");
  const MessageTable& table = contents.tables[0];
  ASSERT_EQ(table.size(), 2u);
  EXPECT_EQ(table.record_time_ns[0], 1678937272738054301LL);  // exact ns
  EXPECT_EQ(table.record_time_ns[1], 1678937272763054302LL);
  EXPECT_EQ(ColumnNamed(table, "header.stamp.secs").numbers[0], 1678937272.0);
  EXPECT_EQ(ColumnNamed(table, "header.stamp.nsecs").numbers[1], 752392196.0);
  EXPECT_EQ(ColumnNamed(table, "header.frame_id").texts[0], "imu1_frame");
  EXPECT_DOUBLE_EQ(ColumnNamed(table, "orientation_covariance[1]").numbers[0], 0.5);
  EXPECT_DOUBLE_EQ(ColumnNamed(table, "angular_velocity.z").numbers[1], 0.25);
  EXPECT_EQ(table.Find("field.header.seq"), nullptr);
  EXPECT_NE(table.Find("header.seq"), nullptr);
}

TEST(Csv, RostopicStampInDecimalSecondsIsSplitToo) {
  const LogContents contents =
      Read("%time,field.header.stamp,field.x\n1678937272738054301,1678937272.5,1\n");
  const MessageTable& table = contents.tables[0];
  ASSERT_EQ(table.size(), 1u);
  EXPECT_EQ(ColumnNamed(table, "header.stamp.secs").numbers[0], 1678937272.0);
  EXPECT_EQ(ColumnNamed(table, "header.stamp.nsecs").numbers[0], 500000000.0);
}

TEST(Csv, ColumnMapRenamesColumnsToCanonicalNames) {
  const ColumnMap map = ParseColumnMap(
      "# my logger's names\n"
      "accel.x = AccX\n"
      "  gyro.z=GyrZ   # rad/s\n"
      "\n"
      "\"time\" = \"t stamp\"\n"
      "mag.x = NotInThisFile\n",
      "map.txt");
  ASSERT_EQ(map.entries.size(), 4u);
  EXPECT_EQ(map.entries[2].field, "time");
  EXPECT_EQ(map.entries[2].column, "t stamp");
  EXPECT_EQ(map.entries[1].line, 3);
  CsvReadOptions options;
  options.column_map = map;
  const LogContents contents = Read("t stamp,AccX,GyrZ,other\n0.1,1,2,3\n0.2,4,5,6\n", options);
  const MessageTable& table = contents.tables[0];
  EXPECT_DOUBLE_EQ(ColumnNamed(table, "accel.x").numbers[1], 4.0);
  EXPECT_DOUBLE_EQ(ColumnNamed(table, "gyro.z").numbers[0], 2.0);
  EXPECT_DOUBLE_EQ(ColumnNamed(table, "time").numbers[1], 0.2);
  EXPECT_NE(table.Find("other"), nullptr);
  EXPECT_EQ(table.Find("AccX"), nullptr);
  bool reported = false;
  for (const Warning& w : contents.warnings) {
    reported |=
        w.code == "csv-column-map" && w.message.find("AccX -> accel.x") != std::string::npos;
  }
  EXPECT_TRUE(reported);
  // Headerless files are mapped by their colN names.
  CsvReadOptions headerless;
  headerless.column_map = ParseColumnMap("time = col0\naccel.z = col3\n", "map2.txt");
  const LogContents h = Read("0.0,1,2,-9.8\n0.025,1,2,-9.7\n", headerless);
  EXPECT_DOUBLE_EQ(ColumnNamed(h.tables[0], "accel.z").numbers[1], -9.7);
  EXPECT_DOUBLE_EQ(ColumnNamed(h.tables[0], "time").numbers[1], 0.025);
}

TEST(Csv, ColumnMapErrorsNameTheMapLine) {
  EXPECT_NE(ErrorOf([] {
              ParseColumnMap("accel.x = ax\nbroken line\n", "map.txt");
            }).find("map.txt: line 2: expected 'field = column'"),
            std::string::npos);
  EXPECT_NE(ErrorOf([] {
              ParseColumnMap("accel.x = ax\naccel.x = ay\n", "map.txt");
            }).find("map.txt: line 2: 'accel.x' is already mapped on line 1"),
            std::string::npos);
  EXPECT_NE(ErrorOf([] { ParseColumnMap(" = ax\n", "map.txt"); }).find("line 1"),
            std::string::npos);
  CsvReadOptions options;
  options.column_map = ParseColumnMap("ax = AccX\n", "map.txt");
  EXPECT_NE(ErrorOf([&] {
              Read("AccX,ax\n1,2\n", options);
            }).find("map.txt: line 1: 'ax' already names another column of test.csv"),
            std::string::npos);
  EXPECT_NE(ErrorOf([] { ReadColumnMapFile("/nonexistent/map.txt"); }).find("cannot open"),
            std::string::npos);
}

TEST(Csv, BadRowsAreCountedByKindAndGoodRowsAroundThemKept) {
  const std::string text =
      "Time,ax,name\n"              // line 1
      "1.0,0.1,a\n"                 // 2 good
      "2.0,abc,b\n"                 // 3 non-numeric
      "3.0,0.3\n"                   // 4 wrong field count
      "4.0,nan,d\n"                 // 5 non-finite
      "5.0,inf,e\n"                 // 6 non-finite
      "six,0.6,f\n"                 // 7 bad time
      "7.0,0.7,g,extra\n"           // 8 wrong field count
      "\n"                          // 9 blank: ignored
      "8.0,0.8,h\n"                 // 10 good
      "9.0,,i\n"                    // 11 good (empty -> NaN)
      "10.0,1.0,\"unterminated\n";  // 12 unterminated quote
  const LogContents contents = Read(text);
  const MessageTable& table = contents.tables[0];
  ASSERT_EQ(table.size(), 3u);
  EXPECT_EQ(table.record_time_ns[0], kNanosPerSecond);
  EXPECT_EQ(table.record_time_ns[1], 8 * kNanosPerSecond);
  EXPECT_EQ(ColumnNamed(table, "name").texts[1], "h");
  EXPECT_DOUBLE_EQ(ColumnNamed(table, "ax").numbers[1], 0.8);
  EXPECT_TRUE(std::isnan(ColumnNamed(table, "ax").numbers[2]));
  EXPECT_EQ(contents.skipped.Count("non-numeric field"), 1u);
  EXPECT_EQ(contents.skipped.Count("wrong field count"), 2u);
  EXPECT_EQ(contents.skipped.Count("non-finite field"), 2u);
  EXPECT_EQ(contents.skipped.Count("bad time"), 1u);
  EXPECT_EQ(contents.skipped.Count("unterminated quote"), 1u);
  EXPECT_EQ(contents.skipped.Total(), 7u);
  ASSERT_FALSE(contents.warnings.empty());
  const std::string& message = contents.warnings.back().message;
  EXPECT_EQ(contents.warnings.back().code, "csv-skipped-rows");
  EXPECT_NE(message.find("skipped 7 of 10 rows"), std::string::npos) << message;
  EXPECT_NE(message.find("2 wrong field count (lines 4, 8)"), std::string::npos) << message;
  EXPECT_NE(message.find("1 non-numeric field (line 3)"), std::string::npos) << message;
  EXPECT_NE(message.find("2 non-finite field (lines 5, 6)"), std::string::npos) << message;
  EXPECT_NE(message.find("1 bad time (line 7)"), std::string::npos) << message;
  EXPECT_NE(message.find("1 unterminated quote (line 12)"), std::string::npos) << message;
}

TEST(Csv, ColumnSelectionStoresTheSelectedColumnsAndStillChecksTheOthers) {
  // GIVEN a bagpy-like export with a sequence number, a frame id, a covariance tuple, a value and a
  // sentence, with bad values in the columns that will not be stored
  std::string text = "Time,header.seq,header.frame_id,cov,ax,VNYMR\n";
  for (int i = 0; i < 20; ++i) {
    text += std::to_string(i) + "," + std::to_string(i) + ",imu1_frame,\"(1.0, 2.0, 3.0)\",0." +
            std::to_string(i) + ",\"" + kVnymr + "\"\n";
  }
  text += "20,abc,imu1_frame,\"(1.0, 2.0, 3.0)\",0.5,\"" + std::string(kVnymr) + "\"\n";  // 22
  text += "21,21,imu1_frame,\"(1.0, 2.0)\",0.6,\"" + std::string(kVnymr) + "\"\n";        // 23
  text += "22,22,imu1_frame,\"(1.0, 2.0, 3.0)\",0.7\n";                                   // 24
  text += "23,nan,imu1_frame,\"(1.0, 2.0, 3.0)\",0.8,\"" + std::string(kVnymr) + "\"\n";  // 25
  // WHEN only `ax` and the columns holding sentences are selected
  struct Seen {
    std::string name;
    bool text, sentence_like;
  };
  std::vector<Seen> seen;
  CsvReadOptions options;
  options.select_columns = [&seen](const std::vector<CsvColumnSketch>& columns) {
    std::vector<bool> stored;
    for (const CsvColumnSketch& column : columns) {
      seen.push_back({std::string(column.name), column.text, column.sentence_like});
      stored.push_back(column.name == "ax" || column.sentence_like);
    }
    return stored;
  };
  const LogContents all = Read(text);
  const LogContents some = Read(text, options);
  // THEN the selection saw every column (Time included) with its kind and whether it holds
  // sentences; ax, the sentences and the record time are stored, the others named as unread
  ASSERT_EQ(seen.size(), 6u);
  EXPECT_EQ(seen[1].name, "header.seq");
  EXPECT_FALSE(seen[1].text);
  EXPECT_TRUE(seen[2].text);
  EXPECT_FALSE(seen[2].sentence_like);
  EXPECT_FALSE(seen[3].text);  // a tuple column is numeric
  EXPECT_TRUE(seen[5].text);
  EXPECT_TRUE(seen[5].sentence_like);
  const MessageTable& table = some.tables.at(0);
  ASSERT_EQ(table.columns.size(), 2u);
  EXPECT_EQ(table.columns[0].name, "ax");
  EXPECT_EQ(table.columns[1].name, "VNYMR");
  EXPECT_EQ(table.unread_columns, (std::vector<std::string>{"header.seq", "header.frame_id",
                                                            "cov[0]", "cov[1]", "cov[2]"}));
  EXPECT_EQ(table.columns.size() + table.unread_columns.size(), all.tables.at(0).columns.size());
  // and the columns read past are checked as stored ones: the same rows are skipped (text and
  // nan in header.seq, a short row), the same tuple mismatch is reported, the same values kept
  EXPECT_EQ(some.skipped.counts(), all.skipped.counts());
  EXPECT_EQ(some.skipped.Count("non-numeric field"), 1u);
  EXPECT_EQ(some.skipped.Count("non-finite field"), 1u);
  EXPECT_EQ(some.skipped.Count("wrong field count"), 1u);
  ASSERT_EQ(table.size(), 21u);
  EXPECT_EQ(table.record_time_ns, all.tables[0].record_time_ns);
  EXPECT_EQ(ColumnNamed(table, "ax").numbers, ColumnNamed(all.tables[0], "ax").numbers);
  EXPECT_EQ(ColumnNamed(table, "VNYMR").texts, ColumnNamed(all.tables[0], "VNYMR").texts);
  ASSERT_EQ(some.warnings.size(), all.warnings.size());
  for (std::size_t i = 0; i < some.warnings.size(); ++i) {
    EXPECT_EQ(some.warnings[i].message, all.warnings[i].message);
  }
  bool mismatch = false;
  for (const Warning& w : some.warnings) {
    mismatch |= w.code == "csv-tuple-mismatch" && w.message.find("(line 23)") != std::string::npos;
  }
  EXPECT_TRUE(mismatch);
  // A selection of the wrong length is an error naming the file.
  options.select_columns = [](const std::vector<CsvColumnSketch>&) {
    return std::vector<bool>{true};
  };
  EXPECT_NE(ErrorOf([&] { Read(text, options); }).find("test.csv: the column selection gave 1"),
            std::string::npos);
}

// A block of NUL bytes past the first 64 KiB (a damaged copy: the sniffing rejects binary data
// only at the start) that begins inside one row's quoted sentence and ends inside a later row's
// has the field count of one row: the rows it swallowed used to vanish without a count.
TEST(Csv, RowWithNulBytesIsSkippedAndCounted) {
  std::string text = "Time,ax,sentence,az\n";
  std::vector<std::size_t> sentence_at;
  for (int i = 0; i < 2000; ++i) {
    text += std::to_string(1678937272 + i) + ".5,0.1,";
    sentence_at.push_back(text.size() + 10);
    text += "\"$VNYMR,+016.479,-001.114,+000.478,+00.2516,-00.0387,+00.4921*62\",-9.8\n";
  }
  ASSERT_GT(sentence_at[1500], std::size_t{1} << 16);
  for (std::size_t i = sentence_at[1500]; i < sentence_at[1504]; ++i) text[i] = '\0';
  const LogContents contents = Read(text);
  EXPECT_EQ(contents.tables[0].size(), 1995u);
  EXPECT_EQ(contents.skipped.Count("NUL bytes (damaged data)"), 1u);
  ASSERT_FALSE(contents.warnings.empty());
  EXPECT_NE(contents.warnings.back().message.find("1 NUL bytes (damaged data) (line 1502)"),
            std::string::npos)
      << contents.warnings.back().message;
}

TEST(Csv, UnterminatedQuoteLosesOnlyItsLine) {
  const LogContents contents = Read("Time,ax,name\n1,0.1,a\n2,0.2,\"open\n3,0.3,c\n4,0.4,d\n");
  const MessageTable& table = contents.tables[0];
  ASSERT_EQ(table.size(), 3u);
  EXPECT_EQ(ColumnNamed(table, "name").texts[1], "c");
  EXPECT_EQ(contents.skipped.Count("unterminated quote"), 1u);
  EXPECT_NE(contents.warnings.back().message.find("unterminated quote (line 3)"), std::string::npos)
      << contents.warnings.back().message;
}

TEST(Csv, LineNumbersCountNewlinesInsideQuotes) {
  const std::string text =
      "Time,s,v\n"
      "1,\"a\r\nb\",1\n"  // lines 2-3
      "2,\"c\r\nd\",x\n"  // lines 4-5: bad
      "3,e,3\n";
  const LogContents contents = Read(text);
  ASSERT_EQ(contents.tables[0].size(), 2u);
  EXPECT_NE(contents.warnings.back().message.find("(line 4)"), std::string::npos)
      << contents.warnings.back().message;
}

TEST(Csv, FileLevelProblemsThrowWithFileAndPosition) {
  EXPECT_NE(ErrorOf([] { Read(""); }).find("test.csv: empty file"), std::string::npos);
  EXPECT_NE(ErrorOf([] { Read(" \r\n\n  \n"); }).find("test.csv: empty file"), std::string::npos);
  EXPECT_NE(
      ErrorOf([] { Read("Time,ax,ay\n"); }).find("test.csv: line 2: no data rows after the header"),
      std::string::npos);
  EXPECT_NE(
      ErrorOf([] { Read("Time,ax,ay"); }).find("test.csv: line 2: no data rows after the header"),
      std::string::npos);
  const std::string bag("#ROSBAG V2.0\nE\x00\x00\x00\x20\x01", 19);
  EXPECT_NE(ErrorOf([&] { Read(bag); }).find("test.csv: at byte 14: binary data (byte 0x00)"),
            std::string::npos)
      << ErrorOf([&] { Read(bag); });
  EXPECT_NE(
      ErrorOf([] { Read("Time,ax\nx,1\ny,2\n"); }).find("test.csv: line 2: no valid data rows"),
      std::string::npos);
  EXPECT_NE(ErrorOf([] { ReadCsvFile("/nonexistent/x.csv"); }).find("/nonexistent/x.csv"),
            std::string::npos);
}

TEST(Csv, LooksLikeCsv) {
  EXPECT_TRUE(LooksLikeCsv("Time,ax\n1,2\n"));
  EXPECT_FALSE(LooksLikeCsv(std::string("#ROSBAG V2.0\nE\x00\x00", 16)));
  EXPECT_FALSE(LooksLikeCsv("just text\n"));
  EXPECT_FALSE(LooksLikeCsv(""));
}

// A table with every kind of value the writer must round-trip exactly.
MessageTable RoundTripTable(std::size_t rows, unsigned seed) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> uniform(-1e3, 1e3);
  MessageTable table;
  table.topic = "imu";
  Column a{"imu.angular_velocity.z", Column::Kind::kNumber, {}, {}};
  Column secs{"header.stamp.secs", Column::Kind::kNumber, {}, {}};
  Column nsecs{"header.stamp.nsecs", Column::Kind::kNumber, {}, {}};
  Column cov{"imu.orientation_covariance[0]", Column::Kind::kNumber, {}, {}};
  Column text{"VNYMR", Column::Kind::kText, {}, {}};
  const double specials[] = {0.1, 1e-300, 5e-324, 1.7976931348623157e308, -0.0, 1.0 / 3.0, kNaN};
  for (std::size_t i = 0; i < rows; ++i) {
    table.record_time_ns.push_back(1678937272738054300LL + static_cast<TimeNs>(i) * 25000001);
    a.numbers.push_back(i < 7 ? specials[i] : uniform(rng) * std::pow(10.0, (i % 40) - 20.0));
    secs.numbers.push_back(1678937272.0 + static_cast<double>(i / 40));
    nsecs.numbers.push_back(static_cast<double>((i % 40) * 25000000 + 7));
    cov.numbers.push_back(uniform(rng));
    text.texts.push_back(i % 3 == 0   ? std::string(kVnymr) + "\r\n"
                         : i % 3 == 1 ? "say \"hi\", ok"
                                      : "");
  }
  table.columns = {a, secs, nsecs, cov, text};
  return table;
}

void ExpectSameNumbers(const std::vector<double>& expected, const std::vector<double>& actual) {
  ASSERT_EQ(expected.size(), actual.size());
  for (std::size_t i = 0; i < expected.size(); ++i) {
    if (std::isnan(expected[i])) {
      EXPECT_TRUE(std::isnan(actual[i])) << i;
    } else {
      EXPECT_EQ(expected[i], actual[i]) << i;  // bit-exact (to_chars shortest round trip)
      EXPECT_EQ(std::signbit(expected[i]), std::signbit(actual[i])) << i;
    }
  }
}

TEST(CsvWriter, BagpyRoundTripIsExact) {
  const MessageTable table = RoundTripTable(200, 7);
  const std::string text = WriteCsv(table);
  EXPECT_EQ(text.substr(0, text.find('\n')),
            "Time,imu.angular_velocity.z,header.stamp.secs,header.stamp.nsecs,"
            "imu.orientation_covariance[0],VNYMR");
  const LogContents back = Read(text);
  EXPECT_EQ(back.format, "bagpy-csv");
  const MessageTable& t = back.tables[0];
  EXPECT_EQ(t.record_time_ns, table.record_time_ns);
  ASSERT_EQ(t.columns.size(), table.columns.size());
  for (std::size_t c = 0; c < 4; ++c) {
    EXPECT_EQ(t.columns[c].name, table.columns[c].name);
    ExpectSameNumbers(table.columns[c].numbers, t.columns[c].numbers);
  }
  EXPECT_EQ(t.columns[4].texts, table.columns[4].texts);
  EXPECT_EQ(back.skipped.Total(), 0u);
}

TEST(CsvWriter, WholeNumbersAreWrittenAsIntegersAndReadBackExactly) {
  // GIVEN whole numbers (stamps, sequence numbers), -0, the edge of the exact integers and others
  MessageTable table;
  table.topic = "imu";
  Column n{"header.stamp.nsecs", Column::Kind::kNumber, {}, {}};
  n.numbers = {25000000.0, -0.0, 9007199254740991.0, -12.0, 1e300, 0.5, 9007199254740994.0};
  for (std::size_t i = 0; i < n.numbers.size(); ++i) {
    table.record_time_ns.push_back(1678937272000000000LL + static_cast<TimeNs>(i) * 25000000);
  }
  table.columns = {n};
  // WHEN written as bagpy CSV
  const std::string text = WriteCsv(table);
  // THEN whole numbers below 2^53 are integers, the others the shortest round trip
  for (const char* field :
       {",25000000\n", ",-0\n", ",9007199254740991\n", ",-12\n", ",1e+300\n", ",0.5\n"}) {
    EXPECT_NE(text.find(field), std::string::npos) << field << "\n" << text;
  }
  EXPECT_EQ(text.find("2.5e+07"), std::string::npos);
  // AND they read back bit for bit
  ExpectSameNumbers(n.numbers, Read(text).tables[0].columns[0].numbers);
}

TEST(CsvWriter, RostopicRoundTripIsExact) {
  const MessageTable table = RoundTripTable(120, 8);
  const std::string text = WriteCsv(table, {CsvStyle::kRostopic, "\n"});
  EXPECT_EQ(text.substr(0, text.find('\n')),
            "%time,field.imu.angular_velocity.z,field.header.stamp,"
            "field.imu.orientation_covariance0,field.VNYMR");
  const LogContents back = Read(text);
  EXPECT_EQ(back.format, "rostopic-csv");
  const MessageTable& t = back.tables[0];
  EXPECT_EQ(t.record_time_ns, table.record_time_ns);
  for (const Column& column : table.columns) {
    const Column& read = ColumnNamed(t, column.name);
    if (column.kind == Column::Kind::kNumber) {
      ExpectSameNumbers(column.numbers, read.numbers);
    } else {
      EXPECT_EQ(read.texts, column.texts);
    }
  }
}

TEST(CsvWriter, HeaderlessRoundTripKeepsValuesUnderColNames) {
  MessageTable table = RoundTripTable(50, 9);
  table.columns.erase(table.columns.begin());  // col1 must be numeric from the first row on
  const std::string text = WriteCsv(table, {CsvStyle::kHeaderless, "\r\n"});
  const LogContents back = Read(text);
  const MessageTable& t = back.tables[0];
  ASSERT_EQ(t.size(), 50u);
  ASSERT_EQ(t.columns.size(), 5u);
  // col0 is the record time in seconds (a double: microsecond precision).
  for (std::size_t i = 0; i < 50; ++i) {
    EXPECT_NEAR(t.columns[0].numbers[i], NanosToSeconds(table.record_time_ns[i]), 1e-6);
  }
  ExpectSameNumbers(table.columns[0].numbers, t.columns[1].numbers);
  ExpectSameNumbers(table.columns[2].numbers, t.columns[3].numbers);
  EXPECT_EQ(t.columns[4].texts, table.columns[3].texts);
}

TEST(CsvWriter, FormatSecondsExact) {
  EXPECT_EQ(FormatSecondsExact(1678937272738054300LL), "1678937272.7380543");
  EXPECT_EQ(FormatSecondsExact(5 * kNanosPerSecond), "5");
  EXPECT_EQ(FormatSecondsExact(-1500000000LL), "-1.5");
  EXPECT_EQ(FormatSecondsExact(1), "0.000000001");
}

TEST(CsvWriter, MismatchedColumnLengthsThrow) {
  MessageTable table = RoundTripTable(5, 1);
  table.columns[1].numbers.pop_back();
  EXPECT_NE(ErrorOf([&] { WriteCsv(table); }).find("header.stamp.secs"), std::string::npos);
}

TEST(Csv, TwoThreadsGiveTheSameResultAsOne) {
  // A 3+ MB file with quoted CR/LF in every row, one stray quote in an unquoted field before
  // the middle (which fools the quote parity, so the reader must detect it and fall back), and
  // bad rows in both halves.
  std::string text = "Time,ax,note,VNYMR\n";
  for (int i = 0; i < 24000; ++i) {
    text += FormatSecondsExact(1678937272000000000LL + i * 25000000LL) + "," +
            std::to_string(i * 0.001) + ",";
    text += i == 5000 ? "ab\"c" : (i % 997 == 0 ? "x" : "n");
    text += ",\"" + std::string(kVnymr) + "\r\n\"\n";
    if (i % 5003 == 0) text += "bad,row\n";
  }
  for (const bool stray : {true, false}) {
    std::string input = text;
    if (!stray) input.replace(input.find("ab\"c"), 4, "abxc");
    CsvReadOptions one;
    one.threads = 1;
    CsvReadOptions two;
    two.threads = 2;
    const LogContents a = Read(input, one);
    const LogContents b = Read(input, two);
    ASSERT_EQ(a.tables[0].size(), 24000u);
    EXPECT_EQ(a.tables[0].record_time_ns, b.tables[0].record_time_ns);
    EXPECT_EQ(ColumnNamed(a.tables[0], "ax").numbers, ColumnNamed(b.tables[0], "ax").numbers);
    EXPECT_EQ(ColumnNamed(a.tables[0], "note").texts, ColumnNamed(b.tables[0], "note").texts);
    EXPECT_EQ(ColumnNamed(a.tables[0], "VNYMR").texts, ColumnNamed(b.tables[0], "VNYMR").texts);
    EXPECT_EQ(a.skipped.counts(), b.skipped.counts());
    EXPECT_EQ(a.skipped.Count("wrong field count"), 5u);
    ASSERT_FALSE(b.warnings.empty());
    EXPECT_EQ(a.warnings.back().message, b.warnings.back().message);
  }
}

}  // namespace
}  // namespace nav
