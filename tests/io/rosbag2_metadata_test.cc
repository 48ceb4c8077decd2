// metadata.yaml through yaml-cpp: what ParseRosbag2Metadata makes of YAML that rosbag2 writes in
// several styles, and that every error names the file and the line.
#include <string>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "common/test_support.h"
#include "nav/core/error.h"
#include "nav/io/ros2/rosbag2.h"

namespace nav {
namespace {

using testing::ErrorOf;
using ::testing::HasSubstr;

// GIVEN the same metadata in flow style, quoted scalars, comments and lists at the key's
// indentation, WHEN parsed, THEN every field nav reads has its value.
TEST(Rosbag2MetadataTest, ReadsFlowQuotedAndCommentedStyles) {
  const Rosbag2Metadata metadata = ParseRosbag2Metadata(
      "# written by hand\n"
      "rosbag2_bagfile_information:\n"
      "  version: 5  # trailing comment\n"
      "  storage_identifier: \"sqlite3\"\n"
      "  duration: {nanoseconds: 42}\n"
      "  starting_time:\n"
      "    nanoseconds_since_epoch: '1700000000000000001'\n"
      "  message_count: 7\n"
      "  relative_file_paths: [a_0.db3, 'a_1.db3']\n"
      "  topics_with_message_count:\n"
      "    - topic_metadata: {name: /gps, type: sensor_msgs/msg/NavSatFix,\n"
      "        serialization_format: cdr}\n"
      "      message_count: 7\n"
      "  compression_format: zstd\n"
      "  compression_mode: ~\n",
      "m.yaml");
  EXPECT_EQ(metadata.version, 5);
  EXPECT_EQ(metadata.storage_identifier, "sqlite3");
  EXPECT_EQ(metadata.duration_ns, 42);
  EXPECT_EQ(metadata.starting_time_ns, 1700000000000000001);
  EXPECT_EQ(metadata.message_count, 7u);
  EXPECT_EQ(metadata.relative_file_paths, (std::vector<std::string>{"a_0.db3", "a_1.db3"}));
  ASSERT_EQ(metadata.topics.size(), 1u);
  EXPECT_EQ(metadata.topics[0].name, "/gps");
  EXPECT_EQ(metadata.topics[0].type, "sensor_msgs/msg/NavSatFix");
  EXPECT_EQ(metadata.topics[0].serialization_format, "cdr");
  EXPECT_EQ(metadata.topics[0].message_count, 7u);
  EXPECT_EQ(metadata.compression_format, "zstd");
  EXPECT_EQ(metadata.compression_mode, "");
}

TEST(Rosbag2MetadataTest, ErrorsNameTheFileAndLine) {
  // A double-quoted scalar left open runs to the end of the text.
  EXPECT_THAT(ErrorOf([] {
                ParseRosbag2Metadata("rosbag2_bagfile_information:\n  version: \"open\n", "z.yaml");
              }),
              HasSubstr("z.yaml: line 2: expected an unsigned integer for version"));
  // YAML that does not parse: yaml-cpp's message, at its line and column.
  EXPECT_THAT(ErrorOf([] {
                ParseRosbag2Metadata("rosbag2_bagfile_information:\n  a: 1\n b: 2\n", "i.yaml");
              }),
              HasSubstr("i.yaml: line 3: YAML: end of map not found, column 2"));
  // YAML that parses but is not what rosbag2 writes.
  EXPECT_THAT(ErrorOf([] { ParseRosbag2Metadata("just text\n", "w.yaml"); }),
              HasSubstr("w.yaml: line 1: expected a 'rosbag2_bagfile_information' map"));
  EXPECT_THAT(ErrorOf([] {
                ParseRosbag2Metadata(
                    "rosbag2_bagfile_information:\n  version: 5\n  message_count: -3\n", "n.yaml");
              }),
              HasSubstr("n.yaml: line 3: expected an unsigned integer for message_count, found "
                        "'-3'"));
  EXPECT_THAT(ErrorOf([] {
                ParseRosbag2Metadata(
                    "rosbag2_bagfile_information:\n  version: 5\n"
                    "  topics_with_message_count:\n  - 3\n",
                    "t.yaml");
              }),
              HasSubstr("t.yaml: line 4: expected 'topic_metadata'"));
  EXPECT_THAT(ErrorOf([] {
                ParseRosbag2Metadata("rosbag2_bagfile_information:\n  version: 12\n", "v.yaml");
              }),
              HasSubstr("v.yaml: line 2: metadata version 12 is not a rosbag2 metadata version"));
}

TEST(Rosbag2MetadataTest, DeepNestingIsAnErrorNotAStackOverflow) {
  // 30,000 levels of "- - - ..." (60 KB) and of "[[[...": yaml-cpp's depth guard stops them (at 500
  // levels).
  std::string block, flow;
  for (int i = 0; i < 30000; ++i) block += "- ";
  for (int i = 0; i < 30000; ++i) flow += "[";
  for (const std::string& deep : {block + "x\n", "a: " + flow}) {
    EXPECT_THAT(ErrorOf([&] { ParseRosbag2Metadata(deep, "deep.yaml"); }),
                ::testing::AllOf(HasSubstr("deep.yaml: line 1: YAML: collections nested "),
                                 HasSubstr(" levels deep, more than yaml-cpp reads")));
  }
}

}  // namespace
}  // namespace nav
