#include "nav/io/codecs/message_definition.h"

#include <filesystem>
#include <fstream>
#include <string>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "common/test_support.h"
#include "nav/core/error.h"
#include "nav/io/codecs/checksums.h"
#include "nav/io/codecs/ros_standard_types.h"

namespace nav {
namespace {

using ::testing::HasSubstr;

using testing::ErrorOf;

TEST(Md5Test, MatchesRfc1321Vectors) {
  EXPECT_EQ(Md5Hex(""), "d41d8cd98f00b204e9800998ecf8427e");
  EXPECT_EQ(Md5Hex("a"), "0cc175b9c0f1b6a831c399e269772661");
  EXPECT_EQ(Md5Hex("abc"), "900150983cd24fb0d6963f7d28e17f72");
  EXPECT_EQ(Md5Hex("message digest"), "f96b697d7cb7938d525a2f31aaf161d0");
  EXPECT_EQ(Md5Hex("abcdefghijklmnopqrstuvwxyz"), "c3fcd3d76192e4007dfb496cca67e13b");
  EXPECT_EQ(Md5Hex("ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789"),
            "d174ab98d277d9f5a5611c2c9f419d9f");
  EXPECT_EQ(Md5Hex("1234567890123456789012345678901234567890123456789012345678901234567890123456"
                   "7890"),
            "57edf4a22be3c955ac49da2e2107b67a");
  EXPECT_EQ(Md5Hex("The quick brown fox jumps over the lazy dog"),
            "9e107d9d372bb6826bd81d3542a419d6");
}

TEST(MessageDefinitionTest, ParsesRos1BuiltInsArraysConstantsAndComments) {
  const MessageSpec spec = ParseMessageSpec("my_pkg/Thing",
                                            "# a comment line\n"
                                            "Header header   # trailing comment\n"
                                            "\n"
                                            "int32 X=1\n"
                                            "string NAME = hello # kept\n"
                                            "bool flag\n"
                                            "byte b\n"
                                            "char c\n"
                                            "time t\n"
                                            "duration d\n"
                                            "float64[9] covariance\n"
                                            "uint8[] blob\n"
                                            "Other other\n"
                                            "geometry_msgs/Vector3[2] vectors\r\n",
                                            RosDialect::kRos1, "test");
  EXPECT_EQ(spec.full_name, "my_pkg/Thing");
  ASSERT_EQ(spec.constants.size(), 2u);
  EXPECT_EQ(spec.constants[0].name, "X");
  EXPECT_EQ(spec.constants[0].value_text, "1");
  EXPECT_EQ(spec.constants[1].primitive, RosPrimitive::kString);
  EXPECT_EQ(spec.constants[1].value_text, "hello # kept");
  ASSERT_EQ(spec.fields.size(), 10u);
  EXPECT_EQ(spec.fields[0].primitive, RosPrimitive::kMessage);
  EXPECT_EQ(spec.fields[0].message_type, "std_msgs/Header");
  EXPECT_EQ(spec.fields[0].line, 2);
  EXPECT_EQ(spec.fields[1].primitive, RosPrimitive::kBool);
  EXPECT_EQ(spec.fields[2].primitive, RosPrimitive::kInt8);   // ROS1 byte
  EXPECT_EQ(spec.fields[3].primitive, RosPrimitive::kUint8);  // ROS1 char
  EXPECT_EQ(spec.fields[4].primitive, RosPrimitive::kTime);
  EXPECT_EQ(spec.fields[5].primitive, RosPrimitive::kDuration);
  EXPECT_EQ(spec.fields[6].array, RosArrayKind::kFixed);
  EXPECT_EQ(spec.fields[6].array_size, 9u);
  EXPECT_EQ(spec.fields[7].array, RosArrayKind::kVariable);
  EXPECT_EQ(spec.fields[8].message_type, "my_pkg/Other");  // same package
  EXPECT_EQ(spec.fields[9].message_type, "geometry_msgs/Vector3");
  EXPECT_EQ(spec.fields[9].array_size, 2u);
}

TEST(MessageDefinitionTest, ParsesRos2Dialect) {
  MessageRegistry registry(RosDialect::kRos2);
  registry.AddDefinition("my_pkg/msg/Fix",
                         "builtin_interfaces/msg/Time stamp\n"
                         "string<=8 name\n"
                         "wstring label\n"
                         "int32[<=5] values\n"
                         "float64 x 0.5\n"
                         "string s \"a#b\" # a real comment\n"
                         "byte b\n"
                         "uint8 MODE_A=1\n",
                         "test");
  const MessageSpec& spec = registry.Get("my_pkg/Fix");
  EXPECT_EQ(spec.full_name, "my_pkg/Fix");
  ASSERT_EQ(spec.fields.size(), 7u);
  EXPECT_EQ(spec.fields[0].message_type, "builtin_interfaces/Time");
  EXPECT_EQ(spec.fields[1].primitive, RosPrimitive::kString);
  EXPECT_EQ(spec.fields[1].string_bound, 8u);
  EXPECT_EQ(spec.fields[2].primitive, RosPrimitive::kWString);
  EXPECT_EQ(spec.fields[3].array, RosArrayKind::kBounded);
  EXPECT_EQ(spec.fields[3].array_size, 5u);
  EXPECT_EQ(spec.fields[4].default_value, "0.5");
  EXPECT_EQ(spec.fields[5].default_value, "\"a#b\"");
  EXPECT_EQ(spec.fields[6].primitive, RosPrimitive::kUint8);  // ROS2 byte is an octet
  ASSERT_EQ(spec.constants.size(), 1u);
  EXPECT_EQ(spec.constants[0].name, "MODE_A");
  // builtin_interfaces/Time is always known in ROS2: sec int32, nanosec uint32.
  EXPECT_NO_THROW(registry.CheckComplete("my_pkg/msg/Fix"));
  const MessageSpec& time = registry.Get("builtin_interfaces/msg/Time");
  ASSERT_EQ(time.fields.size(), 2u);
  EXPECT_EQ(time.fields[0].primitive, RosPrimitive::kInt32);
  EXPECT_EQ(time.fields[1].name, "nanosec");
}

TEST(MessageDefinitionTest, RejectsDialectMismatches) {
  EXPECT_THAT(ErrorOf([] { ParseMessageSpec("p/T", "time t\n", RosDialect::kRos2, "src"); }),
              HasSubstr("builtin_interfaces/Time"));
  EXPECT_THAT(ErrorOf([] { ParseMessageSpec("p/T", "int32[<=3] v\n", RosDialect::kRos1, "src"); }),
              HasSubstr("ROS2 syntax"));
  EXPECT_THAT(ErrorOf([] { ParseMessageSpec("p/T", "float64 x 0.0\n", RosDialect::kRos1, "src"); }),
              HasSubstr("default values are ROS2"));
  EXPECT_THAT(ErrorOf([] { ParseMessageSpec("p/T", "wstring w\n", RosDialect::kRos1, "src"); }),
              HasSubstr("ROS2-only"));
}

TEST(MessageDefinitionTest, ErrorsNameSourceLineAndType) {
  EXPECT_EQ(ErrorOf([] {
              ParseMessageSpec("p/T", "int32 a\n\nfloat64[x] b\n", RosDialect::kRos1, "bag.bag");
            }),
            "bag.bag: line 3: in p/T: bad array length in 'float64[x]'");
  EXPECT_THAT(ErrorOf([] { ParseMessageSpec("p/T", "int32\n", RosDialect::kRos1, "s"); }),
              HasSubstr("line 1: in p/T: expected 'TYPE NAME'"));
  EXPECT_THAT(
      ErrorOf([] { ParseMessageSpec("p/T", "int32 a\nint32 a\n", RosDialect::kRos1, "s"); }),
      HasSubstr("line 2: in p/T: field a defined twice"));
  EXPECT_THAT(ErrorOf([] { ParseMessageSpec("p/T", "int32 X=abc\n", RosDialect::kRos1, "s"); }),
              HasSubstr("not a valid int32"));
  EXPECT_THAT(ErrorOf([] { ParseMessageSpec("p/T", "time X=1\n", RosDialect::kRos1, "s"); }),
              HasSubstr("constants must be numbers"));
  EXPECT_THAT(ErrorOf([] { ParseMessageSpec("p/T", "a/b/c d\n", RosDialect::kRos1, "s"); }),
              HasSubstr("bad type name 'a/b/c'"));
}

TEST(MessageDefinitionTest, MissingTypeSaysWhatToDo) {
  MessageRegistry registry;
  registry.AddDefinition("lab4_driver/Vectornav", "Header header\nsensor_msgs/Imu imu\n", "bag");
  const std::string error = ErrorOf([&] { registry.CheckComplete("lab4_driver/Vectornav"); });
  EXPECT_THAT(error, HasSubstr("lab4_driver/Vectornav (field header, line 1) needs"));
  EXPECT_THAT(error, HasSubstr("std_msgs/Header is not defined"));
  EXPECT_THAT(error, HasSubstr("std_msgs/msg/Header.msg"));
  EXPECT_THAT(ErrorOf([&] { registry.Get("sensor_msgs/Imu"); }),
              HasSubstr("add a folder holding sensor_msgs/msg/Imu.msg"));
}

TEST(MessageDefinitionTest, RecursiveTypeIsAnError) {
  MessageRegistry registry;
  registry.AddDefinition("p/A", "B b\n", "s");
  registry.AddDefinition("p/B", "A a\n", "s");
  EXPECT_THAT(ErrorOf([&] { registry.CheckComplete("p/A"); }), HasSubstr("contains itself"));
}

TEST(MessageDefinitionTest, Ros1Md5SumsMatchRos) {
  const MessageRegistry registry = Ros1KnownTypes();
  EXPECT_EQ(registry.Ros1Md5("std_msgs/Header"), "2176decaecbce78abc3b96ef049fabed");
  EXPECT_EQ(registry.Ros1Md5("geometry_msgs/Vector3"), "4a842b65f413084dc2b10fb484ea7f17");
  EXPECT_EQ(registry.Ros1Md5("geometry_msgs/Quaternion"), "a779879fadf0160734f906b8c19c7004");
  EXPECT_EQ(registry.Ros1Md5("sensor_msgs/Imu"), "6a62c6daae103f4ff57a132d6f95cec2");
  EXPECT_EQ(registry.Ros1Md5("sensor_msgs/MagneticField"), "2f3b0b43eed0c9501de0fa3ff89a45aa");
  EXPECT_EQ(registry.Ros1Md5("sensor_msgs/NavSatStatus"), "331cdbddfa4bc96ffc3b9ad98900a54c");
  EXPECT_EQ(registry.Ros1Md5("sensor_msgs/NavSatFix"), "2d3a8cd499b9b4a0249fb98fd05cfa48");
  // The custom types as the real patel-avish bag's connection headers give them.
  EXPECT_EQ(registry.Ros1Md5("lab4_driver/Vectornav"), "79e0ef590b4e3298e715692ed121bb90");
  EXPECT_EQ(registry.Ros1Md5("lab4_driver/gps_msg"), "8c0e63911e1780ab6e5fd7278919a377");
}

TEST(MessageDefinitionTest, FullDefinitionListsDependenciesInRosOrder) {
  const MessageRegistry registry = Ros1KnownTypes();
  EXPECT_EQ(
      registry.Dependencies("lab4_driver/Vectornav"),
      (std::vector<std::string>{"std_msgs/Header", "sensor_msgs/Imu", "geometry_msgs/Quaternion",
                                "geometry_msgs/Vector3", "sensor_msgs/MagneticField"}));
  const std::string text = registry.Ros1FullDefinition("lab4_driver/Vectornav");
  EXPECT_EQ(text.rfind("Header header\nsensor_msgs/Imu imu\n", 0), 0u);
  EXPECT_THAT(text, HasSubstr("\n" + std::string(80, '=') + "\nMSG: std_msgs/Header\n"));
  // Parsing the rendered text gives back the same types, texts and MD5.
  MessageRegistry parsed;
  parsed.AddConnectionDefinition("lab4_driver/Vectornav", text, "connection");
  EXPECT_EQ(parsed.Ros1FullDefinition("lab4_driver/Vectornav"), text);
  EXPECT_EQ(parsed.Ros1Md5("lab4_driver/Vectornav"), registry.Ros1Md5("lab4_driver/Vectornav"));
  EXPECT_EQ(parsed.Get("sensor_msgs/Imu").text, registry.Get("sensor_msgs/Imu").text);
}

TEST(MessageDefinitionTest, ConnectionDefinitionWithoutBlankLinesAndErrorsOnTheRightLine) {
  // As in real bags: a section may end right before the separator line.
  const std::string text = "Header h\nV v\n" + std::string(80, '=') +
                           "\nMSG: std_msgs/Header\nuint32 seq\ntime stamp\nstring frame_id\n" +
                           std::string(80, '=') + "\nMSG: p/V\nfloat64 x\nfloat64 y";
  MessageRegistry registry;
  registry.AddConnectionDefinition("p/M", text, "conn");
  EXPECT_EQ(registry.Get("p/V").fields.size(), 2u);
  EXPECT_EQ(registry.Ros1Md5("std_msgs/Header"), "2176decaecbce78abc3b96ef049fabed");
  // A bad line in the last section is reported with its line in the whole text.
  const std::string bad = "V v\n" + std::string(80, '=') + "\nMSG: p/V\nfloat64 x\nfloat64[ y\n";
  EXPECT_THAT(ErrorOf([&] { MessageRegistry().AddConnectionDefinition("p/M", bad, "conn"); }),
              HasSubstr("conn: line 5: in p/V:"));
  const std::string no_msg = "V v\n" + std::string(80, '=') + "\nfloat64 x\n";
  EXPECT_THAT(ErrorOf([&] { MessageRegistry().AddConnectionDefinition("p/M", no_msg, "conn"); }),
              HasSubstr("conn: line 3: in the definition of p/M: expected 'MSG: pkg/Type'"));
}

TEST(MessageDefinitionTest, LoadsTypesFromAWorkspace) {
  const std::string dir = testing::ScratchDir("MessageDefinitionTest.LoadsTypesFromAWorkspace");
  const auto write = [&](const std::string& relative, const std::string& text) {
    const std::filesystem::path path = std::filesystem::path(dir) / relative;
    std::filesystem::create_directories(path.parent_path());
    std::ofstream(path) << text;
  };
  write("my_pkg/msg/Outer.msg", "Header header\nInner inner\nother_pkg/Leaf leaf\n");
  write("my_pkg/msg/Inner.msg", "float64 a\n");
  write("share/other_pkg/msg/Leaf.msg", "int32 b\n");
  write("std_msgs/msg/Header.msg", "uint32 seq\ntime stamp\nstring frame_id\n");
  MessageRegistry registry;
  const MessageSpec& outer = registry.LoadFromPaths("my_pkg/Outer", {dir});
  EXPECT_EQ(outer.fields.size(), 3u);
  EXPECT_NE(registry.Find("other_pkg/Leaf"), nullptr);
  EXPECT_EQ(registry.Ros1Md5("std_msgs/Header"), "2176decaecbce78abc3b96ef049fabed");
  const std::string error = ErrorOf([&] { MessageRegistry().LoadFromPaths("my_pkg/Nope", {dir}); });
  EXPECT_THAT(error, HasSubstr("no my_pkg/msg/Nope.msg was found"));
  EXPECT_THAT(error, HasSubstr("add a folder holding my_pkg/msg/Nope.msg"));
}

}  // namespace
}  // namespace nav
