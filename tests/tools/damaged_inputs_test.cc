// Damaged and unusual inputs through the commands (docs/loading.md, "Damaged and unusual
// inputs"): every case ends in a clear error naming the files and what was expected, or in a
// counted, reported skip; never a crash or a misleading message from deep inside a pipeline.
#include <gtest/gtest.h>

#include <fstream>
#include <iomanip>
#include <sstream>
#include <string>
#include <vector>

#include "commands.h"
#include "common/command_output.h"
#include "common/test_support.h"
#include "nav/core/error.h"

namespace nav {
namespace {

// An IMU CSV of `rows` rows at 40 Hz whose accelerometer x is `accel_x` (e.g. "nan") and a GPS
// CSV of 20 fixes at 1 Hz over the same time.
std::vector<std::string> WriteDrive(const std::string& dir, int rows, const std::string& accel_x) {
  std::ofstream imu(dir + "/imu.csv");
  imu << std::fixed << std::setprecision(3) << "t,ax,ay,az,gx,gy,gz,mx,my,mz\n";
  for (int i = 0; i < rows; ++i) {
    imu << 1710601200.0 + 0.025 * i << "," << accel_x
        << ",0.2,-9.8,0.01,0.02,0.03,0.00002,0.00001,-0.00004\n";
  }
  std::ofstream gps(dir + "/gps.csv");
  gps << std::fixed << std::setprecision(6) << "t,lat,lon,fix_quality\n";
  for (int i = 0; i < 20; ++i) {
    gps << 1710601200.0 + i << "," << 42.3369 + 1e-5 * i << ",-71.0896,1\n";
  }
  return {dir + "/imu.csv", dir + "/gps.csv"};
}

std::string ErrorOfCommand(int (*command)(const std::vector<std::string>&),
                           const std::vector<std::string>& files, const std::string& out) {
  std::vector<std::string> args = {"--out", out};
  for (const std::string& file : files) args.insert(args.end(), {"--drive", file});
  return testing::ErrorOf([&] { testing::CommandOutput(command, args); });
}

// GIVEN a drive with a single IMU row (a recording stopped at once, a log cut after its first
// message), WHEN any estimating command runs on it, THEN the error names the files, the count and
// what the command needs. Before: "soft-iron calibration: the minor radius is zero" (compare),
// "closed-form pipeline: neither a driving IMU series nor a circles recording" (closed-form),
// "the drive has fewer than 2 IMU samples" (optimise, no file named).
TEST(DamagedInputs, DriveWithoutTwoImuSamplesIsAClearErrorInEveryCommand) {
  const std::string dir = testing::ScratchDir("DamagedInputs.OneImuRow");
  const std::vector<std::string> single = WriteDrive(dir, 1, "0.1");
  const struct {
    int (*run)(const std::vector<std::string>&);
    const char* name;
  } commands[] = {{cli::RunClosedForm, "closed-form"},
                  {cli::RunOptimise, "optimise"},
                  {cli::RunCompare, "compare"}};
  for (const auto& command : commands) {
    SCOPED_TRACE(command.name);
    const std::string error = ErrorOfCommand(command.run, single, dir + "/out");
    EXPECT_NE(error.find("the drive (" + single[0] + ", " + single[1] + ") has 1 IMU sample: nav " +
                         command.name + " needs at least 2"),
              std::string::npos)
        << error;
  }
  // Every IMU row unreadable (NaN): the CSV reader's own error, naming the file and the skips.
  const std::string nan_dir = testing::ScratchDir("DamagedInputs.NanImu");
  const std::string error =
      ErrorOfCommand(cli::RunCompare, WriteDrive(nan_dir, 200, "nan"), nan_dir + "/out");
  EXPECT_NE(error.find("imu.csv: line 2: no valid data rows"), std::string::npos) << error;
  EXPECT_NE(error.find("skipped 200 of 200 rows: 200 non-finite field"), std::string::npos)
      << error;
}

// GIVEN a log holding two recordings an hour apart (the hour-gap quirk), WHEN nav run analyses it
// whole (the loader warns recording-segments), THEN the run completes: the closed-form dead
// reckoning drifts across the pause beyond UTM's range, and those points are left out of
// trajectories.geojson and counted. It used to stop with "internal error: Easting 1177.74km not
// in UTM range" after every estimate was made.
TEST(DamagedInputs, RunAcrossAnHourGapWritesItsExports) {
  const std::string dir = testing::ScratchDir("DamagedInputs.HourGapRun");
  std::ofstream(dir + "/route.txt") << "yaw_deg 30\nspeed 12\nstop 6\nstraight 120\nturn left 15 "
                                       "90\nstraight 150\nturn right 20 90\nstraight 120\nstop 5\n";
  testing::CommandOutput(cli::RunSimulate,
                         {"--route", dir + "/route.txt", "--format", "bag", "--out", dir,
                          "--lead-in", "8", "--lead-out", "4", "--quirk", "hour-gap"});
  int status = -1;
  testing::CommandOutput(cli::RunRun,
                         {"--drive", dir + "/drive.bag", "--out", dir + "/run", "--quiet",
                          "--outage-solves", "false", "--figures", "false"},
                         &status);
  EXPECT_EQ(status, 0);
  std::ifstream geojson(dir + "/run/trajectories.geojson");
  std::stringstream text;
  text << geojson.rdbuf();
  const std::string geo = text.str();
  const std::string key = "\"name\":\"closed_form_dead_reckoning\",\"points_outside_utm\":";
  const std::size_t dr = geo.find(key);
  ASSERT_NE(dr, std::string::npos) << geo.substr(0, 300);
  EXPECT_GT(std::stoul(geo.substr(dr + key.size(), 12)), 0u);
  EXPECT_NE(geo.find("\"name\":\"gps\",\"points_outside_utm\":0}"), std::string::npos);
}

}  // namespace
}  // namespace nav
