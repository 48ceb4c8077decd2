#include "nav/io/codecs/ros1_serialization.h"

#include <cmath>
#include <cstring>
#include <string>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "nav/core/error.h"
#include "nav/io/codecs/ros_standard_types.h"

namespace nav {
namespace {

using ::testing::HasSubstr;

// Little-endian ROS1 serialisation by hand, to check the decoder against the wire format.
class Bytes {
 public:
  template <typename T>
  Bytes& Put(T value) {
    bytes_.append(reinterpret_cast<const char*>(&value), sizeof(T));
    return *this;
  }
  Bytes& Str(const std::string& text) {
    Put<std::uint32_t>(static_cast<std::uint32_t>(text.size()));
    bytes_ += text;
    return *this;
  }
  const std::string& str() const { return bytes_; }

 private:
  std::string bytes_;
};

MessageRegistry TestRegistry() {
  MessageRegistry registry = Ros1KnownTypes();
  registry.AddDefinition("test_pkg/Point", "float32 x\nint16 y\n", "test");
  registry.AddDefinition("test_pkg/Everything",
                         "Header header\n"
                         "bool flag\n"
                         "int8 i8\n"
                         "uint8 u8\n"
                         "int16 i16\n"
                         "uint16 u16\n"
                         "int32 i32\n"
                         "uint32 u32\n"
                         "int64 i64\n"
                         "uint64 u64\n"
                         "float32 f32\n"
                         "float64 f64\n"
                         "string name\n"
                         "duration wait\n"
                         "float64[3] fixed\n"
                         "Point[2] points\n"
                         "string[2] labels\n"
                         "uint8[] blob\n"
                         "Point[] cloud\n"
                         "string[] words\n"
                         "time[] stamps\n"
                         "int32 CONSTANT=7\n",
                         "test");
  return registry;
}

std::string EverythingBytes() {
  Bytes b;
  b.Put<std::uint32_t>(42).Put<std::uint32_t>(1679683297).Put<std::uint32_t>(273661600).Str("imu");
  b.Put<std::uint8_t>(1).Put<std::int8_t>(-5).Put<std::uint8_t>(250).Put<std::int16_t>(-3000);
  b.Put<std::uint16_t>(60000).Put<std::int32_t>(-100000).Put<std::uint32_t>(4000000000u);
  b.Put<std::int64_t>(-(std::int64_t{1} << 40)).Put<std::uint64_t>(std::uint64_t{1} << 52);
  b.Put<float>(1.5f).Put<double>(-2.25).Str("$VNYMR,1,2*6B\r\n");
  b.Put<std::int32_t>(-2).Put<std::int32_t>(500);
  b.Put<double>(0.1).Put<double>(0.2).Put<double>(0.3);
  b.Put<float>(1.0f).Put<std::int16_t>(2).Put<float>(3.0f).Put<std::int16_t>(4);
  b.Str("a").Str("bc");
  b.Put<std::uint32_t>(3).Put<std::uint8_t>(9).Put<std::uint8_t>(8).Put<std::uint8_t>(7);
  b.Put<std::uint32_t>(2).Put<float>(5.0f).Put<std::int16_t>(6).Put<float>(7.0f).Put<std::int16_t>(
      8);
  b.Put<std::uint32_t>(2).Str("x").Str("yz");
  b.Put<std::uint32_t>(1).Put<std::uint32_t>(10).Put<std::uint32_t>(20);
  return b.str();
}

double Number(const MessageTable& table, const std::string& name, std::size_t row = 0) {
  const Column* column = table.Find(name);
  if (column == nullptr || column->kind != Column::Kind::kNumber) {
    ADD_FAILURE() << "no numeric column " << name;
    return kNaN;
  }
  return column->numbers.at(row);
}

std::string Text(const MessageTable& table, const std::string& name, std::size_t row = 0) {
  const Column* column = table.Find(name);
  if (column == nullptr || column->kind != Column::Kind::kText) {
    ADD_FAILURE() << "no text column " << name;
    return "";
  }
  return column->texts.at(row);
}

TEST(Ros1SerializationTest, DecodesEveryKindOfFieldIntoNamedColumns) {
  const MessageRegistry registry = TestRegistry();
  MessageTable table;
  const Ros1Decoder decoder(registry, "test_pkg/Everything", table);
  std::string error;
  ASSERT_TRUE(decoder.Decode(EverythingBytes(), table, &error)) << error;
  EXPECT_EQ(Number(table, "header.seq"), 42);
  EXPECT_EQ(Number(table, "header.stamp.secs"), 1679683297);
  EXPECT_EQ(Number(table, "header.stamp.nsecs"), 273661600);
  EXPECT_EQ(Text(table, "header.frame_id"), "imu");
  EXPECT_EQ(Number(table, "flag"), 1);
  EXPECT_EQ(Number(table, "i8"), -5);
  EXPECT_EQ(Number(table, "u8"), 250);
  EXPECT_EQ(Number(table, "i16"), -3000);
  EXPECT_EQ(Number(table, "u16"), 60000);
  EXPECT_EQ(Number(table, "i32"), -100000);
  EXPECT_EQ(Number(table, "u32"), 4000000000.0);
  EXPECT_EQ(Number(table, "i64"), -1099511627776.0);
  EXPECT_EQ(Number(table, "u64"), 4503599627370496.0);
  EXPECT_EQ(Number(table, "f32"), 1.5);
  EXPECT_EQ(Number(table, "f64"), -2.25);
  EXPECT_EQ(Text(table, "name"), "$VNYMR,1,2*6B\r\n");
  EXPECT_EQ(Number(table, "wait.secs"), -2);
  EXPECT_EQ(Number(table, "wait.nsecs"), 500);
  EXPECT_EQ(Number(table, "fixed[0]"), 0.1);
  EXPECT_EQ(Number(table, "fixed[2]"), 0.3);
  EXPECT_EQ(Number(table, "points[0].x"), 1.0);
  EXPECT_EQ(Number(table, "points[1].y"), 4.0);
  EXPECT_EQ(Text(table, "labels[1]"), "bc");
  EXPECT_EQ(Number(table, "blob.size"), 3);
  EXPECT_EQ(Number(table, "cloud.size"), 2);
  EXPECT_EQ(Number(table, "words.size"), 2);
  EXPECT_EQ(Number(table, "stamps.size"), 1);
  EXPECT_EQ(table.Find("CONSTANT"), nullptr);  // constants are not data
  EXPECT_EQ(table.columns.size(), decoder.column_count());
  EXPECT_EQ(table.size(), 1u);
}

TEST(Ros1SerializationTest, EncodeThenDecodeGivesTheSameRows) {
  const MessageRegistry registry = TestRegistry();
  MessageTable table;
  const Ros1Decoder decoder(registry, "test_pkg/Everything", table);
  std::string error;
  ASSERT_TRUE(decoder.Decode(EverythingBytes(), table, &error)) << error;
  ASSERT_TRUE(decoder.Decode(EverythingBytes(), table, &error)) << error;
  const Ros1Encoder encoder(registry, "test_pkg/Everything", table);
  MessageTable again;
  const Ros1Decoder decoder_again(registry, "test_pkg/Everything", again);
  for (std::size_t row = 0; row < table.size(); ++row) {
    std::string bytes;
    encoder.Encode(table, row, &bytes);
    // Variable arrays come back with their size, their elements zero.
    EXPECT_EQ(bytes.size(), EverythingBytes().size() - 3);  // "x", "yz" became "", ""
    ASSERT_TRUE(decoder_again.Decode(bytes, again, &error)) << error;
  }
  ASSERT_EQ(again.columns.size(), table.columns.size());
  for (std::size_t c = 0; c < table.columns.size(); ++c) {
    EXPECT_EQ(again.columns[c].name, table.columns[c].name);
    EXPECT_EQ(again.columns[c].numbers, table.columns[c].numbers) << table.columns[c].name;
    EXPECT_EQ(again.columns[c].texts, table.columns[c].texts) << table.columns[c].name;
  }
}

TEST(Ros1SerializationTest, AbsentColumnsEncodeZeroAndValuesAreRoundedAndClamped) {
  const MessageRegistry registry = TestRegistry();
  MessageTable table;
  table.GetOrAdd("i8", Column::Kind::kNumber).numbers = {300.7};
  table.GetOrAdd("u16", Column::Kind::kNumber).numbers = {-4};
  table.GetOrAdd("i32", Column::Kind::kNumber).numbers = {2.6};
  table.GetOrAdd("name", Column::Kind::kNumber).numbers = {12.5};
  table.GetOrAdd("f64", Column::Kind::kText).texts = {"3.25"};
  const Ros1Encoder encoder(registry, "test_pkg/Everything", table);
  std::string bytes;
  encoder.Encode(table, 0, &bytes);
  MessageTable decoded;
  const Ros1Decoder decoder(registry, "test_pkg/Everything", decoded);
  std::string error;
  ASSERT_TRUE(decoder.Decode(bytes, decoded, &error)) << error;
  EXPECT_EQ(Number(decoded, "i8"), 127);
  EXPECT_EQ(Number(decoded, "u16"), 0);
  EXPECT_EQ(Number(decoded, "i32"), 3);
  EXPECT_EQ(Text(decoded, "name"), "12.5");
  EXPECT_EQ(Number(decoded, "f64"), 3.25);
  EXPECT_EQ(Number(decoded, "header.seq"), 0);
  EXPECT_EQ(Text(decoded, "header.frame_id"), "");
  EXPECT_EQ(Number(decoded, "cloud.size"), 0);
}

TEST(Ros1SerializationTest, AbsurdStringLengthIsAnErrorNotAnAllocation) {
  const MessageRegistry registry = TestRegistry();
  MessageTable table;
  const Ros1Decoder decoder(registry, "std_msgs/Header", table);
  const std::string bytes = Bytes()
                                .Put<std::uint32_t>(1)
                                .Put<std::uint32_t>(2)
                                .Put<std::uint32_t>(3)
                                .Put<std::uint32_t>(0xffffffffu)
                                .Put<std::uint32_t>(0)
                                .str();
  std::string error;
  EXPECT_FALSE(decoder.Decode(bytes, table, &error));
  EXPECT_EQ(error, "string field frame_id at byte 12 claims 4294967295 bytes but only 4 remain");
  EXPECT_EQ(table.size(), 0u);  // the partial row was undone
  for (const Column& column : table.columns) EXPECT_EQ(column.size(), 0u) << column.name;
}

TEST(Ros1SerializationTest, AbsurdArrayCountIsAnErrorNotAnAllocation) {
  MessageRegistry registry;
  registry.AddDefinition("p/Cloud", "float64[] values\nstring[] names\n", "test");
  MessageTable table;
  const Ros1Decoder decoder(registry, "p/Cloud", table);
  std::string error;
  EXPECT_FALSE(
      decoder.Decode(Bytes().Put<std::uint32_t>(0x40000000u).Put<double>(1).str(), table, &error));
  EXPECT_THAT(error, HasSubstr("variable array values at byte 0 claims 1073741824 elements"));
  EXPECT_FALSE(decoder.Decode(
      Bytes().Put<std::uint32_t>(0).Put<std::uint32_t>(0xfffffff0u).Str("a").str(), table, &error));
  EXPECT_THAT(error, HasSubstr("variable array names at byte 4 claims 4294967280 elements"));
  EXPECT_EQ(table.size(), 0u);
}

TEST(Ros1SerializationTest, ShortAndLongMessagesAreErrors) {
  const MessageRegistry registry = TestRegistry();
  MessageTable table;
  const Ros1Decoder decoder(registry, "geometry_msgs/Vector3", table);
  EXPECT_EQ(decoder.min_size(), 24u);
  std::string error;
  EXPECT_FALSE(decoder.Decode(Bytes().Put<double>(1).Put<double>(2).str(), table, &error));
  EXPECT_EQ(error, "field z at byte 16 needs 8 bytes but the message ends after 16");
  EXPECT_FALSE(decoder.Decode(
      Bytes().Put<double>(1).Put<double>(2).Put<double>(3).Put<std::uint8_t>(0).str(), table,
      &error));
  EXPECT_THAT(error, HasSubstr("1 bytes left over after the last field"));
  EXPECT_TRUE(
      decoder.Decode(Bytes().Put<double>(1).Put<double>(2).Put<double>(3).str(), table, &error));
  EXPECT_EQ(table.size(), 1u);
  EXPECT_EQ(Number(table, "z"), 3.0);
}

// Runs of fixed-size fields are bounded once per run: a message cut anywhere, inside a run or
// between fields, is still an error naming a field, and leaves no partial row behind.
TEST(Ros1SerializationTest, EveryCutOffPrefixIsAnErrorThatLeavesNoPartialRow) {
  const MessageRegistry registry = TestRegistry();
  MessageTable table;
  const Ros1Decoder decoder(registry, "test_pkg/Everything", table);
  const std::string bytes = EverythingBytes();
  std::string error;
  ASSERT_TRUE(decoder.Decode(bytes, table, &error)) << error;
  for (std::size_t cut = 0; cut < bytes.size(); ++cut) {
    error.clear();
    EXPECT_FALSE(decoder.Decode(bytes.substr(0, cut), table, &error)) << "cut at " << cut;
    EXPECT_THAT(error, HasSubstr("at byte ")) << "cut at " << cut;
    for (const Column& column : table.columns) {
      EXPECT_EQ(column.size(), 1u) << column.name << ", cut at " << cut;
    }
  }
  // A cut inside the run "fixed[0..2]" (three float64, the first 0.1) names the
  // first field the bytes do not hold.
  const std::size_t fixed_at = bytes.find(std::string("\x9a\x99\x99\x99\x99\x99\xb9\x3f", 8));
  ASSERT_NE(fixed_at, std::string::npos);
  EXPECT_FALSE(decoder.Decode(bytes.substr(0, fixed_at + 12), table, &error));
  EXPECT_EQ(error, "field fixed[1] at byte " + std::to_string(fixed_at + 8) +
                       " needs 8 bytes but the message ends after " +
                       std::to_string(fixed_at + 12));
  ASSERT_TRUE(decoder.Decode(bytes, table, &error)) << error;
  EXPECT_EQ(table.size(), 2u);
  EXPECT_EQ(Number(table, "fixed[2]", 1), 0.3);
  EXPECT_EQ(Number(table, "wait.nsecs", 1), 500.0);
}

TEST(Ros1SerializationTest, IncompleteTypeCannotBeCompiled) {
  MessageRegistry registry;
  registry.AddDefinition("lab4_driver/Vectornav", "Header header\nsensor_msgs/Imu imu\n", "test");
  MessageTable table;
  EXPECT_THROW(Ros1Decoder(registry, "lab4_driver/Vectornav", table), Error);
}

TEST(Ros1SerializationTest, ColumnsOfAnotherDefinitionArePadded) {
  MessageRegistry old_registry;
  old_registry.AddDefinition("p/M", "float64 a\n", "test");
  MessageRegistry new_registry;
  new_registry.AddDefinition("p/M", "float64 a\nstring b\n", "test");
  MessageTable table;
  const Ros1Decoder old_decoder(old_registry, "p/M", table);
  const Ros1Decoder new_decoder(new_registry, "p/M", table);
  std::string error;
  ASSERT_TRUE(new_decoder.Decode(Bytes().Put<double>(1).Str("x").str(), table, &error));
  table.record_time_ns.push_back(1);
  ASSERT_TRUE(old_decoder.Decode(Bytes().Put<double>(2).str(), table, &error));
  table.record_time_ns.push_back(2);
  EXPECT_EQ(table.Find("a")->numbers, (std::vector<double>{1, 2}));
  EXPECT_EQ(table.Find("b")->texts, (std::vector<std::string>{"x", ""}));
}

}  // namespace
}  // namespace nav
