#include "nav/io/ros2/mcap.h"

#include <lz4frame.h>
#include <zstd.h>

#include <algorithm>
#include <cstring>
#include <functional>
#include <random>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "common/byte_writer.h"
#include "common/test_support.h"
#include "io/ros2_test_tables.h"
#include "nav/core/error.h"
#include "nav/io/codecs/checksums.h"
#include "nav/io/codecs/ros1_serialization.h"
#include "nav/io/codecs/ros_standard_types.h"

namespace nav {
namespace {

using testing::FindTable;
using ::testing::HasSubstr;

using testing::ErrorOf;

bool HasWarning(const LogContents& contents, const std::string& code) {
  return std::any_of(contents.warnings.begin(), contents.warnings.end(),
                     [&](const Warning& w) { return w.code == code; });
}

std::uint64_t U64(const std::string& bytes, std::size_t at) {
  std::uint64_t v = 0;
  for (std::size_t i = 8; i-- > 0;) v = (v << 8) | static_cast<unsigned char>(bytes[at + i]);
  return v;
}

std::uint32_t U32(const std::string& bytes, std::size_t at) {
  std::uint32_t v = 0;
  for (std::size_t i = 4; i-- > 0;) v = (v << 8) | static_cast<unsigned char>(bytes[at + i]);
  return v;
}

LogContents Read(const std::string& bytes, const std::string& name = "test.mcap") {
  return ReadMcap(ByteView{name, bytes}, {});
}

std::size_t Rows(const LogContents& contents) {
  std::size_t rows = 0;
  for (const MessageTable& table : contents.tables) rows += table.size();
  return rows;
}

struct RecordAt {
  std::size_t offset;
  std::uint8_t opcode;
  std::uint64_t length;
};

// The top-level records of a well-formed file (after the leading magic).
std::vector<RecordAt> Records(const std::string& bytes) {
  std::vector<RecordAt> records;
  std::size_t pos = kMcapMagicSize;
  while (pos + 9 <= bytes.size() - kMcapMagicSize) {
    const RecordAt record{pos, static_cast<std::uint8_t>(bytes[pos]), U64(bytes, pos + 1)};
    records.push_back(record);
    pos += 9 + record.length;
  }
  return records;
}

McapWriteOptions Options(const std::string& compression, std::uint64_t chunk_size = 16384) {
  McapWriteOptions options;
  options.compression = compression;
  options.chunk_size = chunk_size;
  return options;
}

class McapCompressionTest : public ::testing::TestWithParam<std::string> {};

TEST_P(McapCompressionTest, RoundTripKeepsEveryValue) {
  const std::vector<MessageTable> tables = testing::ImuAndGpsTables(30);
  const std::string bytes = EncodeMcap(tables, Options(GetParam()));
  const LogContents contents = Read(bytes);
  EXPECT_EQ(contents.format, "mcap");
  EXPECT_TRUE(contents.warnings.empty()) << contents.warnings.front().message;
  EXPECT_EQ(contents.skipped.Total(), 0u);
  ASSERT_EQ(contents.tables.size(), 2u);
  for (const MessageTable& expected : tables) {
    const MessageTable* actual = FindTable(contents, expected.topic);
    ASSERT_NE(actual, nullptr);
    EXPECT_EQ(actual->message_type, expected.message_type);
    EXPECT_THAT(actual->message_definition, HasSubstr("MSG: std_msgs/msg/Header"));
    testing::ExpectSameTable(expected, *actual);
  }
  // Without the summary the same messages come from a scan, silently (the footer is there).
  McapWriteOptions no_summary = Options(GetParam());
  no_summary.write_summary = false;
  const LogContents scanned = Read(EncodeMcap(tables, no_summary));
  EXPECT_TRUE(scanned.warnings.empty()) << scanned.warnings.front().message;
  for (const MessageTable& expected : tables) {
    ASSERT_NE(FindTable(scanned, expected.topic), nullptr);
    testing::ExpectSameTable(expected, *FindTable(scanned, expected.topic));
  }
}

TEST_P(McapCompressionTest, FollowsTheSpecificationsMagicRecordsAndCrcs) {
  const std::string bytes = EncodeMcap(testing::ImuAndGpsTables(20), Options(GetParam()));
  const std::string magic("\x89MCAP0\r\n", 8);
  EXPECT_EQ(bytes.substr(0, 8), magic);
  EXPECT_EQ(bytes.substr(bytes.size() - 8), magic);
  const std::vector<RecordAt> records = Records(bytes);
  ASSERT_GE(records.size(), 4u);
  EXPECT_EQ(records.front().opcode, 0x01);  // Header
  EXPECT_EQ(records.back().opcode, 0x02);   // Footer
  EXPECT_EQ(records.back().length, 20u);
  std::size_t chunks = 0;
  for (const RecordAt& record : records) {
    if (record.opcode == 0x0F) {  // Data End: CRC of every byte before it
      EXPECT_EQ(U32(bytes, record.offset + 9), Crc32(bytes.substr(0, record.offset)));
    }
    if (record.opcode != 0x06) continue;  // Chunk
    ++chunks;
    const std::size_t at = record.offset + 9;
    const std::uint64_t uncompressed_size = U64(bytes, at + 16);
    const std::uint32_t crc = U32(bytes, at + 24);
    const std::uint32_t compression_length = U32(bytes, at + 28);
    EXPECT_EQ(bytes.substr(at + 32, compression_length), GetParam());
    const std::size_t records_at = at + 32 + compression_length + 8;
    const std::uint64_t records_size = U64(bytes, records_at - 8);
    std::string records_bytes = bytes.substr(records_at, records_size);
    if (GetParam() == "zstd") {
      std::string out(uncompressed_size, '\0');
      ASSERT_EQ(ZSTD_decompress(out.data(), out.size(), records_bytes.data(), records_bytes.size()),
                uncompressed_size);
      records_bytes = out;
    } else if (GetParam() == "lz4") {
      // An LZ4 *frame* (magic 04 22 4D 18), as the spec requires.
      EXPECT_EQ(U32(records_bytes, 0), 0x184D2204u);
      continue;
    }
    EXPECT_EQ(records_bytes.size(), uncompressed_size);
    EXPECT_EQ(crc, Crc32(records_bytes));
    EXPECT_EQ(records_bytes[0], 0x05);  // a Message record
  }
  EXPECT_GE(chunks, 3u);
  // Summary CRC: bytes from summary_start through the footer's summary_offset_start field.
  const std::size_t footer = records.back().offset;
  const std::uint64_t summary_start = U64(bytes, footer + 9);
  ASSERT_GT(summary_start, 0u);
  EXPECT_EQ(U32(bytes, footer + 25),
            Crc32(bytes.substr(summary_start, footer + 25 - summary_start)));
}

INSTANTIATE_TEST_SUITE_P(AllModes, McapCompressionTest, ::testing::Values("", "zstd", "lz4"),
                         [](const ::testing::TestParamInfo<std::string>& param_info) {
                           return param_info.param.empty() ? std::string("none") : param_info.param;
                         });

// True when every table read holds exactly the first messages of the written table of its topic.
bool KeepsTheFirstRowsOf(const std::vector<MessageTable>& written, const LogContents& read) {
  for (const MessageTable& table : read.tables) {
    const MessageTable* expected = nullptr;
    for (const MessageTable& t : written) {
      if (t.topic == table.topic) expected = &t;
    }
    if (expected == nullptr || table.size() > expected->size() ||
        !std::equal(table.record_time_ns.begin(), table.record_time_ns.end(),
                    expected->record_time_ns.begin())) {
      return false;
    }
  }
  return true;
}

TEST(McapTest, FileCutAtManyOffsetsKeepsCompleteMessagesAndNeverCrashes) {
  for (const char* compression : {"", "zstd"}) {
    const std::vector<MessageTable> tables = testing::ImuAndGpsTables(20);
    const std::string bytes = EncodeMcap(tables, Options(compression, 8192));
    const std::size_t total = 20 * 41;
    std::size_t previous = 0;
    for (std::size_t cut = 8; cut < bytes.size(); cut += 97) {
      const LogContents contents = Read(bytes.substr(0, cut));
      const std::size_t rows = Rows(contents);
      ASSERT_GE(rows, previous) << compression << " cut " << cut;  // more bytes, more messages
      ASSERT_LT(rows, total + 1);
      ASSERT_TRUE(HasWarning(contents, "mcap-no-footer")) << cut;
      // What is kept is exact: the first rows of each topic.
      ASSERT_TRUE(KeepsTheFirstRowsOf(tables, contents)) << compression << " cut " << cut;
      previous = rows;
    }
    // Cut just before the summary: every message is there.
    const std::vector<RecordAt> records = Records(bytes);
    const auto data_end = std::find_if(records.begin(), records.end(),
                                       [](const RecordAt& r) { return r.opcode == 0x0F; });
    ASSERT_NE(data_end, records.end());
    EXPECT_EQ(Rows(Read(bytes.substr(0, data_end->offset))), total) << compression;
  }
  EXPECT_THAT(ErrorOf([] { Read(std::string("\x89MCA", 4)); }),
              HasSubstr("test.mcap: at byte 0: not an MCAP file"));
}

// A recording cut off inside its only chunk (a partial copy of the file): the chunk's compressed
// prefix is decoded and its complete messages kept, exactly the first ones of each topic (it used
// to lose the whole chunk, so a cut inside the first chunk kept nothing).
TEST(McapTest, CutInsideAChunkKeepsItsCompleteMessages) {
  for (const char* compression : {"", "zstd", "lz4"}) {
    SCOPED_TRACE(std::string("compression '") + compression + "'");
    const std::vector<MessageTable> tables = testing::ImuAndGpsTables(20);
    const std::string bytes = EncodeMcap(tables, Options(compression, 1 << 22));
    const std::vector<RecordAt> records = Records(bytes);
    ASSERT_EQ(std::count_if(records.begin(), records.end(),
                            [](const RecordAt& r) { return r.opcode == 0x06; }),
              1);
    const LogContents contents = Read(bytes.substr(0, bytes.size() * 6 / 10));
    const std::size_t rows = Rows(contents);
    EXPECT_GT(rows, 100u);
    EXPECT_LT(rows, 20u * 41u);
    EXPECT_TRUE(KeepsTheFirstRowsOf(tables, contents));
    bool said = false;
    for (const Warning& w : contents.warnings) {
      said = said ||
             (w.code == "mcap-truncated" &&
              w.message.find("complete messages of the cut-off chunk kept") != std::string::npos);
    }
    EXPECT_TRUE(said);
  }
}

TEST(McapTest, CorruptChunkIsSkippedCountedAndTheRestKept) {
  const std::vector<MessageTable> tables = testing::ImuAndGpsTables(20);
  for (const bool summary : {true, false}) {
    McapWriteOptions options = Options("", 8192);
    options.write_summary = summary;
    std::string bytes = EncodeMcap(tables, options);
    std::vector<RecordAt> chunks;
    for (const RecordAt& r : Records(bytes)) {
      if (r.opcode == 0x06) chunks.push_back(r);
    }
    ASSERT_GE(chunks.size(), 3u);
    // Messages in the second chunk: count its Message records.
    const RecordAt& victim = chunks[1];
    const std::size_t records_at = victim.offset + 9 + 32 + 8;
    std::size_t in_chunk = 0;
    for (std::size_t pos = records_at; pos < victim.offset + 9 + victim.length;
         pos += 9 + U64(bytes, pos + 1)) {
      in_chunk += bytes[pos] == 0x05 ? 1 : 0;
    }
    bytes[records_at + 100] = static_cast<char>(bytes[records_at + 100] ^ 0x5A);
    const LogContents contents = Read(bytes);
    EXPECT_EQ(contents.skipped.Count("mcap: corrupt chunk"), 1u) << summary;
    EXPECT_TRUE(HasWarning(contents, "mcap-corrupt-chunk"));
    EXPECT_EQ(Rows(contents), 20u * 41u - in_chunk) << summary;
  }
  // A compressed chunk whose bytes are damaged does not decompress (or fails its CRC).
  std::string zstd = EncodeMcap(tables, Options("zstd", 8192));
  for (const RecordAt& r : Records(zstd)) {
    if (r.opcode != 0x06) continue;
    zstd[r.offset + 9 + 36 + 8 + 20] ^= 0x33;
    break;
  }
  const LogContents damaged = Read(zstd);
  EXPECT_EQ(damaged.skipped.Count("mcap: corrupt chunk"), 1u);
  EXPECT_GT(Rows(damaged), 0u);
}

using testing::Le;
using testing::RawMcap;

TEST(McapTest, AbsurdLengthsAreRejectedBeforeAllocating) {
  // A chunk claiming 2^60 uncompressed bytes.
  const std::string chunk = Le(0, 8) + Le(0, 8) + Le(std::uint64_t{1} << 60, 8) + Le(0, 4) +
                            Le(4, 4) + "zstd" + Le(3, 8) + "abc";
  const LogContents huge = Read(RawMcap({{0x06, chunk}}));
  EXPECT_EQ(huge.skipped.Count("mcap: corrupt chunk"), 1u);
  EXPECT_THAT(huge.warnings.at(0).message, HasSubstr("is absurd"));
  // 1 GiB claimed from 3 bytes of lz4: more than LZ4 can expand, rejected before allocating.
  const std::string lz4 = Le(0, 8) + Le(0, 8) + Le(std::uint64_t{1} << 30, 8) + Le(0, 4) +
                          Le(3, 4) + "lz4" + Le(3, 8) + "abc";
  const LogContents impossible = Read(RawMcap({{0x06, lz4}}));
  EXPECT_EQ(impossible.skipped.Count("mcap: corrupt chunk"), 1u);
  EXPECT_THAT(impossible.warnings.at(0).message, HasSubstr("is impossible for 3 bytes of lz4"));
  // A record whose length runs far past the end of the file.
  std::string file = RawMcap({});
  file.insert(file.size() - 37, std::string("\x05", 1) + Le(std::uint64_t{1} << 62, 8));
  const LogContents cut = Read(file);
  EXPECT_TRUE(HasWarning(cut, "mcap-truncated"));
  // A message whose string claims 4 GB: skipped and counted, not allocated.
  const std::string schema =
      Le(1, 2) + Le(7, 4) + "t/msg/S" + Le(7, 4) + "ros2msg" + Le(9, 4) + "string s\n";
  const std::string channel = Le(1, 2) + Le(1, 2) + Le(2, 4) + "/s" + Le(3, 4) + "cdr" + Le(0, 4);
  const std::string message = Le(1, 2) + Le(0, 4) + Le(5, 8) + Le(5, 8) +
                              std::string("\x00\x01\x00\x00", 4) + Le(0xFFFFFFF0u, 4) + "x";
  const std::string good = Le(1, 2) + Le(1, 4) + Le(6, 8) + Le(6, 8) +
                           std::string("\x00\x01\x00\x00", 4) + Le(3, 4) + std::string("ok\0", 3);
  const LogContents strings =
      Read(RawMcap({{0x03, schema}, {0x04, channel}, {0x05, message}, {0x05, good}}));
  EXPECT_EQ(strings.skipped.Count("mcap: undecodable message"), 1u);
  ASSERT_EQ(strings.tables.size(), 1u);
  EXPECT_EQ(strings.tables[0].Find("s")->texts, (std::vector<std::string>{"ok"}));
  EXPECT_TRUE(HasWarning(strings, "undecodable-message"));
}

TEST(McapTest, RandomDamageNeverCrashes) {
  // GIVEN a small file in each compression mode, WHEN bytes are overwritten at random places,
  // THEN reading either succeeds (keeping what it can) or throws nav::Error.
  std::mt19937 rng(1234);
  for (const char* compression : {"", "zstd", "lz4"}) {
    const std::string bytes = EncodeMcap(testing::ImuAndGpsTables(3), Options(compression, 2048));
    std::uniform_int_distribution<std::size_t> where(0, bytes.size() - 1);
    std::uniform_int_distribution<int> value(0, 255);
    for (int trial = 0; trial < 300; ++trial) {
      std::string damaged = bytes;
      for (int k = 0; k < 1 + trial % 4; ++k) damaged[where(rng)] = static_cast<char>(value(rng));
      try {
        const LogContents contents = Read(damaged);
        ASSERT_LE(Rows(contents), 3u * 41u);
      } catch (const Error&) {
      }
    }
  }
}

TEST(McapTest, Ros1SchemasAndMessagesAreDecoded) {
  const MessageRegistry registry = Ros1KnownTypes();
  MessageTable table;
  table.topic = "/vectornav";
  table.message_type = "sensor_msgs/Imu";
  table.message_definition = registry.Ros1FullDefinition("sensor_msgs/Imu");
  const Ros1Decoder columns(registry, "sensor_msgs/Imu", table);  // creates the columns
  for (int row = 0; row < 50; ++row) {
    table.record_time_ns.push_back(1'000'000'000LL + row * 25'000'000LL);
    for (Column& column : table.columns) {
      if (column.kind == Column::Kind::kText) {
        column.texts.push_back("imu");
      } else {
        column.numbers.push_back(column.name == "header.stamp.secs" ? 1 + row / 40 : row);
      }
    }
  }
  ASSERT_NE(table.Find("header.stamp.nsecs"), nullptr);
  McapWriteOptions options = Options("lz4");
  options.message_encoding = "ros1";
  const LogContents contents = Read(EncodeMcap({table}, options));
  EXPECT_TRUE(contents.warnings.empty()) << contents.warnings.front().message;
  ASSERT_EQ(contents.tables.size(), 1u);
  testing::ExpectSameTable(table, contents.tables[0]);
}

TEST(McapTest, SchemaWithoutDefinitionNamesTheTypeAndMsgPath) {
  const std::string schema =
      Le(1, 2) + Le(14, 4) + "my_pkg/msg/Foo" + Le(7, 4) + "ros2msg" + Le(0, 4);
  const std::string channel = Le(1, 2) + Le(1, 2) + Le(2, 4) + "/f" + Le(3, 4) + "cdr" + Le(0, 4);
  const std::string message = Le(1, 2) + Le(0, 4) + Le(5, 8) + Le(5, 8) + Le(0x100, 4);
  const std::string error = ErrorOf([&] {
    Read(RawMcap({{0x03, schema}, {0x04, channel}, {0x05, message}}));
  });
  // Without messages on it, the channel only warns.
  const LogContents empty = Read(RawMcap({{0x03, schema}, {0x04, channel}}));
  EXPECT_TRUE(HasWarning(empty, "mcap-no-definition"));
  EXPECT_THAT(error, HasSubstr("test.mcap"));
  EXPECT_THAT(error, HasSubstr("my_pkg/msg/Foo"));
  EXPECT_THAT(error, HasSubstr("--msg-path"));
}

}  // namespace
}  // namespace nav
