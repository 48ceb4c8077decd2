// `nav closed-form` through its command function: options, config file, printed metrics, files.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

#include "command.h"
#include "commands.h"
#include "common/command_output.h"
#include "common/test_support.h"
#include "nav/core/error.h"

namespace nav::cli {

namespace {

std::string ClosedForm(const std::vector<std::string>& args, int* status) {
  return testing::CommandOutput(RunClosedForm, args, status);
}

TEST(ClosedFormCommand, UnknownChoiceNamesTheOptionAndTheValues) {
  int status = -1;
  try {
    ClosedForm({"--cf-mode", "bogus", "--out", "x"}, &status);
    FAIL() << "expected nav::Error";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("--cf-mode: unknown value 'bogus' (expected report, "
                                         "first-order)"),
              std::string::npos)
        << e.what();
  }
  EXPECT_THROW(ClosedForm({"--out", "x"}, &status), Error);  // neither --drive nor --calibration
}

TEST(ClosedFormCommand, AmpomahCirclesWithConfigFile) {
  NAV_REQUIRE_SHARED(imu, "ampomah-i/LAB4/Analysis/data_going_in_circles/imu.csv");
  NAV_REQUIRE_SHARED(gnss, "ampomah-i/LAB4/Analysis/data_going_in_circles/gnss.csv");
  const std::string dir = testing::ScratchDir("ClosedFormCommand");
  {
    std::ofstream config(dir + "/closed-form.cfg");
    config << "cf-mode = first-order\noutage-durations = 30\noutage-durations = 90\n";
  }
  int status = -1;
  const std::string text =
      ClosedForm({"--calibration", imu, "--calibration", gnss, "--drive", imu, "--drive", gnss,
                  "--out", dir + "/out", "--config", dir + "/closed-form.cfg"},
                 &status);
  EXPECT_EQ(status, 0);
  EXPECT_NE(text.find("Metrics"), std::string::npos) << text;
  EXPECT_NE(text.find("circles_cv"), std::string::npos) << text;
  EXPECT_NE(text.find("outage_90s_mean"), std::string::npos) << text;  // from the config file
  EXPECT_EQ(text.find("outage_120s_mean"), std::string::npos) << text;
  for (const char* file :
       {"calibration.csv", "yaw.csv", "forward_velocity.csv", "gps.csv", "gps_velocity.csv",
        "lateral.csv", "dead_reckoning.csv", "constants.csv", "metrics.csv", "warnings.txt",
        "trajectory_dead_reckoning.tum", "trajectory_gps.tum"}) {
    EXPECT_TRUE(std::filesystem::exists(dir + "/out/" + file)) << file;
  }
}

// One "[ i/5] stage  seconds s  detail" line per stage of nav closed-form, in order: the
// pipeline's steps are timed apart from loading, metrics and files.
void ExpectStageLines(const std::string& output) {
  const char* stages[] = {"load calibration", "load drive", "closed-form steps",
                          "metrics and GPS outages", "files"};
  std::size_t from = 0;
  for (int i = 0; i < 5; ++i) {
    const std::string head = "[ " + std::to_string(i + 1) + "/5] " + stages[i];
    const std::size_t at = output.find(head, from);
    ASSERT_NE(at, std::string::npos) << head << "\n" << output;
    const std::string line = output.substr(at, output.find('\n', at) - at);
    const double seconds = std::stod(line.substr(head.size()));
    EXPECT_GE(seconds, 0.0) << line;
    EXPECT_NE(line.find(" s  "), std::string::npos) << line;
    from = at + head.size();
  }
  EXPECT_NE(output.find("13 files\n"), std::string::npos) << output;
  // The steps' line gives their wall and CPU time in ms (finer than the stage column).
  const std::size_t steps = output.find("closed-form steps");
  const std::size_t wall = output.find("  wall ", steps);
  ASSERT_NE(wall, std::string::npos) << output;
  EXPECT_LT(wall, output.find('\n', steps)) << output;
  EXPECT_GE(std::stod(output.substr(wall + 7)), 0.0);
  EXPECT_NE(output.find(" ms, CPU ", wall), std::string::npos) << output;
}

// GIVEN one bag holding two recordings an hour apart (nav simulate --quirk hour-gap), WHEN its
// first is given as the calibration and its second as the drive (--calibration-segment 1
// --drive-segment 2), THEN each role loads only its own segment, every stage prints its timed
// line, and a segment beyond the log's is an error naming the options.
TEST(ClosedFormCommand, CalibrationAndDriveFromTheSegmentsOfOneLog) {
  const std::string dir = testing::ScratchDir("ClosedFormSegments");
  const std::string route = dir + "/route.txt";
  std::ofstream(route) << "yaw_deg 0\nspeed 10\nstop 6\nstraight 150\nturn left 15 90\n"
                          "straight 100\nstop 12\nturn right 15 90\nstraight 150\nstop 6\n";
  testing::CommandOutput(RunSimulate, {"--route", route, "--quirk", "hour-gap", "--seed", "7",
                                       "--out", dir, "--name", "both"});
  const std::string log = dir + "/both.bag";
  int status = -1;
  const std::string output =
      ClosedForm({"--calibration", log, "--calibration-segment", "1", "--drive", log,
                  "--drive-segment", "2", "--out", dir + "/out"},
                 &status);
  EXPECT_EQ(status, 0);
  EXPECT_NE(output.find("warning (calibration log) segment-selected: recording segment 1 of 2"),
            std::string::npos)
      << output;
  EXPECT_NE(output.find("warning (drive log) segment-selected: recording segment 2 of 2"),
            std::string::npos)
      << output;
  ExpectStageLines(output);
  const std::string error = testing::ErrorOf([&] {
    ClosedForm({"--drive", log, "--drive-segment", "3", "--out", dir + "/out"}, &status);
  });
  EXPECT_NE(error.find("recording segment 3 (--segment, --calibration-segment or "
                       "--drive-segment): expected 0 (the whole log) or 1..2"),
            std::string::npos)
      << error;
}

}  // namespace
}  // namespace nav::cli
