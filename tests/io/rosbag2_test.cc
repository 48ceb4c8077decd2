#include "nav/io/ros2/rosbag2.h"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <functional>

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <zstd.h>

#include "common/byte_writer.h"
#include "common/db3_blobs.h"
#include "common/test_support.h"
#include "io/ros2_test_tables.h"
#include "nav/core/error.h"
#include "nav/io/assembly/load.h"
#include "nav/io/file_bytes.h"
#include "nav/io/ros2/mcap.h"

namespace nav {
namespace {

namespace fs = std::filesystem;
using testing::FindTable;
using ::testing::HasSubstr;

using testing::ErrorOf;

bool HasWarning(const LogContents& contents, const std::string& code) {
  return std::any_of(contents.warnings.begin(), contents.warnings.end(),
                     [&](const Warning& w) { return w.code == code; });
}

double At(const MessageTable& table, const std::string& column, std::size_t row) {
  const Column* c = table.Find(column);
  return c == nullptr || row >= c->numbers.size() ? NAN : c->numbers[row];
}

double StampSeconds(const MessageTable& table, std::size_t row) {
  return At(table, "header.stamp.sec", row) + 1e-9 * At(table, "header.stamp.nanosec", row);
}

double MedianMagNorm(const MessageTable& table) {
  std::vector<double> norms;
  for (std::size_t row = 0; row < table.size(); ++row) {
    norms.push_back(std::hypot(At(table, "mag_field.magnetic_field.x", row),
                               At(table, "mag_field.magnetic_field.y", row),
                               At(table, "mag_field.magnetic_field.z", row)));
  }
  // The median as numpy computes it: the mean of the two middle values for an even count.
  std::sort(norms.begin(), norms.end());
  const std::size_t n = norms.size();
  return n % 2 == 1 ? norms[n / 2] : 0.5 * (norms[n / 2 - 1] + norms[n / 2]);
}

// ---------------------------------------------------------------------------------------------
// Real data: ramirez-adr (ROS2 Humble .db3, no message_definitions table, custom types).

TEST(Rosbag2RealTest, DrivingBagMatchesManifest) {
  NAV_REQUIRE_SHARED(folder, "ramirez-adr/LAB4/src/data/data_driving");
  NAV_REQUIRE_SHARED(msg, "ramirez-adr/msg");
  const LogContents contents = ReadRosbag2(folder, {msg});
  EXPECT_EQ(contents.format, "rosbag2-sqlite3");
  EXPECT_TRUE(contents.warnings.empty()) << contents.warnings.front().message;
  EXPECT_EQ(contents.skipped.Total(), 0u);
  const MessageTable* imu = FindTable(contents, "/imu");
  const MessageTable* gps = FindTable(contents, "/gps");
  ASSERT_NE(imu, nullptr);
  ASSERT_NE(gps, nullptr);
  EXPECT_EQ(imu->message_type, "imu_msg/msg/IMUmsg");
  EXPECT_EQ(gps->message_type, "gps_driver_msgs/msg/GpsMsg");
  ASSERT_EQ(imu->size(), 1258u);
  ASSERT_EQ(gps->size(), 1255u);
  // MANIFEST.md: record time and header stamp first/last values [s].
  EXPECT_NEAR(NanosToSeconds(imu->record_time_ns.front()), 1774632156.3001552, 1e-6);
  EXPECT_NEAR(NanosToSeconds(imu->record_time_ns.back()), 1774633413.3352096, 1e-6);
  EXPECT_NEAR(StampSeconds(*imu, 0), 1774632156.2990186, 1e-6);
  EXPECT_NEAR(StampSeconds(*imu, imu->size() - 1), 1774633413.3331027, 1e-6);
  EXPECT_NEAR(NanosToSeconds(gps->record_time_ns.front()), 1774632159.1042252, 1e-6);
  EXPECT_NEAR(NanosToSeconds(gps->record_time_ns.back()), 1774633413.1569471, 1e-6);
  // Magnetometer in tesla.
  EXPECT_NEAR(MedianMagNorm(*imu), 4.3942785522684416e-05, 1e-9);
  // Every column the manifest lists, with the ROS2 time names.
  for (const char* name :
       {"header.stamp.sec", "header.stamp.nanosec", "imu.orientation.w",
        "imu.orientation_covariance[8]", "imu.angular_velocity.z", "imu.linear_acceleration.x",
        "mag_field.header.stamp.nanosec", "mag_field.magnetic_field_covariance[0]"}) {
    EXPECT_NE(imu->Find(name), nullptr) << name;
  }
  const Column* raw = imu->Find("raw_imu_string");
  ASSERT_NE(raw, nullptr);
  ASSERT_EQ(raw->kind, Column::Kind::kText);
  EXPECT_EQ(raw->texts.front(),
            "$VNYMR,-168.021,+001.978,-001.345,-00.2535,+00.1247,+00.3931,+00.301,+00.256,-09.486,"
            "+00.000860,+00.000190,-00.000289*6C");
  for (const std::string& text : raw->texts) {
    ASSERT_EQ(text.rfind("$VNYMR,", 0), 0u) << text;
    ASSERT_EQ(text.find_first_of("\r\n"), std::string::npos) << text;
  }
  // GPS fields and ranges.
  const auto [lat_min, lat_max] = std::minmax_element(gps->Find("latitude")->numbers.begin(),
                                                      gps->Find("latitude")->numbers.end());
  EXPECT_NEAR(*lat_min, 42.33470833333334, 1e-9);
  EXPECT_NEAR(*lat_max, 42.342125, 1e-9);
  EXPECT_EQ(gps->Find("zone")->kind, Column::Kind::kText);
  EXPECT_NE(imu->message_definition.find("MSG: sensor_msgs/msg/Imu"), std::string::npos);
}

TEST(Rosbag2RealTest, CirclesBagHasTheLongGap) {
  NAV_REQUIRE_SHARED(folder, "ramirez-adr/LAB4/src/data/data_going_in_circles");
  NAV_REQUIRE_SHARED(msg, "ramirez-adr/msg");
  const LogContents contents = ReadRosbag2(folder, {msg});
  const MessageTable* imu = FindTable(contents, "/imu");
  const MessageTable* gps = FindTable(contents, "/gps");
  ASSERT_NE(imu, nullptr);
  ASSERT_NE(gps, nullptr);
  EXPECT_EQ(imu->size(), 222u);
  EXPECT_EQ(gps->size(), 221u);
  EXPECT_NEAR(NanosToSeconds(imu->record_time_ns.front()), 1774626939.0978026, 1e-6);
  EXPECT_NEAR(NanosToSeconds(imu->record_time_ns.back()), 1774631956.3059585, 1e-6);
  EXPECT_NEAR(StampSeconds(*imu, 0), 1774626939.097362, 1e-6);
  EXPECT_NEAR(StampSeconds(*imu, imu->size() - 1), 1774631956.305553, 1e-6);
  EXPECT_NEAR(NanosToSeconds(gps->record_time_ns.front()), 1774626939.9041886, 1e-6);
  EXPECT_NEAR(NanosToSeconds(gps->record_time_ns.back()), 1774631956.099021, 1e-6);
  TimeNs max_gap = 0;
  for (std::size_t i = 1; i < imu->size(); ++i) {
    max_gap = std::max(max_gap, imu->record_time_ns[i] - imu->record_time_ns[i - 1]);
  }
  EXPECT_NEAR(NanosToSeconds(max_gap), 4797.188, 2e-3);
  EXPECT_NEAR(MedianMagNorm(*imu), 5.4034824038297455e-05, 1e-9);
}

TEST(Rosbag2RealTest, DrivingBagAssemblesIntoADrive) {
  // The tables feed the format-neutral assembler: the Drive every later command consumes.
  NAV_REQUIRE_SHARED(folder, "ramirez-adr/LAB4/src/data/data_driving");
  NAV_REQUIRE_SHARED(msg, "ramirez-adr/msg");
  LoadOptions options;
  options.msg_paths = {msg};
  const Drive drive = AssembleDrive(ReadRosbag2(folder, options.msg_paths), options);
  EXPECT_EQ(drive.imu.size(), 1258u);
  EXPECT_EQ(drive.gps.size(), 1255u);
  EXPECT_TRUE(drive.metadata.HasWarning("imu-low-rate"));  // the manifest's 1 Hz IMU
  std::vector<double> norms;
  for (const ImuSample& sample : drive.imu.samples) {
    if (sample.has_mag()) norms.push_back(sample.mag_tesla.norm());
  }
  ASSERT_EQ(norms.size(), 1258u);
  std::sort(norms.begin(), norms.end());
  EXPECT_NEAR(0.5 * (norms[628] + norms[629]), 4.3942785522684416e-05, 1e-9);  // tesla
}

TEST(Rosbag2RealTest, SingleDb3FileAndMissingMsgPath) {
  NAV_REQUIRE_SHARED(db3, "ramirez-adr/LAB4/src/data/data_driving/data_driving_0.db3");
  NAV_REQUIRE_SHARED(msg, "ramirez-adr/msg");
  const LogContents contents = ReadRosbag2(db3, {msg});
  ASSERT_NE(FindTable(contents, "/imu"), nullptr);
  EXPECT_EQ(FindTable(contents, "/imu")->size(), 1258u);
  EXPECT_TRUE(HasWarning(contents, "rosbag2-single-file"));
  const std::string error = ErrorOf([&] { ReadRosbag2(db3, {}); });
  EXPECT_THAT(error, HasSubstr(db3));
  EXPECT_THAT(error, HasSubstr("--msg-path"));
  EXPECT_THAT(error, ::testing::AnyOf(HasSubstr("imu_msg/msg/IMUmsg"),
                                      HasSubstr("gps_driver_msgs/msg/GpsMsg")));
}

TEST(Rosbag2RealTest, Db3HeldInMemoryReadsLikeTheFile) {
  NAV_REQUIRE_SHARED(db3, "ramirez-adr/LAB4/src/data/data_driving/data_driving_0.db3");
  NAV_REQUIRE_SHARED(msg, "ramirez-adr/msg");
  std::ifstream in(db3, std::ios::binary);
  const FileBytes bytes("archive.zip:data_driving_0.db3",
                        std::string(std::istreambuf_iterator<char>(in), {}));
  const LogContents contents = ReadRosbag2Db3(bytes.view(), {msg});
  ASSERT_NE(FindTable(contents, "/imu"), nullptr);
  EXPECT_EQ(FindTable(contents, "/imu")->size(), 1258u);
  EXPECT_EQ(FindTable(contents, "/gps")->size(), 1255u);
  EXPECT_EQ(FindTable(contents, "/imu")->source_file, "archive.zip:data_driving_0.db3");
  // Cut in memory: the rows before the cut are kept (recovery mode), with a warning.
  const FileBytes cut("cut.db3", std::string(bytes.bytes().substr(0, bytes.bytes().size() / 2)));
  const LogContents half = ReadRosbag2Db3(cut.view(), {msg});
  std::size_t rows = 0;
  for (const MessageTable& table : half.tables) rows += table.size();
  EXPECT_GT(rows, 800u);
  EXPECT_LT(rows, 2513u);
  EXPECT_TRUE(HasWarning(half, "corrupt-database"));
  const FileBytes junk("junk.db3", std::string(5000, 'x'));
  EXPECT_THAT(ErrorOf([&] { ReadRosbag2Db3(junk.view(), {}); }), HasSubstr("junk.db3"));
}

// ---------------------------------------------------------------------------------------------
// Round trips with nav's writer.

TEST(Rosbag2Test, RoundTripOneFile) {
  const std::vector<MessageTable> tables = testing::ImuAndGpsTables(10);
  const std::string folder = testing::ScratchDir("Rosbag2Test.RoundTripOneFile") + "/bag";
  WriteRosbag2(folder, tables);
  EXPECT_TRUE(fs::exists(folder + "/metadata.yaml"));
  EXPECT_TRUE(fs::exists(folder + "/bag_0.db3"));
  const LogContents contents = ReadRosbag2(folder, {});
  EXPECT_TRUE(contents.warnings.empty()) << contents.warnings.front().message;
  ASSERT_EQ(contents.tables.size(), 2u);
  for (const MessageTable& expected : tables) {
    const MessageTable* actual = FindTable(contents, expected.topic);
    ASSERT_NE(actual, nullptr);
    EXPECT_EQ(actual->message_type, expected.message_type);
    testing::ExpectSameTable(expected, *actual);
  }
  const Rosbag2Metadata metadata = ParseRosbag2Metadata(
      [&] {
        std::ifstream in(folder + "/metadata.yaml");
        return std::string(std::istreambuf_iterator<char>(in), {});
      }(),
      "metadata.yaml");
  EXPECT_EQ(metadata.version, 5);
  EXPECT_EQ(metadata.storage_identifier, "sqlite3");
  EXPECT_EQ(metadata.message_count, 410u);
  ASSERT_EQ(metadata.topics.size(), 2u);
  EXPECT_EQ(metadata.topics[0].name, "/imu");
  EXPECT_EQ(metadata.topics[0].message_count, 400u);
}

TEST(Rosbag2Test, RoundTripSplitFilesWithMessageDefinitionsTable) {
  const std::vector<MessageTable> tables = testing::ImuAndGpsTables(10);
  const std::string folder = testing::ScratchDir("Rosbag2Test.Split") + "/split";
  Rosbag2WriteOptions options;
  options.max_messages_per_file = 150;
  options.write_message_definitions = true;
  WriteRosbag2(folder, tables, options);
  for (int i = 0; i < 3; ++i) {
    EXPECT_TRUE(fs::exists(folder + "/split_" + std::to_string(i) + ".db3")) << i;
  }
  EXPECT_FALSE(fs::exists(folder + "/split_3.db3"));
  const LogContents contents = ReadRosbag2(folder, {});
  EXPECT_EQ(contents.files.size(), 3u);
  EXPECT_TRUE(contents.warnings.empty()) << contents.warnings.front().message;
  for (const MessageTable& expected : tables) {
    const MessageTable* actual = FindTable(contents, expected.topic);
    ASSERT_NE(actual, nullptr);
    testing::ExpectSameTable(expected, *actual);
  }
}

TEST(Rosbag2Test, CustomTypeComesFromMessageDefinitionsOrMsgPath) {
  MessageTable table = testing::Ros2Table("/thing", "sensor_msgs/msg/Imu", 5, 1'000'000'000, 1000);
  // A custom type that nests a standard one.
  table.message_type = "my_pkg/msg/Thing";
  table.message_definition = "sensor_msgs/Imu imu\nstring note\n";
  table.columns.clear();
  table.record_time_ns = {1, 2, 3};
  table.GetOrAdd("imu.angular_velocity.z", Column::Kind::kNumber).numbers = {0.1, 0.2, 0.3};
  table.GetOrAdd("note", Column::Kind::kText).texts = {"a", "b", "c"};
  const std::string base = testing::ScratchDir("Rosbag2Test.CustomType");
  Rosbag2WriteOptions with_definitions;
  with_definitions.write_message_definitions = true;
  WriteRosbag2(base + "/iron", {table}, with_definitions);
  const LogContents iron = ReadRosbag2(base + "/iron", {});
  ASSERT_EQ(iron.tables.size(), 1u);
  EXPECT_EQ(iron.tables[0].Find("imu.angular_velocity.z")->numbers,
            (std::vector<double>{0.1, 0.2, 0.3}));
  EXPECT_EQ(iron.tables[0].Find("note")->texts, (std::vector<std::string>{"a", "b", "c"}));

  WriteRosbag2(base + "/humble", {table});
  const std::string error = ErrorOf([&] { ReadRosbag2(base + "/humble", {}); });
  EXPECT_THAT(error, HasSubstr("my_pkg/msg/Thing"));
  EXPECT_THAT(error, HasSubstr("--msg-path"));
  EXPECT_THAT(error, HasSubstr("humble_0.db3"));

  // With a decodable topic beside it, the custom one is skipped, counted and reported instead.
  std::vector<MessageTable> mixed = testing::ImuAndGpsTables(2);
  mixed.push_back(table);
  WriteRosbag2(base + "/mixed", mixed);
  const LogContents partial = ReadRosbag2(base + "/mixed", {});
  EXPECT_EQ(FindTable(partial, "/imu")->size(), 80u);
  EXPECT_EQ(FindTable(partial, "/thing"), nullptr);
  EXPECT_EQ(partial.skipped.Count("rosbag2-sqlite3: message of a type without definition"), 3u);
  ASSERT_TRUE(HasWarning(partial, "rosbag2-no-definition"));
  EXPECT_THAT(partial.warnings.back().message, HasSubstr("my_pkg/msg/Thing"));
  EXPECT_THAT(partial.warnings.back().message, HasSubstr("--msg-path"));

  fs::create_directories(base + "/msgs/my_pkg/msg");
  std::ofstream(base + "/msgs/my_pkg/msg/Thing.msg") << table.message_definition;
  const LogContents humble = ReadRosbag2(base + "/humble", {base + "/msgs"});
  ASSERT_EQ(humble.tables.size(), 1u);
  EXPECT_EQ(humble.tables[0].Find("note")->texts, (std::vector<std::string>{"a", "b", "c"}));
}

TEST(Rosbag2Test, McapStorageFolderIsReadThroughTheMcapReader) {
  const std::vector<MessageTable> tables = testing::ImuAndGpsTables(4);
  const std::string folder = testing::ScratchDir("Rosbag2Test.McapStorage");
  McapWriteOptions options;
  options.compression = "zstd";
  WriteMcap(folder + "/rec_0.mcap", tables, options);
  std::ofstream(folder + "/metadata.yaml") << "rosbag2_bagfile_information:\n"
                                              "  version: 8\n"
                                              "  storage_identifier: mcap\n"
                                              "  message_count: 164\n"
                                              "  topics_with_message_count:\n"
                                              "  - topic_metadata:\n"
                                              "      name: /imu\n"
                                              "      type: sensor_msgs/msg/Imu\n"
                                              "      serialization_format: cdr\n"
                                              "    message_count: 160\n"
                                              "  - topic_metadata:\n"
                                              "      name: /gps\n"
                                              "      type: sensor_msgs/msg/NavSatFix\n"
                                              "      serialization_format: cdr\n"
                                              "    message_count: 4\n"
                                              "  compression_format: ''\n"
                                              "  compression_mode: ''\n"
                                              "  relative_file_paths:\n"
                                              "  - rec_0.mcap\n";
  const LogContents contents = ReadRosbag2(folder, {});
  EXPECT_EQ(contents.format, "rosbag2-mcap");
  EXPECT_TRUE(contents.warnings.empty()) << contents.warnings.front().message;
  for (const MessageTable& expected : tables) {
    ASSERT_NE(FindTable(contents, expected.topic), nullptr);
    testing::ExpectSameTable(expected, *FindTable(contents, expected.topic));
  }
}

std::string ReadFile(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  return std::string(std::istreambuf_iterator<char>(in), {});
}

// Marks a recording as zstd-compressed in `mode` in its metadata.yaml (and renames files).
void SetCompression(const std::string& folder, const std::string& mode,
                    const std::string& old_file = "", const std::string& new_file = "") {
  std::string yaml = ReadFile(folder + "/metadata.yaml");
  const std::string format = "compression_format: \"\"\n  compression_mode: \"\"";
  const std::size_t at = yaml.find(format);
  ASSERT_NE(at, std::string::npos);
  yaml.replace(at, format.size(), "compression_format: zstd\n  compression_mode: " + mode);
  if (!old_file.empty()) {
    const std::size_t file_at = yaml.find("- " + old_file);
    ASSERT_NE(file_at, std::string::npos);
    yaml.replace(file_at + 2, old_file.size(), new_file);
  }
  std::ofstream(folder + "/metadata.yaml") << yaml;
}

// One zstd frame of `data`.
std::string Zstd(const std::string& data) {
  std::string packed(ZSTD_compressBound(data.size()), '\0');
  packed.resize(ZSTD_compress(packed.data(), packed.size(), data.data(), data.size(), 1));
  return packed;
}

TEST(Rosbag2Test, ZstdMessageAndFileCompressionAreRead) {
  const std::vector<MessageTable> tables = testing::ImuAndGpsTables(5);
  const std::string base = testing::ScratchDir("Rosbag2Test.Zstd");
  // MESSAGE mode: every blob one zstd frame (rewritten here through SQLite).
  WriteRosbag2(base + "/message", tables);
  testing::RewriteMessageBlobs(base + "/message/message_0.db3",
                               [](std::int64_t, const std::string& data) { return Zstd(data); });
  SetCompression(base + "/message", "MESSAGE");
  const LogContents message = ReadRosbag2(base + "/message", {});
  EXPECT_TRUE(message.warnings.empty()) << message.warnings.front().message;
  for (const MessageTable& expected : tables) {
    ASSERT_NE(FindTable(message, expected.topic), nullptr);
    testing::ExpectSameTable(expected, *FindTable(message, expected.topic));
  }

  // FILE mode: the whole .db3 compressed to .db3.zstd.
  WriteRosbag2(base + "/file", tables);
  const std::string db3 = ReadFile(base + "/file/file_0.db3");
  std::string packed(ZSTD_compressBound(db3.size()), '\0');
  packed.resize(ZSTD_compress(packed.data(), packed.size(), db3.data(), db3.size(), 3));
  std::ofstream(base + "/file/file_0.db3.zstd", std::ios::binary) << packed;
  fs::remove(base + "/file/file_0.db3");
  SetCompression(base + "/file", "FILE", "file_0.db3", "file_0.db3.zstd");
  const LogContents file = ReadRosbag2(base + "/file", {});
  EXPECT_TRUE(file.warnings.empty()) << file.warnings.front().message;
  for (const MessageTable& expected : tables) {
    ASSERT_NE(FindTable(file, expected.topic), nullptr);
    testing::ExpectSameTable(expected, *FindTable(file, expected.topic));
  }
  // A cut compressed file is a clear error naming it.
  std::ofstream(base + "/file/file_0.db3.zstd", std::ios::binary)
      << packed.substr(0, packed.size() / 2);
  EXPECT_THAT(ErrorOf([&] { ReadRosbag2(base + "/file", {}); }), HasSubstr("file_0.db3.zstd"));
}

TEST(Rosbag2Test, ZstdMessageClaimingAGibibyteIsSkippedWithoutAllocatingIt) {
  const std::vector<MessageTable> tables = testing::ImuAndGpsTables(5);
  const std::string folder = testing::ScratchDir("Rosbag2Test.ZstdClaim") + "/bag";
  WriteRosbag2(folder, tables);
  // MESSAGE mode; message 1's frame declares 1 GiB over 40 KB of raw data (within zstd's 32768:1
  // expansion, so only decompressing shows the data is not there).
  testing::RewriteMessageBlobs(folder + "/bag_0.db3", [](std::int64_t id, const std::string& data) {
    return id == 1 ? testing::ZstdFrameClaiming(std::uint64_t{1} << 30, 40000) : Zstd(data);
  });
  SetCompression(folder, "MESSAGE");
  testing::ExpectReadWithinBudget([&] { ReadRosbag2(folder, {}); });
  const LogContents contents = ReadRosbag2(folder, {});
  EXPECT_EQ(contents.skipped.Count("rosbag2-sqlite3: message not decompressible (zstd)"), 1u);
  EXPECT_EQ(FindTable(contents, "/imu")->size() + FindTable(contents, "/gps")->size(),
            tables[0].size() + tables[1].size() - 1);
}

// ---------------------------------------------------------------------------------------------
// Bad input.

TEST(Rosbag2Test, MissingMetadataYamlReadsTheDb3WithAWarning) {
  const std::string folder = testing::ScratchDir("Rosbag2Test.NoMetadata") + "/bag";
  Rosbag2WriteOptions options;
  options.max_messages_per_file = 100;
  WriteRosbag2(folder, testing::ImuAndGpsTables(5), options);
  fs::remove(folder + "/metadata.yaml");
  const LogContents contents = ReadRosbag2(folder, {});
  EXPECT_TRUE(HasWarning(contents, "rosbag2-no-metadata"));
  EXPECT_EQ(contents.files.size(), 3u);
  ASSERT_NE(FindTable(contents, "/imu"), nullptr);
  EXPECT_EQ(FindTable(contents, "/imu")->size(), 200u);
  EXPECT_EQ(FindTable(contents, "/gps")->size(), 5u);
}

TEST(Rosbag2Test, FolderWithNeitherMetadataNorDb3IsAClearError) {
  const std::string folder = testing::ScratchDir("Rosbag2Test.Empty");
  std::ofstream(folder + "/notes.txt") << "nothing here";
  const std::string error = ErrorOf([&] { ReadRosbag2(folder, {}); });
  EXPECT_THAT(error, HasSubstr(folder));
  EXPECT_THAT(error, HasSubstr("no metadata.yaml and no .db3"));
  EXPECT_THAT(ErrorOf([&] { ReadRosbag2(folder + "/absent", {}); }), HasSubstr("does not exist"));
}

TEST(Rosbag2Test, MetadataCountMismatchIsWarned) {
  const std::string folder = testing::ScratchDir("Rosbag2Test.Mismatch") + "/bag";
  WriteRosbag2(folder, testing::ImuAndGpsTables(2));
  std::ifstream in(folder + "/metadata.yaml");
  std::string yaml((std::istreambuf_iterator<char>(in)), {});
  in.close();
  const std::size_t at = yaml.find("message_count: 80");
  ASSERT_NE(at, std::string::npos);
  yaml.replace(at, 17, "message_count: 81");
  std::ofstream(folder + "/metadata.yaml") << yaml;
  const LogContents contents = ReadRosbag2(folder, {});
  EXPECT_TRUE(HasWarning(contents, "rosbag2-count-mismatch"));
  EXPECT_EQ(FindTable(contents, "/imu")->size(), 80u);
}

TEST(Rosbag2Test, TruncatedDb3KeepsReadableRowsOrFailsNamingTheFile) {
  const std::string folder = testing::ScratchDir("Rosbag2Test.Truncated") + "/bag";
  WriteRosbag2(folder, testing::ImuAndGpsTables(60));
  const std::string db3 = folder + "/bag_0.db3";
  std::ifstream in(db3, std::ios::binary);
  const std::string bytes((std::istreambuf_iterator<char>(in)), {});
  in.close();
  const std::size_t total = 60 * 41;
  for (const double fraction : {0.05, 0.3, 0.5, 0.7, 0.9, 0.99}) {
    const std::string cut_folder =
        folder + "_cut" + std::to_string(static_cast<int>(fraction * 100));
    fs::create_directories(cut_folder);
    fs::copy_file(folder + "/metadata.yaml", cut_folder + "/metadata.yaml");
    std::ofstream(cut_folder + "/bag_0.db3", std::ios::binary)
        << bytes.substr(0, static_cast<std::size_t>(fraction * static_cast<double>(bytes.size())));
    const LogContents contents = ReadRosbag2(cut_folder, {});
    std::size_t rows = 0;
    for (const MessageTable& table : contents.tables) rows += table.size();
    EXPECT_LT(rows, total) << fraction;
    // The messages table fills most of the file: the rows before the cut are kept.
    if (fraction >= 0.3) {
      EXPECT_GT(static_cast<double>(rows), 0.8 * fraction * static_cast<double>(total)) << fraction;
    }
    EXPECT_TRUE(HasWarning(contents, "corrupt-database")) << fraction;
    EXPECT_TRUE(HasWarning(contents, "rosbag2-count-mismatch")) << fraction;
  }
  // A file cut inside its first page is not a database at all: an error naming the file.
  const std::string tiny = folder + "_tiny";
  fs::create_directories(tiny);
  std::ofstream(tiny + "/bag_0.db3", std::ios::binary) << bytes.substr(0, 50);
  EXPECT_THAT(ErrorOf([&] { ReadRosbag2(tiny, {}); }), HasSubstr(tiny + "/bag_0.db3"));
}

TEST(Rosbag2MetadataTest, ReadsVersion8Fields) {
  const std::string yaml =
      "rosbag2_bagfile_information:\n"
      "  version: 8\n"
      "  storage_identifier: mcap\n"
      "  duration:\n"
      "    nanoseconds: 12\n"
      "  starting_time:\n"
      "    nanoseconds_since_epoch: 1700000000000000000\n"
      "  message_count: 3\n"
      "  topics_with_message_count:\n"
      "  - topic_metadata:\n"
      "      name: /imu  # comment\n"
      "      type: sensor_msgs/msg/Imu\n"
      "      serialization_format: cdr\n"
      "      offered_qos_profiles: ''\n"
      "      type_description_hash: RIHS01_abc\n"
      "    message_count: 3\n"
      "  compression_format: ''\n"
      "  compression_mode: ''\n"
      "  relative_file_paths:\n"
      "  - b_0.mcap\n"
      "  files:\n"
      "  - path: b_0.mcap\n"
      "    starting_time:\n"
      "      nanoseconds_since_epoch: 1700000000000000000\n"
      "    duration:\n"
      "      nanoseconds: 12\n"
      "    message_count: 3\n"
      "  custom_data: ~\n"
      "  ros_distro: jazzy\n";
  const Rosbag2Metadata metadata = ParseRosbag2Metadata(yaml, "m.yaml");
  EXPECT_EQ(metadata.version, 8);
  EXPECT_EQ(metadata.storage_identifier, "mcap");
  EXPECT_EQ(metadata.duration_ns, 12);
  EXPECT_EQ(metadata.starting_time_ns, 1700000000000000000);
  ASSERT_EQ(metadata.topics.size(), 1u);
  EXPECT_EQ(metadata.topics[0].name, "/imu");
  EXPECT_EQ(metadata.topics[0].message_count, 3u);
  EXPECT_EQ(metadata.relative_file_paths, (std::vector<std::string>{"b_0.mcap"}));
  EXPECT_THAT(ErrorOf([] { ParseRosbag2Metadata("other: 1\n", "x.yaml"); }),
              HasSubstr("x.yaml: line 1: expected a 'rosbag2_bagfile_information' map"));
  EXPECT_THAT(ErrorOf([] {
                ParseRosbag2Metadata("rosbag2_bagfile_information:\n  version: five\n", "y.yaml");
              }),
              HasSubstr("y.yaml: line 2"));
}

}  // namespace
}  // namespace nav
