#include "nav/io/ros1/ros1_bag.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <functional>
#include <random>
#include <string>
#include <vector>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "common/test_support.h"
#include "nav/core/error.h"
#include "nav/io/archives/zip_archive.h"
#include "nav/io/codecs/ros_standard_types.h"
#include "nav/io/file_bytes.h"
#include "nav/io/ros1/ros1_bag_writer.h"

namespace nav {
namespace {

using ::testing::HasSubstr;

constexpr TimeNs kStart = 1679683297273661600;

using testing::ErrorOf;

void SetNumbers(MessageTable& table, const std::string& name, std::vector<double> values) {
  table.GetOrAdd(name, Column::Kind::kNumber).numbers = std::move(values);
}

// A lab4_driver/Vectornav table at 40 Hz with varying values in every kind of column.
MessageTable ImuTable(std::size_t rows, bool with_definition) {
  MessageTable table;
  table.topic = "/imu";
  table.message_type = "lab4_driver/Vectornav";
  if (with_definition) {
    table.message_definition = Ros1KnownTypes().Ros1FullDefinition(table.message_type);
  }
  std::vector<double> seq, secs, nsecs, ax, gz, mx, cov;
  std::vector<std::string> raw, frame;
  for (std::size_t i = 0; i < rows; ++i) {
    const TimeNs stamp = kStart + static_cast<TimeNs>(i) * 25'000'000;
    table.record_time_ns.push_back(stamp + 7'000'000 + static_cast<TimeNs>(i % 3) * 1'000'000);
    seq.push_back(static_cast<double>(i));
    secs.push_back(static_cast<double>(stamp / kNanosPerSecond));
    nsecs.push_back(static_cast<double>(stamp % kNanosPerSecond));
    ax.push_back(0.01 * static_cast<double>(i) - 9.81);
    gz.push_back(std::sin(0.1 * static_cast<double>(i)));
    mx.push_back(0.25 + 1e-3 * static_cast<double>(i % 17));
    cov.push_back(i % 2 == 0 ? -1.0 : 0.0);
    raw.push_back(
        "b'$VNYMR,-151.973,+006.595,+001.603,-00.4964,+00.2472,+00.5133,+01.110,-00.274," +
        std::to_string(i) + "*6B\\r\\n'");
    frame.push_back("imu1_frame");
  }
  SetNumbers(table, "header.seq", seq);
  SetNumbers(table, "header.stamp.secs", secs);
  SetNumbers(table, "header.stamp.nsecs", nsecs);
  table.GetOrAdd("header.frame_id", Column::Kind::kText).texts = frame;
  SetNumbers(table, "imu.linear_acceleration.z", ax);
  SetNumbers(table, "imu.angular_velocity.z", gz);
  SetNumbers(table, "imu.orientation_covariance[0]", cov);
  SetNumbers(table, "mag_field.magnetic_field.x", mx);
  table.GetOrAdd("VNYMR", Column::Kind::kText).texts = raw;
  return table;
}

MessageTable GpsTable(std::size_t rows) {
  MessageTable table;
  table.topic = "/gps";
  table.message_type = "lab4_driver/gps_msg";
  std::vector<double> lat, lon, zone, secs;
  std::vector<std::string> letter;
  for (std::size_t i = 0; i < rows; ++i) {
    table.record_time_ns.push_back(kStart + static_cast<TimeNs>(i) * kNanosPerSecond + 39'000'000);
    lat.push_back(42.33694 + 1e-6 * static_cast<double>(i));
    lon.push_back(-71.089835 - 1e-6 * static_cast<double>(i));
    zone.push_back(19);
    secs.push_back(67297.0 + static_cast<double>(i));
    letter.push_back("T");
  }
  SetNumbers(table, "Latitude", lat);
  SetNumbers(table, "Longitude", lon);
  SetNumbers(table, "Zone", zone);
  SetNumbers(table, "Header.stamp.secs", secs);
  table.GetOrAdd("Letter", Column::Kind::kText).texts = letter;
  return table;
}

const MessageTable* FindTable(const LogContents& contents, const std::string& topic) {
  for (const MessageTable& table : contents.tables) {
    if (table.topic == topic) return &table;
  }
  return nullptr;
}

bool HasWarning(const LogContents& contents, const std::string& code, const std::string& text) {
  return std::any_of(contents.warnings.begin(), contents.warnings.end(), [&](const Warning& w) {
    return w.code == code && w.message.find(text) != std::string::npos;
  });
}

std::string Warnings(const LogContents& contents) {
  std::string all;
  for (const Warning& warning : contents.warnings) {
    all += warning.code + ": " + warning.message + "\n";
  }
  for (const auto& [kind, count] : contents.skipped.counts()) {
    all += "skipped " + kind + ": " + std::to_string(count) + "\n";
  }
  return all;
}

// Expects the first `rows` rows of `read` to equal the written table in every written column;
// the columns the writer did not have hold zero / "".
void ExpectRowsEqual(const MessageTable& written, const MessageTable& read, std::size_t rows) {
  ASSERT_GE(read.size(), rows);
  ASSERT_GE(written.size(), rows);
  for (std::size_t row = 0; row < rows; ++row) {
    ASSERT_EQ(read.record_time_ns[row], written.record_time_ns[row]) << "row " << row;
  }
  for (const Column& column : written.columns) {
    const Column* other = read.Find(column.name);
    ASSERT_NE(other, nullptr) << column.name;
    ASSERT_EQ(other->kind, column.kind) << column.name;
    for (std::size_t row = 0; row < rows; ++row) {
      if (column.kind == Column::Kind::kNumber) {
        ASSERT_EQ(other->numbers[row], column.numbers[row]) << column.name << " row " << row;
      } else {
        ASSERT_EQ(other->texts[row], column.texts[row]) << column.name << " row " << row;
      }
    }
  }
  for (const Column& column : read.columns) {
    if (written.Find(column.name) != nullptr) continue;
    for (std::size_t row = 0; row < rows; ++row) {
      if (column.kind == Column::Kind::kNumber) {
        ASSERT_EQ(column.numbers[row], 0.0) << column.name;
      } else {
        ASSERT_EQ(column.texts[row], "") << column.name;
      }
    }
  }
}

LogContents Read(const std::string& bytes) { return ReadRos1Bag({"test.bag", bytes}); }

std::uint64_t IndexPos(const std::string& bag) {
  const std::size_t at = bag.find("index_pos=");
  std::uint64_t value = 0;
  std::memcpy(&value, bag.data() + at + 10, 8);
  return value;
}

// Offset of the n-th chunk record (0-based) in a bag nav wrote.
std::size_t ChunkRecord(const std::string& bag, int n) {
  std::size_t at = 0;
  for (int i = 0; i <= n; ++i) at = bag.find("compression=", at + 1);
  return at - 8;  // header_len, then the first field's length
}

std::size_t ChunkData(const std::string& bag, std::size_t record) {
  std::uint32_t header_length = 0;
  std::memcpy(&header_length, bag.data() + record, 4);
  return record + 4 + header_length + 4;
}

class Ros1BagCompressionTest : public ::testing::TestWithParam<Ros1Compression> {};

TEST_P(Ros1BagCompressionTest, WriteThenReadGivesTheSameTables) {
  const std::vector<MessageTable> tables = {ImuTable(400, true), GpsTable(11)};
  Ros1BagWriteOptions options;
  options.compression = GetParam();
  options.chunk_size = 16 * 1024;
  const std::string bag = WriteRos1Bag(tables, options);
  const LogContents contents = Read(bag);
  EXPECT_EQ(contents.format, "ros1-bag");
  EXPECT_TRUE(contents.warnings.empty()) << Warnings(contents);
  EXPECT_EQ(contents.skipped.Total(), 0u);
  ASSERT_EQ(contents.tables.size(), 2u);
  const MessageTable* imu = FindTable(contents, "/imu");
  const MessageTable* gps = FindTable(contents, "/gps");
  ASSERT_NE(imu, nullptr);
  ASSERT_NE(gps, nullptr);
  EXPECT_EQ(imu->message_type, "lab4_driver/Vectornav");
  EXPECT_EQ(gps->message_type, "lab4_driver/gps_msg");
  EXPECT_EQ(imu->message_definition, tables[0].message_definition);
  EXPECT_THAT(gps->message_definition, HasSubstr("MSG: std_msgs/Header"));
  EXPECT_EQ(imu->source_file, "test.bag");
  EXPECT_EQ(imu->size(), 400u);
  EXPECT_EQ(gps->size(), 11u);
  ExpectRowsEqual(tables[0], *imu, 400);
  ExpectRowsEqual(tables[1], *gps, 11);
  // Every field of the type has its column, named as message_table.h says.
  EXPECT_NE(imu->Find("imu.header.stamp.nsecs"), nullptr);
  EXPECT_NE(imu->Find("imu.linear_acceleration_covariance[8]"), nullptr);
  EXPECT_NE(imu->Find("mag_field.magnetic_field_covariance[0]"), nullptr);
  // header 4, imu (header 4, orientation 4 + 9, angular 3 + 9, linear 3 + 9), mag (4, 3 + 9), raw.
  EXPECT_EQ(imu->columns.size(), 4u + (4 + 13 + 12 + 12) + (4 + 12) + 1);
  // Several chunks: the chunk size is honoured.
  if (GetParam() == Ros1Compression::kNone) {
    EXPECT_GT(bag.size() / (16 * 1024), 10u);
  }
}

INSTANTIATE_TEST_SUITE_P(AllCompressions, Ros1BagCompressionTest,
                         ::testing::Values(Ros1Compression::kNone, Ros1Compression::kBz2,
                                           Ros1Compression::kLz4));

TEST(Ros1BagTest, WriterLayoutIsRosbags) {
  const std::string bag = WriteRos1Bag({ImuTable(10, false), GpsTable(1)});
  // The bag header record's header and padding add up to 4096 bytes: the first chunk is at 4117.
  EXPECT_EQ(ChunkRecord(bag, 0), 13u + 4 + 4096 + 4);
  // The index starts with the connection records.
  const std::uint64_t index_pos = IndexPos(bag);
  EXPECT_EQ(bag.find("op=\x07", index_pos), index_pos + 8);  // header_len, field_len, "op="
}

TEST(Ros1BagTest, EmptyBagHasNoTables) {
  const LogContents contents = Read(WriteRos1Bag({}));
  EXPECT_TRUE(contents.tables.empty());
  EXPECT_TRUE(contents.warnings.empty()) << Warnings(contents);
  MessageTable no_rows = ImuTable(0, false);
  const LogContents one = Read(WriteRos1Bag({no_rows}));
  ASSERT_EQ(one.tables.size(), 1u);  // the connection exists, with no messages
  EXPECT_EQ(one.tables[0].size(), 0u);
  EXPECT_EQ(one.tables[0].message_type, "lab4_driver/Vectornav");
}

TEST(Ros1BagTest, WriterNeedsRecordTimesAndAType) {
  MessageTable table = ImuTable(3, false);
  table.record_time_ns.clear();
  EXPECT_THAT(ErrorOf([&] { WriteRos1Bag({table}); }),
              HasSubstr("needs one record time per message"));
  table = ImuTable(3, false);
  table.message_type = "lab4_driver/Unknown";
  EXPECT_THAT(ErrorOf([&] { WriteRos1Bag({table}); }),
              HasSubstr("lab4_driver/Unknown is not defined"));
}

TEST(Ros1BagTest, BagWithItsIndexCutOffIsScanned) {
  const std::vector<MessageTable> tables = {ImuTable(300, false), GpsTable(8)};
  for (Ros1Compression compression :
       {Ros1Compression::kNone, Ros1Compression::kBz2, Ros1Compression::kLz4}) {
    Ros1BagWriteOptions options;
    options.compression = compression;
    options.chunk_size = 8 * 1024;
    const std::string bag = WriteRos1Bag(tables, options);
    const LogContents contents = Read(bag.substr(0, IndexPos(bag)));
    EXPECT_TRUE(HasWarning(contents, "ros1-index-missing", "index missing (index_pos"))
        << Warnings(contents);
    EXPECT_TRUE(HasWarning(contents, "ros1-index-missing", "scanned"));
    EXPECT_EQ(contents.skipped.Total(), 0u);
    ExpectRowsEqual(tables[0], *FindTable(contents, "/imu"), 300);
    ExpectRowsEqual(tables[1], *FindTable(contents, "/gps"), 8);
  }
}

TEST(Ros1BagTest, BagWithIndexPosZeroIsScanned) {
  const std::vector<MessageTable> tables = {ImuTable(100, false)};
  Ros1BagWriteOptions options;
  options.chunk_size = 4096;
  std::string bag = WriteRos1Bag(tables, options);
  std::memset(bag.data() + bag.find("index_pos=") + 10, 0, 8);
  const LogContents contents = Read(bag);
  EXPECT_TRUE(HasWarning(contents, "ros1-index-missing", "index_pos is 0")) << Warnings(contents);
  EXPECT_EQ(FindTable(contents, "/imu")->size(), 100u);
  EXPECT_EQ(contents.skipped.Total(), 0u);
}

TEST(Ros1BagTest, CorruptIndexFallsBackToScanning) {
  std::string bag = WriteRos1Bag({ImuTable(100, false)}, {Ros1Compression::kNone, 4096});
  const std::uint64_t index_pos = IndexPos(bag);
  bag[index_pos] = '\xff';  // the first index record's header length
  bag[index_pos + 1] = '\xff';
  const LogContents contents = Read(bag);
  EXPECT_TRUE(HasWarning(contents, "ros1-index-missing", "index corrupt at byte"))
      << Warnings(contents);
  EXPECT_EQ(FindTable(contents, "/imu")->size(), 100u);
}

TEST(Ros1BagTest, TruncatedBagKeepsEveryMessageBeforeTheCut) {
  const std::vector<MessageTable> tables = {ImuTable(600, false), GpsTable(15)};
  for (Ros1Compression compression :
       {Ros1Compression::kNone, Ros1Compression::kBz2, Ros1Compression::kLz4}) {
    const std::string bag = WriteRos1Bag(tables, {compression, 8 * 1024});
    const std::uint64_t index_pos = IndexPos(bag);
    std::size_t previous_rows = 0;
    for (double fraction : {0.0, 0.05, 0.33, 0.5, 0.77, 0.999}) {
      const std::size_t cut =
          4200 + static_cast<std::size_t>(fraction * static_cast<double>(index_pos - 4200));
      SCOPED_TRACE("compression " + std::to_string(static_cast<int>(compression)) +
                   ", cut at byte " + std::to_string(cut));
      LogContents contents;
      ASSERT_NO_THROW(contents = Read(bag.substr(0, cut)));
      EXPECT_TRUE(HasWarning(contents, "ros1-index-missing", "past the end"));
      const MessageTable* imu = FindTable(contents, "/imu");
      const std::size_t rows = imu == nullptr ? 0 : imu->size();
      if (imu != nullptr) ExpectRowsEqual(tables[0], *imu, rows);
      EXPECT_GE(rows, previous_rows);  // a longer file keeps at least as much
      previous_rows = rows;
      EXPECT_LE(rows, 600u);
      // The broken tail is counted and explained.
      EXPECT_EQ(contents.skipped.Count("truncated chunk") +
                    contents.skipped.Count("truncated index record") +
                    contents.skipped.Count("truncated record"),
                1u)
          << Warnings(contents);
      if (contents.skipped.Count("truncated chunk") == 1 && rows > 0 &&
          compression == Ros1Compression::kNone) {
        EXPECT_TRUE(HasWarning(contents, "ros1-truncated", "messages by their mean size"))
            << Warnings(contents);
      }
    }
    if (compression == Ros1Compression::kNone) {
      // Uncompressed: every message record wholly before the cut survives, even in a cut chunk.
      const std::size_t cut = static_cast<std::size_t>(0.5 * static_cast<double>(index_pos));
      const LogContents contents = Read(bag.substr(0, cut));
      const std::size_t imu = FindTable(contents, "/imu")->size();
      std::size_t complete_messages = 0;
      // The raw string is the last field of a Vectornav message: its end marks the record's end.
      for (std::size_t at = bag.find("*6B\\r\\n'"); at != std::string::npos && at + 8 <= cut;
           at = bag.find("*6B\\r\\n'", at + 1)) {
        ++complete_messages;
      }
      EXPECT_EQ(imu, complete_messages);
      EXPECT_EQ(contents.skipped.Count("truncated message record"), 1u) << Warnings(contents);
    }
  }
}

TEST(Ros1BagTest, CorruptChunkWithIndexLosesOnlyThatChunk) {
  const MessageTable imu_table = ImuTable(500, false);
  for (Ros1Compression compression :
       {Ros1Compression::kNone, Ros1Compression::kBz2, Ros1Compression::kLz4}) {
    SCOPED_TRACE(static_cast<int>(compression));
    std::string bag = WriteRos1Bag({imu_table}, {compression, 8 * 1024});
    const std::size_t data = ChunkData(bag, ChunkRecord(bag, 2));
    for (std::size_t i = 0; i < 16; ++i) bag[data + i] = '\x7f';
    const LogContents contents = Read(bag);
    EXPECT_FALSE(HasWarning(contents, "ros1-index-missing", "")) << Warnings(contents);
    const MessageTable* imu = FindTable(contents, "/imu");
    ASSERT_NE(imu, nullptr);
    const std::uint64_t lost = contents.skipped.Count("message lost in a damaged chunk");
    EXPECT_GT(lost, 0u) << Warnings(contents);
    // Every message is kept or counted as lost, never dropped silently.
    EXPECT_EQ(imu->size() + lost, 500u);
    EXPECT_GE(
        contents.skipped.Count("corrupt chunk") + contents.skipped.Count("bad record in chunk"),
        1u);
    // The messages before and after the damaged chunk are intact.
    ExpectRowsEqual(imu_table, *imu, 20);
    EXPECT_EQ(imu->record_time_ns.back(), imu_table.record_time_ns.back());
    EXPECT_EQ(imu->Find("VNYMR")->texts.back(), imu_table.Find("VNYMR")->texts.back());
  }
}

TEST(Ros1BagTest, ScanResumesAfterAGarbledChunkHeader) {
  const MessageTable imu_table = ImuTable(500, false);
  std::string bag = WriteRos1Bag({imu_table}, {Ros1Compression::kLz4, 8 * 1024});
  bag.resize(IndexPos(bag));  // no index
  const std::size_t record = ChunkRecord(bag, 2);
  for (std::size_t i = 0; i < 8; ++i) bag[record + i] = '\xee';
  const LogContents contents = Read(bag);
  EXPECT_TRUE(HasWarning(contents, "ros1-bad-record", "resumed at the chunk at byte"))
      << Warnings(contents);
  EXPECT_EQ(contents.skipped.Count("bad record"), 1u);
  const MessageTable* imu = FindTable(contents, "/imu");
  ASSERT_NE(imu, nullptr);
  EXPECT_LT(imu->size(), 500u);
  EXPECT_GT(imu->size(), 400u);
  EXPECT_EQ(imu->record_time_ns.back(), imu_table.record_time_ns.back());
}

TEST(Ros1BagTest, AbsurdLengthsAreErrorsNotAllocations) {
  const MessageTable imu_table = ImuTable(50, false);
  std::string bag = WriteRos1Bag({imu_table}, {Ros1Compression::kNone, 1 << 20});
  // A string length inside a message: the message is skipped with the reason.
  const std::size_t vnymr = bag.find("b'$VNYMR");
  const std::uint32_t huge = 0xfffffff0u;
  std::memcpy(bag.data() + vnymr - 4, &huge, 4);
  LogContents contents = Read(bag);
  EXPECT_EQ(contents.skipped.Count("message not matching its definition"), 1u);
  EXPECT_TRUE(HasWarning(contents, "ros1-bad-message",
                         "(first: the message of record time 1679683297.280661600 s: string field "
                         "VNYMR at byte"))
      << Warnings(contents);
  EXPECT_TRUE(HasWarning(contents, "ros1-bad-message", "claims 4294967280 bytes"));
  EXPECT_EQ(FindTable(contents, "/imu")->size(), 49u);
  // A chunk's data length: the chunk is corrupt; the reader does not follow it.
  bag = WriteRos1Bag({imu_table}, {Ros1Compression::kNone, 4096});
  const std::size_t record = ChunkRecord(bag, 1);
  std::uint32_t header_length = 0;
  std::memcpy(&header_length, bag.data() + record, 4);
  std::memcpy(bag.data() + record + 4 + header_length, &huge, 4);
  contents = Read(bag);
  EXPECT_EQ(contents.skipped.Count("corrupt chunk"), 1u) << Warnings(contents);
  EXPECT_GT(contents.skipped.Count("message lost in a damaged chunk"), 0u);
  EXPECT_EQ(FindTable(contents, "/imu")->size() +
                contents.skipped.Count("message lost in a damaged chunk"),
            50u);
  // A chunk's uncompressed size field over the limit.
  bag = WriteRos1Bag({imu_table}, {Ros1Compression::kLz4, 4096});
  const std::size_t size_field = bag.find("size=", ChunkRecord(bag, 0)) + 5;
  std::memcpy(bag.data() + size_field, &huge, 4);
  contents = Read(bag);
  EXPECT_TRUE(HasWarning(contents, "ros1-corrupt-chunk", "over the 1 GiB limit"))
      << Warnings(contents);
}

TEST(Ros1BagTest, FileLevelProblemsThrowWithTheOffset) {
  EXPECT_EQ(ErrorOf([] { Read(""); }),
            "test.bag: at byte 0: empty file, expected a ROS1 bag (\"#ROSBAG V2.0\")");
  EXPECT_EQ(ErrorOf([] { Read("time,lat,lon\n1,2,3\n"); }),
            "test.bag: at byte 0: not a ROS1 bag: expected \"#ROSBAG V2.0\" at the start");
  EXPECT_THAT(ErrorOf([] { Read("#ROSBAG V1.2\nxxxxxxxx"); }),
              HasSubstr("at byte 0: bag version '1.2' is not supported"));
  const std::string bag = WriteRos1Bag({ImuTable(5, false)});
  EXPECT_THAT(ErrorOf([&] { Read(bag.substr(0, 13)); }),
              HasSubstr("at byte 13: file ends after the magic line"));
  EXPECT_THAT(ErrorOf([&] { Read(bag.substr(0, 100)); }),
              HasSubstr("at byte 13: bag header record cut off"));
  std::string bad = bag;
  bad[13 + 4 + 4 + 9] = '\x01';  // the header's first field "index_pos=" loses its '='
  EXPECT_THAT(ErrorOf([&] { Read(bad); }), HasSubstr("at byte 13: bad bag header record"));
  EXPECT_TRUE(LooksLikeRos1Bag(bag));
  EXPECT_FALSE(LooksLikeRos1Bag("PK\x03\x04"));
}

TEST(Ros1BagTest, ConnectionWithAnIncompleteDefinitionIsReportedAndSkipped) {
  std::string bag = WriteRos1Bag({ImuTable(10, false), GpsTable(2)});
  // Rename the dependency section so sensor_msgs/Imu is undefined in the /imu connection.
  for (std::size_t at = bag.find("MSG: sensor_msgs/Imu"); at != std::string::npos;
       at = bag.find("MSG: sensor_msgs/Imu", at + 1)) {
    bag.replace(at, 20, "MSG: sensor_msgs/Imv");
  }
  const LogContents contents = Read(bag);
  EXPECT_TRUE(HasWarning(contents, "ros1-undecodable-connection", "sensor_msgs/Imu is not defined"))
      << Warnings(contents);
  EXPECT_EQ(contents.skipped.Count("message of undecodable connection"), 10u);
  EXPECT_EQ(FindTable(contents, "/gps")->size(), 2u);
}

TEST(Ros1BagTest, MissingDefinitionsComeFromMsgPaths) {
  std::string bag = WriteRos1Bag({GpsTable(3)});
  for (std::size_t at = bag.find("MSG: std_msgs/Header"); at != std::string::npos;
       at = bag.find("MSG: std_msgs/Header", at + 1)) {
    bag.replace(at, 20, "MSG: std_msgs/Headex");
  }
  EXPECT_TRUE(HasWarning(Read(bag), "ros1-undecodable-connection", "std_msgs/Header"));
  const std::string dir = testing::ScratchDir("Ros1BagTest.MissingDefinitionsComeFromMsgPaths");
  std::filesystem::create_directories(dir + "/std_msgs/msg");
  std::ofstream(dir + "/std_msgs/msg/Header.msg") << "uint32 seq\ntime stamp\nstring frame_id\n";
  Ros1BagReadOptions options;
  options.msg_paths = {dir};
  const LogContents contents = ReadRos1Bag({"test.bag", bag}, options);
  EXPECT_FALSE(HasWarning(contents, "ros1-undecodable-connection", "")) << Warnings(contents);
  EXPECT_EQ(FindTable(contents, "/gps")->size(), 3u);
}

TEST(Ros1BagTest, ConnectionsOfOneTopicAreMergedInTimeOrder) {
  MessageTable first = ImuTable(20, false);
  MessageTable second = ImuTable(20, false);
  for (TimeNs& t : second.record_time_ns) t += 100 * kNanosPerSecond;
  const LogContents contents = Read(WriteRos1Bag({second, first}));
  ASSERT_EQ(contents.tables.size(), 1u);
  const MessageTable& imu = contents.tables[0];
  EXPECT_EQ(imu.size(), 40u);
  EXPECT_TRUE(std::is_sorted(imu.record_time_ns.begin(), imu.record_time_ns.end()));
  ExpectRowsEqual(first, imu, 20);
}

TEST(Ros1BagTest, RandomDamageNeverCrashesOrLosesMessagesSilently) {
  const std::vector<MessageTable> tables = {ImuTable(120, false), GpsTable(4)};
  std::mt19937 random(7);
  for (Ros1Compression compression :
       {Ros1Compression::kNone, Ros1Compression::kBz2, Ros1Compression::kLz4}) {
    const std::string bag = WriteRos1Bag(tables, {compression, 4096});
    for (int trial = 0; trial < 60; ++trial) {
      std::string damaged = bag;
      std::uniform_int_distribution<std::size_t> position(4117, damaged.size() - 1);
      const int flips = 1 + trial % 8;
      for (int i = 0; i < flips; ++i) {
        damaged[position(random)] = static_cast<char>(random() & 0xff);
      }
      if (trial % 5 == 0) damaged.resize(position(random));
      SCOPED_TRACE("compression " + std::to_string(static_cast<int>(compression)) + " trial " +
                   std::to_string(trial));
      LogContents contents;
      ASSERT_NO_THROW(contents = Read(damaged));
      std::size_t rows = 0;
      for (const MessageTable& table : contents.tables) {
        rows += table.size();
        for (const Column& column : table.columns) ASSERT_EQ(column.size(), table.size());
      }
      EXPECT_LE(rows, 124u);
      // Damage that loses messages is always reported.
      if (rows < 124u) {
        EXPECT_FALSE(contents.warnings.empty() && contents.skipped.Total() == 0);
      }
    }
  }
}

// The real ROS1 recording: patel-avish's donut.bag inside donut.zip (MANIFEST.md).
TEST(Ros1BagRealDataTest, PatelAvishDonutBag) {
  NAV_REQUIRE_SHARED(zip_path, "patel-avish/LAB4/Data/donut.zip");
  const FileBytes zip(zip_path);
  const std::vector<std::unique_ptr<FileBytes>> members = ReadZipMembers(zip.view());
  ASSERT_EQ(members.size(), 1u);
  EXPECT_EQ(members[0]->name(), zip_path + ":donut.bag");
  EXPECT_EQ(members[0]->bytes().size(), 4004832u);
  const LogContents contents = ReadRos1Bag(members[0]->view());
  EXPECT_TRUE(contents.warnings.empty()) << Warnings(contents);  // md5 sums match, index used
  EXPECT_EQ(contents.skipped.Total(), 0u);
  ASSERT_EQ(contents.tables.size(), 2u);

  const MessageTable* imu = FindTable(contents, "/imu");
  ASSERT_NE(imu, nullptr);
  EXPECT_EQ(imu->message_type, "lab4_driver/Vectornav");
  EXPECT_EQ(imu->size(), 6206u);
  EXPECT_EQ(imu->message_definition.rfind("Header header\nsensor_msgs/Imu imu\n", 0), 0u);
  EXPECT_NEAR(NanosToSeconds(imu->record_time_ns.front()), 1679683297.2813284, 1e-6);
  EXPECT_NEAR(NanosToSeconds(imu->record_time_ns.back()), 1679683452.4219646, 1e-6);
  const auto stamp = [&](std::size_t row) {
    return imu->Find("header.stamp.secs")->numbers[row] +
           1e-9 * imu->Find("header.stamp.nsecs")->numbers[row];
  };
  EXPECT_NEAR(stamp(0), 1679683297.2736616, 1e-6);
  EXPECT_NEAR(stamp(imu->size() - 1), 1679683452.4099522, 1e-6);
  // Magnetometer in gauss: median |B| ~0.736. (The manifest's 0.73626 is 3e-4 below the exact
  // median of the decoded values, 0.73653, which an independent decoder also gives.)
  std::vector<double> norms;
  for (std::size_t row = 0; row < imu->size(); ++row) {
    const double x = imu->Find("mag_field.magnetic_field.x")->numbers[row];
    const double y = imu->Find("mag_field.magnetic_field.y")->numbers[row];
    const double z = imu->Find("mag_field.magnetic_field.z")->numbers[row];
    norms.push_back(std::sqrt(x * x + y * y + z * z));
  }
  std::sort(norms.begin(), norms.end());
  const double median = 0.5 * (norms[norms.size() / 2 - 1] + norms[norms.size() / 2]);
  EXPECT_NEAR(median, 0.73625752288177, 5e-4);
  const Column* raw = imu->Find("VNYMR");
  ASSERT_NE(raw, nullptr);
  ASSERT_EQ(raw->kind, Column::Kind::kText);
  EXPECT_EQ(raw->texts[0],
            "b'$VNYMR,-151.973,+006.595,+001.603,-00.4964,+00.2472,+00.5133,+01.110,-00.274,"
            "-09.772,+00.000274,+00.000592,-00.000149*6B\\r\\n'");
  EXPECT_NE(imu->Find("imu.orientation_covariance[8]"), nullptr);
  EXPECT_NE(imu->Find("mag_field.header.frame_id"), nullptr);

  const MessageTable* gps = FindTable(contents, "/gps");
  ASSERT_NE(gps, nullptr);
  EXPECT_EQ(gps->message_type, "lab4_driver/gps_msg");
  EXPECT_EQ(gps->size(), 156u);
  EXPECT_NEAR(NanosToSeconds(gps->record_time_ns.front()), 1679683297.3130605, 1e-6);
  EXPECT_NEAR(NanosToSeconds(gps->record_time_ns.back()), 1679683452.32775, 1e-6);
  // GPS header stamps are seconds since UTC midnight (18:41:37 -> 67297 s).
  EXPECT_NEAR(gps->Find("Header.stamp.secs")->numbers.front(), 67297, 1.0);
  const auto [lat_min, lat_max] = std::minmax_element(gps->Find("Latitude")->numbers.begin(),
                                                      gps->Find("Latitude")->numbers.end());
  EXPECT_NEAR(*lat_min, 42.336940000000006, 1e-9);
  EXPECT_NEAR(*lat_max, 42.33743833333333, 1e-9);
  EXPECT_EQ(gps->Find("Zone")->numbers.front(), 19);
  EXPECT_EQ(gps->Find("Letter")->texts.front(), "T");

  // Written again with nav's own definitions, in each compression, it reads back identically.
  for (Ros1Compression compression :
       {Ros1Compression::kNone, Ros1Compression::kBz2, Ros1Compression::kLz4}) {
    std::vector<MessageTable> tables = contents.tables;
    for (MessageTable& table : tables) table.message_definition.clear();
    const LogContents again = Read(WriteRos1Bag(tables, {compression, 256 * 1024}));
    EXPECT_TRUE(again.warnings.empty()) << Warnings(again);
    ExpectRowsEqual(*imu, *FindTable(again, "/imu"), imu->size());
    ExpectRowsEqual(*gps, *FindTable(again, "/gps"), gps->size());
  }
}

}  // namespace
}  // namespace nav
