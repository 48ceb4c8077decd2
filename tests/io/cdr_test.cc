#include "nav/io/codecs/cdr.h"

#include <cmath>
#include <string>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "nav/core/error.h"
#include "nav/io/codecs/checksums.h"
#include "nav/io/codecs/ros2_standard_types.h"

namespace nav {
namespace {

using ::testing::HasSubstr;

std::string Bytes(std::initializer_list<int> values) {
  std::string out;
  for (int v : values) out += static_cast<char>(v);
  return out;
}

MessageRegistry Registry(std::initializer_list<std::pair<const char*, const char*>> types) {
  MessageRegistry registry(RosDialect::kRos2);
  AddRos2StandardTypes(registry);
  for (const auto& [name, text] : types) registry.AddDefinition(name, text, "test");
  return registry;
}

// Decodes one message into a fresh table; fails the test when decoding fails.
MessageTable DecodeOne(const CdrCodec& codec, const std::string& bytes) {
  MessageTable table;
  codec.PrepareTable(table);
  std::string error;
  EXPECT_TRUE(codec.AppendRow(bytes, 42, table, &error)) << error;
  return table;
}

double Number(const MessageTable& table, const std::string& name, std::size_t row = 0) {
  const Column* column = table.Find(name);
  if (column == nullptr || row >= column->numbers.size()) return -12345.0;
  return column->numbers[row];
}

std::string Text(const MessageTable& table, const std::string& name, std::size_t row = 0) {
  const Column* column = table.Find(name);
  if (column == nullptr || row >= column->texts.size()) return "(missing)";
  return column->texts[row];
}

std::string Encode(const CdrCodec& codec, const MessageTable& table, std::size_t row = 0) {
  std::string out;
  codec.BindForEncoding(table).Encode(row, &out);
  return out;
}

TEST(Crc32Test, MatchesTheCheckValueOfCrc32IsoHdlc) {
  EXPECT_EQ(Crc32("123456789"), 0xCBF43926u);
  EXPECT_EQ(Crc32(""), 0u);
  EXPECT_EQ(Crc32("The quick brown fox jumps over the lazy dog"), 0x414FA339u);
  // Incremental use equals one pass, across the 8-byte fast path boundary.
  const std::string text = "abcdefghijklmnopqrstuvwxyz0123456789";
  EXPECT_EQ(Crc32(text.substr(13), Crc32(text.substr(0, 13))), Crc32(text));
}

TEST(CdrTest, Float64AfterUint8IsAlignedToEightFromTheEncapsulationEnd) {
  const MessageRegistry registry = Registry({{"t/A", "uint8 a\nfloat64 b\n"}});
  const CdrCodec codec(registry, "t/msg/A");
  // header | a=7 | 7 bytes padding | b = 1.5 (0x3FF8000000000000 little-endian)
  const std::string bytes = Bytes({0, 1, 0, 0, 7, 0, 0,    0,   0, 0, 0, 0,  //
                                   0, 0, 0, 0, 0, 0, 0xF8, 0x3F});
  const MessageTable table = DecodeOne(codec, bytes);
  EXPECT_EQ(Number(table, "a"), 7);
  EXPECT_EQ(Number(table, "b"), 1.5);
  EXPECT_EQ(Encode(codec, table), bytes);
}

TEST(CdrTest, StringCountsItsNulThenFloat64IsPadded) {
  const MessageRegistry registry = Registry({{"t/S", "string s\nfloat64 d\n"}});
  const CdrCodec codec(registry, "t/S");
  // length 3 ("ab" + NUL) at offset 0, bytes at 4..6, 1 byte padding, d at offset 8.
  const std::string bytes = Bytes({0, 1, 0, 0, 3, 0, 0,    0,   'a', 'b', 0, 0,  //
                                   0, 0, 0, 0, 0, 0, 0xF0, 0xBF});
  const MessageTable table = DecodeOne(codec, bytes);
  EXPECT_EQ(Text(table, "s"), "ab");
  EXPECT_EQ(Number(table, "d"), -1.0);
  EXPECT_EQ(Encode(codec, table), bytes);
}

TEST(CdrTest, SequencesKeepTheirLengthAndFixedArraysOneColumnPerElement) {
  const MessageRegistry registry =
      Registry({{"t/Q", "int16[] v\nuint8 t\nfloat32[2] f\nstring[] names\nuint8 end\n"}});
  const CdrCodec codec(registry, "t/Q");
  const std::string bytes = Bytes({0, 1, 0,    0,                               // header
                                   2, 0, 0,    0,    1, 0, 0xFE, 0xFF,          // v = [1, -2]
                                   9, 0, 0,    0,                               // t = 9, pad to 4
                                   0, 0, 0x80, 0x3F, 0, 0, 0,    0x40,          // f = [1, 2]
                                   1, 0, 0,    0,    2, 0, 0,    0,    'x', 0,  // names = ["x"]
                                   5, 0, 0,    0});                             // end = 5, padded
  const MessageTable table = DecodeOne(codec, bytes);
  EXPECT_EQ(Number(table, "v.size"), 2);
  EXPECT_EQ(Number(table, "t"), 9);
  EXPECT_EQ(Number(table, "f[0]"), 1.0);
  EXPECT_EQ(Number(table, "f[1]"), 2.0);
  EXPECT_EQ(Number(table, "names.size"), 1);
  EXPECT_EQ(Number(table, "end"), 5);
  EXPECT_EQ(table.Find("v"), nullptr);
}

TEST(CdrTest, EmptySequenceDoesNotAlignAndNestedTypesAreInline) {
  const MessageRegistry registry =
      Registry({{"t/In", "uint8 a\nint32 b\n"}, {"t/Out", "float64[] e\nt/In in\nuint8 c\n"}});
  const CdrCodec codec(registry, "t/Out");
  const std::string bytes = Bytes({0,    1,    0,    0,    0, 0, 0, 0,  // e = []
                                   3,    0,    0,    0,                 // in.a = 3 (offset 4), pad
                                   0xFF, 0xFF, 0xFF, 0xFF,              // in.b = -1 (offset 8)
                                   4,    0,    0,    0});               // c = 4
  const MessageTable table = DecodeOne(codec, bytes);
  EXPECT_EQ(Number(table, "e.size"), 0);
  EXPECT_EQ(Number(table, "in.a"), 3);
  EXPECT_EQ(Number(table, "in.b"), -1);
  EXPECT_EQ(Number(table, "c"), 4);
  EXPECT_EQ(Encode(codec, table), bytes);
}

TEST(CdrTest, FixedArraysOfStringsAndMessagesGetIndexedColumns) {
  const CdrCodec codec(Registry({{"t/P", "float32 x\n"}, {"t/F", "string[2] names\nt/P[2] p\n"}}),
                       "t/F");
  std::vector<std::string> names;
  for (const auto& column : codec.columns()) names.push_back(column.name);
  EXPECT_EQ(names, (std::vector<std::string>{"names[0]", "names[1]", "p[0].x", "p[1].x"}));
  const std::string bytes = Bytes({0, 1, 0,    0,    2,   0,   0,    0,   'a', 0, 0, 0,  // "a", pad
                                   3, 0, 0,    0,    'b', 'c', 0,    0,       // "bc", pad
                                   0, 0, 0x80, 0x3F, 0,   0,   0x00, 0x40});  // 1.0f, 2.0f
  const MessageTable table = DecodeOne(codec, bytes);
  EXPECT_EQ(Text(table, "names[0]"), "a");
  EXPECT_EQ(Text(table, "names[1]"), "bc");
  EXPECT_EQ(Number(table, "p[0].x"), 1.0);
  EXPECT_EQ(Number(table, "p[1].x"), 2.0);
  EXPECT_EQ(Encode(codec, table), bytes);
}

TEST(CdrTest, BigEndianEncapsulationSwapsBytes) {
  const MessageRegistry registry = Registry({{"t/B", "uint16 u\nint32 i\nfloat64 d\n"}});
  const CdrCodec codec(registry, "t/B");
  const std::string bytes =
      Bytes({0,    0,    0,    0,    0x01, 0x02, 0,    0,   0xFF, 0xFF, 0xFF, 0xFE,  //
             0x40, 0x09, 0x21, 0xFB, 0x54, 0x44, 0x2D, 0x18});
  const MessageTable table = DecodeOne(codec, bytes);
  EXPECT_EQ(Number(table, "u"), 0x0102);
  EXPECT_EQ(Number(table, "i"), -2);
  EXPECT_DOUBLE_EQ(Number(table, "d"), 3.141592653589793);
}

TEST(CdrTest, Ros2TimeGivesSecAndNanosecColumns) {
  const MessageRegistry registry = Registry({});
  const CdrCodec codec(registry, "std_msgs/msg/Header");
  const std::string bytes =
      Bytes({0, 1, 0, 0, 0x10, 0, 0, 0, 0x20, 0, 0, 0, 4, 0, 0, 0, 'i', 'm', 'u', 0});
  const MessageTable table = DecodeOne(codec, bytes);
  EXPECT_EQ(Number(table, "stamp.sec"), 16);
  EXPECT_EQ(Number(table, "stamp.nanosec"), 32);
  EXPECT_EQ(Text(table, "frame_id"), "imu");
}

TEST(CdrTest, WStringIsFourBytesPerCharacter) {
  const MessageRegistry registry = Registry({{"t/W", "wstring w\nuint8 k\n"}});
  const CdrCodec codec(registry, "t/W");
  const std::string bytes =
      Bytes({0, 1, 0, 0, 2, 0, 0, 0, 'h', 0, 0, 0, 0xE9, 0, 0, 0, 1, 0, 0, 0});
  const MessageTable table = DecodeOne(codec, bytes);
  EXPECT_EQ(Text(table, "w"), "h\xC3\xA9");  // U+00E9 in UTF-8
  EXPECT_EQ(Number(table, "k"), 1);
  EXPECT_EQ(Encode(codec, table), bytes);
}

TEST(CdrTest, BoundsAndAbsurdLengthsAreRejectedWithoutAllocating) {
  const MessageRegistry registry =
      Registry({{"t/L", "string s\n"}, {"t/M", "int32[<=2] b\n"}, {"t/N", "t/L[] many\n"}});
  std::string error;
  MessageTable table;
  const CdrCodec strings(registry, "t/L");
  strings.PrepareTable(table);
  EXPECT_FALSE(
      strings.AppendRow(Bytes({0, 1, 0, 0, 0xF0, 0xFF, 0xFF, 0xFF, 'a', 0}), 0, table, &error));
  EXPECT_THAT(error, HasSubstr("string length 4294967280 exceeds"));
  EXPECT_EQ(table.size(), 0u);
  EXPECT_FALSE(strings.AppendRow(Bytes({0, 1, 0, 0, 2, 0, 0, 0, 'a', 'b'}), 0, table, &error));
  EXPECT_THAT(error, HasSubstr("NUL"));

  MessageTable bounded;
  const CdrCodec bounded_codec(registry, "t/M");
  bounded_codec.PrepareTable(bounded);
  EXPECT_FALSE(bounded_codec.AppendRow(
      Bytes({0, 1, 0, 0, 3, 0, 0, 0, 1, 0, 0, 0, 2, 0, 0, 0, 3, 0, 0, 0}), 0, bounded, &error));
  EXPECT_THAT(error, HasSubstr("exceeds its bound 2"));

  MessageTable nested;
  const CdrCodec nested_codec(registry, "t/N");
  nested_codec.PrepareTable(nested);
  EXPECT_FALSE(nested_codec.AppendRow(Bytes({0, 1, 0, 0, 0xFF, 0xFF, 0xFF, 0x7F, 1, 0, 0, 0}), 0,
                                      nested, &error));
  EXPECT_THAT(error, HasSubstr("sequence length 2147483647 exceeds"));
  for (const Column& column : nested.columns) EXPECT_TRUE(column.numbers.empty());
}

TEST(CdrTest, ParameterListAndXcdr2EncapsulationsAreRejectedClearly) {
  const MessageRegistry registry = Registry({{"t/A", "uint8 a\n"}});
  const CdrCodec codec(registry, "t/A");
  MessageTable table;
  codec.PrepareTable(table);
  std::string error;
  EXPECT_FALSE(codec.AppendRow(Bytes({0, 3, 0, 0, 1}), 0, table, &error));
  EXPECT_THAT(error, HasSubstr("0x0003 (PL_CDR"));
  EXPECT_FALSE(codec.AppendRow(Bytes({0, 7, 0, 0, 1}), 0, table, &error));
  EXPECT_THAT(error, HasSubstr("only CDR_BE (0x0000) and CDR_LE (0x0001)"));
  EXPECT_FALSE(codec.AppendRow(Bytes({0, 1}), 0, table, &error));
  EXPECT_THAT(error, HasSubstr("encapsulation header"));
}

TEST(CdrTest, TruncatedMessagesFailAndLeaveTheTableUnchanged) {
  const MessageRegistry registry = Registry({});
  const CdrCodec codec(registry, "sensor_msgs/Imu");
  MessageTable source;
  codec.PrepareTable(source);
  source.record_time_ns.push_back(1);
  for (Column& column : source.columns) {
    if (column.kind == Column::Kind::kNumber) {
      column.numbers.push_back(static_cast<double>(column.name.size()));
    } else {
      column.texts.push_back("frame");
    }
  }
  const std::string full = Encode(codec, source);
  MessageTable table;
  codec.PrepareTable(table);
  std::string error;
  for (std::size_t cut = 0; cut < full.size() - 3; ++cut) {
    ASSERT_FALSE(codec.AppendRow(full.substr(0, cut), 0, table, &error)) << cut;
    ASSERT_EQ(table.size(), 0u);
    for (const Column& column : table.columns) ASSERT_EQ(column.size(), 0u) << column.name;
  }
  ASSERT_TRUE(codec.AppendRow(full, 7, table, &error)) << error;
  EXPECT_EQ(table.size(), 1u);
}

TEST(CdrTest, ImuRoundTripsThroughEncodeAndDecode) {
  const MessageRegistry registry = Registry({});
  const CdrCodec codec(registry, "sensor_msgs/msg/Imu");
  MessageTable source;
  codec.PrepareTable(source);
  for (int row = 0; row < 3; ++row) {
    source.record_time_ns.push_back(row);
    for (Column& column : source.columns) {
      if (column.kind == Column::Kind::kText) {
        column.texts.push_back("imu" + std::to_string(row));
      } else if (column.name == "header.stamp.sec" || column.name == "header.stamp.nanosec") {
        column.numbers.push_back(1000 + row);
      } else {
        column.numbers.push_back(0.25 * row - 1.0 / 3.0);
      }
    }
  }
  EXPECT_NE(source.Find("orientation_covariance[8]"), nullptr);
  EXPECT_NE(source.Find("linear_acceleration.z"), nullptr);
  MessageTable decoded;
  codec.PrepareTable(decoded);
  const CdrCodec::RowEncoder encoder = codec.BindForEncoding(source);
  for (std::size_t row = 0; row < 3; ++row) {
    std::string bytes;
    encoder.Encode(row, &bytes);
    EXPECT_EQ(bytes.size() % 4, 0u);
    std::string error;
    ASSERT_TRUE(codec.AppendRow(bytes, source.record_time_ns[row], decoded, &error)) << error;
  }
  ASSERT_EQ(decoded.columns.size(), source.columns.size());
  for (std::size_t c = 0; c < source.columns.size(); ++c) {
    EXPECT_EQ(decoded.columns[c].numbers, source.columns[c].numbers) << source.columns[c].name;
    EXPECT_EQ(decoded.columns[c].texts, source.columns[c].texts) << source.columns[c].name;
  }
}

}  // namespace
}  // namespace nav
