// `nav inspect` through its command function: the text and JSON reports name counts, rates,
// clocks, units and every quirk; file errors are nav::Error (main prints them, exits 1).
#include <gtest/gtest.h>

#include <algorithm>
#include <fstream>
#include <iomanip>

#include <nlohmann/json.hpp>

#include "command.h"
#include "commands.h"
#include "common/command_output.h"
#include "common/test_support.h"
#include "nav/core/error.h"

namespace nav::cli {

namespace {

std::string Inspect(const std::vector<std::string>& args, int* status = nullptr) {
  return testing::CommandOutput(RunInspect, args, status);
}

bool Contains(const std::string& text, const std::string& part) {
  return text.find(part) != std::string::npos;
}

// An IMU file (80 rows at 40 Hz) and a GPS file (3 fixes at 1 Hz) that overlap in time.
void WriteImuAndGps(const std::string& dir, int fix_quality) {
  std::ofstream imu(dir + "/imu.csv");
  imu << std::fixed << std::setprecision(3) << "t,ax,ay,az,gx,gy,gz\n";
  for (int i = 0; i < 80; ++i) {
    imu << 1710601200.0 + 0.025 * i << ",0.1,0.2,-9.8,0.01,0.02,0.03\n";
  }
  std::ofstream gps(dir + "/gps.csv");
  gps << std::fixed << std::setprecision(3) << "t,lat,lon,fix_quality\n";
  for (int i = 0; i < 3; ++i)
    gps << 1710601200.0 + i << ",42.3369,-71.0896," << fix_quality << "\n";
}

std::vector<std::string> Keys(const nlohmann::ordered_json& object) {
  std::vector<std::string> keys;
  for (const auto& item : object.items()) keys.push_back(item.key());
  return keys;
}

// GIVEN an IMU and a GPS file, WHEN inspected with --json, THEN the output is one JSON object
// whose keys, in order, and values are the report's; each file alone (--recordings each) gives an
// array of two such objects, the missing stream null.
TEST(Inspect, JsonReportHasTheDocumentedKeysAndValues) {
  const std::string dir = testing::ScratchDir("Inspect.Json");
  WriteImuAndGps(dir, 1);
  const auto json =
      nlohmann::ordered_json::parse(Inspect({dir + "/imu.csv", dir + "/gps.csv", "--json"}));
  ASSERT_TRUE(json.is_object()) << json.dump(2);
  EXPECT_EQ(Keys(json),
            (std::vector<std::string>{"source_files", "format", "tables", "imu", "gps", "units",
                                      "mounting", "frame", "segments", "skipped", "warnings"}));
  EXPECT_EQ(json["source_files"].size(), 2u);
  EXPECT_EQ(json["imu"]["count"], 80);
  EXPECT_NEAR(json["imu"]["rate_hz"].get<double>(), 40.0, 0.5);
  EXPECT_EQ(Keys(json["imu"]),
            (std::vector<std::string>{"topic", "message_type", "source_files", "count", "rate_hz",
                                      "duration_s", "start_ns", "start_utc", "clock",
                                      "clock_reason", "gaps"}));
  EXPECT_EQ(json["imu"]["start_ns"].get<std::int64_t>(), 1710601200000000000);
  EXPECT_EQ(json["imu"]["start_utc"], "2024-03-16 15:00:00.000 UTC");
  EXPECT_EQ(json["gps"]["count"], 3);
  EXPECT_TRUE(json["gps"]["gaps"].is_array());
  EXPECT_EQ(Keys(json["units"]), (std::vector<std::string>{"magnetometer", "gyro"}));
  EXPECT_TRUE(json["skipped"].is_object());
  for (const auto& table : json["tables"]) {
    EXPECT_EQ(Keys(table), (std::vector<std::string>{"source_file", "topic", "message_type",
                                                     "messages", "columns"}));
  }

  const auto each = nlohmann::ordered_json::parse(
      Inspect({dir + "/imu.csv", dir + "/gps.csv", "--json", "--recordings", "each"}));
  ASSERT_TRUE(each.is_array());
  ASSERT_EQ(each.size(), 2u);
  EXPECT_EQ(each[0]["imu"]["count"], 80);
  EXPECT_TRUE(each[0]["gps"].is_null());
  EXPECT_TRUE(each[1]["imu"].is_null());
  EXPECT_EQ(each[1]["gps"]["count"], 3);
}

// GIVEN an IMU-only and a GPS-only file, WHEN their times overlap, THEN --recordings auto merges
// them as --recordings one does (one report, the same); WHEN the GPS file is an hour later, THEN
// they are two recordings, each as --recordings each reports it.
TEST(Inspect, ImuAndGpsFilesAreOneRecordingOnlyWhenTheirTimesOverlap) {
  const std::string dir = testing::ScratchDir("Inspect.Pair");
  WriteImuAndGps(dir, 1);
  const std::vector<std::string> files = {dir + "/imu.csv", dir + "/gps.csv"};
  const auto inspect = [&files](const std::string& recordings) {
    std::vector<std::string> args = files;
    args.insert(args.end(), {"--json", "--recordings", recordings});
    return Inspect(args);
  };
  EXPECT_EQ(inspect("auto"), inspect("one"));
  std::ofstream gps(dir + "/gps.csv");
  gps << std::fixed << std::setprecision(3) << "t,lat,lon,fix_quality\n";
  for (int i = 0; i < 3; ++i) gps << 1710604800.0 + i << ",42.3369,-71.0896,1\n";
  gps.close();
  const auto json = nlohmann::ordered_json::parse(inspect("auto"));
  ASSERT_TRUE(json.is_array()) << json.dump(2);
  ASSERT_EQ(json.size(), 2u);
  EXPECT_EQ(json[0]["imu"]["count"], 80);
  EXPECT_TRUE(json[0]["gps"].is_null());
  EXPECT_EQ(json[1]["gps"]["count"], 3);
  EXPECT_EQ(inspect("auto"), inspect("each"));
}

TEST(Inspect, FileErrorsThrowNamingTheFile) {
  const std::string dir = testing::ScratchDir("Inspect.Errors");
  std::ofstream(dir + "/empty.csv");
  try {
    Inspect({dir + "/empty.csv"});
    FAIL() << "expected an error";
  } catch (const Error& error) {
    EXPECT_TRUE(Contains(error.what(), "empty.csv")) << error.what();
  }
  EXPECT_THROW(Inspect({}), Error);
}

// GIVEN an IMU file and a GPS file whose every fix has quality 0 (a receiver without a fix),
// WHEN inspected together, THEN each is reported (the GPS file holds no time range, so it is a
// recording of its own) with the skipped fixes counted; it used to crash (SIGSEGV) while grouping.
TEST(Inspect, FileWhoseOnlyStreamLostEveryRowIsReportedNotACrash) {
  const std::string dir = testing::ScratchDir("Inspect.AllSkipped");
  WriteImuAndGps(dir, 0);
  int status = -1;
  const std::string text = Inspect({dir + "/imu.csv", dir + "/gps.csv"}, &status);
  EXPECT_EQ(status, 0);
  EXPECT_TRUE(Contains(text, "3 gps: fix quality 0")) << text;
  EXPECT_TRUE(Contains(text, "[no-gps]")) << text;
  EXPECT_TRUE(Contains(text, "count 80")) << text;
}

TEST(InspectRealData, AmpomahCirclesReportsManifestNumbersAndQuirks) {
  NAV_REQUIRE_SHARED(imu, "ampomah-i/LAB4/Analysis/data_going_in_circles/imu.csv");
  NAV_REQUIRE_SHARED(gnss, "ampomah-i/LAB4/Analysis/data_going_in_circles/gnss.csv");
  int status = -1;
  const std::string text = Inspect({imu, gnss}, &status);
  EXPECT_EQ(status, 0);
  EXPECT_TRUE(Contains(text, "count 6982, rate 40.01 Hz, duration 174.52 s")) << text;
  EXPECT_TRUE(Contains(text, "count 175, rate 1.00 Hz, duration 174.00 s")) << text;
  EXPECT_TRUE(Contains(text, "clock: header.stamp")) << text;
  EXPECT_TRUE(Contains(text, "clock: record time")) << text;
  EXPECT_TRUE(Contains(text, "magnetometer gauss -> tesla")) << text;
  for (const char* code :
       {"[clock-nsecs-holds-seconds]", "[clock-record-bunched]", "[clock-seconds-since-midnight]",
        "[clock-off-by-days]", "[mag-unit-gauss]", "[onboard-quaternion-degrees]"}) {
    EXPECT_TRUE(Contains(text, code)) << code;
  }
  const std::string json = Inspect({imu, gnss, "--json"});
  EXPECT_TRUE(Contains(json, "\"count\": 6982")) << json;
  EXPECT_TRUE(Contains(json, "\"count\": 175"));
  EXPECT_TRUE(Contains(json, "\"magnetometer\": \"gauss\""));
  EXPECT_TRUE(Contains(json, "\"code\": \"clock-nsecs-holds-seconds\""));
}

TEST(InspectRealData, AmpomahDrivingGnss) {
  NAV_REQUIRE_SHARED(gnss, "ampomah-i/LAB4/Analysis/data_driving/gnss.csv");
  const std::string text = Inspect({gnss});
  EXPECT_TRUE(Contains(text, "count 868, rate 1.00 Hz, duration 867.00 s")) << text;
  EXPECT_TRUE(Contains(text, "[no-imu]")) << text;
}

TEST(InspectRealData, PatelDonutZip) {
  NAV_REQUIRE_SHARED(zip, "patel-avish/LAB4/Data/donut.zip");
  const std::string text = Inspect({zip});
  EXPECT_TRUE(Contains(text, "/imu (lab4_driver/Vectornav): 6206 messages")) << text;
  EXPECT_TRUE(Contains(text, "count 6206, rate 40.01 Hz, duration 155.14 s")) << text;
  EXPECT_TRUE(Contains(text, "count 156, rate 1.00 Hz, duration 155.01 s")) << text;
  EXPECT_TRUE(Contains(text, "magnetometer gauss -> tesla")) << text;
  EXPECT_TRUE(Contains(text, "[clock-seconds-since-midnight]")) << text;
  EXPECT_TRUE(Contains(text, "[clock-record-bunched]")) << text;
}

TEST(InspectRealData, RamirezDb3Folders) {
  NAV_REQUIRE_SHARED(circles, "ramirez-adr/LAB4/src/data/data_going_in_circles");
  NAV_REQUIRE_SHARED(driving, "ramirez-adr/LAB4/src/data/data_driving");
  NAV_REQUIRE_SHARED(msg, "ramirez-adr/msg");
  const std::string text = Inspect({circles, driving, "--msg-path", msg});
  EXPECT_TRUE(Contains(text, "count 222, rate 1.00 Hz, duration 5017.21 s")) << text;
  EXPECT_TRUE(Contains(text, "count 221, rate 1.00 Hz")) << text;
  EXPECT_TRUE(Contains(text, "segments: 2")) << text;
  EXPECT_TRUE(Contains(text, "4797.189 s after")) << text;
  EXPECT_TRUE(Contains(text, "count 1258, rate 1.00 Hz, duration 1257.03 s")) << text;
  EXPECT_TRUE(Contains(text, "count 1255, rate 1.00 Hz, duration 1254.05 s")) << text;
  EXPECT_TRUE(Contains(text, "magnetometer tesla -> tesla")) << text;
  EXPECT_TRUE(Contains(text, "[imu-low-rate] IMU LOW RATE")) << text;
  EXPECT_TRUE(Contains(text, "[recording-segments]")) << text;
  // Two recordings (each file holds IMU and GPS): two reports, not one merged.
  std::size_t reports = 0;
  for (std::size_t at = text.find("log: "); at != std::string::npos;
       at = text.find("\nlog: ", at + 1)) {
    ++reports;
  }
  EXPECT_EQ(reports, 2u);
  EXPECT_NE(
      Inspect({circles, driving, "--msg-path", msg, "--recordings", "one"}).find("segments: 3"),
      std::string::npos);
}

}  // namespace
}  // namespace nav::cli
