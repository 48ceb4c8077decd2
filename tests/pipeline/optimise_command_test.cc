// `nav optimise` end to end: simulated donuts and city drive written as ROS1 bags (lab4 layout,
// gauss), optimised, and the written estimates compared with the simulator's truth.
#include <cmath>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <sstream>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "commands.h"
#include "common/output_check.h"
#include "common/test_support.h"
#include "nav/core/error.h"
#include "nav/io/assembly/drive_tables.h"
#include "nav/io/ros1/ros1_bag_writer.h"
#include "nav/pipeline/optimise_pipeline.h"
#include "nav/sim/route.h"
#include "nav/sim/simulator.h"
#include "solvers/test_helpers.h"

namespace nav::pipeline {
namespace {

using solvers::testing::ReadText;

TEST(OptimiseCommand, SimulatedBagsEndToEnd) {
  const std::string dir = nav::testing::ScratchDir("OptimiseCommand");
  sim::SimulationConfig config;
  config.seed = 41;
  const sim::SimulatedDrive donuts = sim::Simulate(config, sim::DonutsRoute(5, 12.0, 4.0));
  config.seed = 42;
  const sim::SimulatedDrive drive = solvers::testing::SimulateCity(config, 2);
  WriteRos1BagFile(dir + "/circles.bag", DriveToTables(donuts.drive));
  WriteRos1BagFile(dir + "/drive.bag", DriveToTables(drive.drive));
  const std::string out = dir + "/out";
  ASSERT_EQ(cli::RunOptimise({"--calibration", dir + "/circles.bag", "--drive", dir + "/drive.bag",
                              "--out", out, "--declination-deg", "-14"}),
            0);
  for (const char* name :
       {"mag_calibration.csv", "yaw_smoother.csv", "speed.csv", "lever_arm.csv", "trajectory.csv",
        "trajectory.tum", "joint_globals.csv", "position_covariance.csv", "summary.txt"}) {
    EXPECT_FALSE(ReadText(out + "/" + name).empty()) << name;
    EXPECT_EQ(nav::testing::CheckOutputFile(out + "/" + name), std::vector<std::string>()) << name;
  }
  const auto mag = nav::testing::ReadNameValues(out + "/mag_calibration.csv");
  EXPECT_EQ(mag.at("fit_type").at(1), "sym");
  EXPECT_EQ(mag.at("source").at(1), "circles");
  const std::string summary = ReadText(out + "/summary.txt");
  const auto spread_at = summary.find("radius_spread closed_form ");
  ASSERT_NE(spread_at, std::string::npos) << summary;
  std::istringstream spread(summary.substr(spread_at + 26));
  double closed_spread = 0.0, optimised_spread = 0.0;
  std::string word;
  spread >> closed_spread >> word >> optimised_spread;
  EXPECT_LT(optimised_spread, closed_spread) << summary;
  const auto lever = nav::testing::ReadNameValues(out + "/lever_arm.csv");
  const double x_c = std::stod(lever.at("x_c").at(1));
  std::cout << "[ metric ] nav optimise on simulated bags: x_c " << x_c << " m (truth "
            << drive.truth.constants.lever_arm_m.x() << ")\n";
  // Its 95 % interval holds it, sigma its half width / 1.96.
  EXPECT_LT(std::stod(lever.at("x_c").at(4)), x_c);
  EXPECT_GT(std::stod(lever.at("x_c").at(5)), x_c);
  EXPECT_NEAR(x_c, drive.truth.constants.lever_arm_m.x(), 0.1);
  // The TUM trajectory has one line per keyframe, time x y z qx qy qz qw.
  std::istringstream tum(ReadText(out + "/trajectory.tum"));
  std::string line;
  int lines = 0;
  std::getline(tum, line);
  EXPECT_EQ(line.rfind("# t x y z qx qy qz qw", 0), 0u) << line;
  while (std::getline(tum, line)) {
    std::istringstream fields(line);
    double value = 0.0;
    int count = 0;
    while (fields >> value) ++count;
    EXPECT_EQ(count, 8) << line;
    ++lines;
  }
  EXPECT_GT(lines, 100);
}

TEST(OptimiseCommand, OptionErrorsBeforeAnyWork) {
  const std::string dir = nav::testing::ScratchDir("OptimiseCommandErrors");
  const std::vector<std::string> base = {
      "--calibration", dir + "/absent.bag", "--drive", dir + "/absent.bag", "--out", dir + "/out"};
  auto run_with = [&](std::vector<std::string> extra) {
    std::vector<std::string> args = base;
    args.insert(args.end(), extra.begin(), extra.end());
    return cli::RunOptimise(args);
  };
  EXPECT_THROW(run_with({"--gps-mode", "sometimes"}), Error);
  EXPECT_THROW(run_with({"--gps-mode", "outages", "--outage", "20-10"}), Error);
  EXPECT_THROW(run_with({"--outage", "30:10"}), Error);
  EXPECT_THROW(run_with({"--mag-fit", "round"}), Error);
  EXPECT_THROW(run_with({"--linear-solver", "magic"}), Error);
  EXPECT_FALSE(std::filesystem::exists(dir + "/out"));
  EXPECT_THROW(run_with({}), Error);  // the files do not exist
}

// The overload with a given calibration (nav run --calibration-file) skips the fit and, given the
// fitted calibration, poses the drive's problems exactly as the run that fitted it; the lever-arm
// window reaches the lever-arm samples.
TEST(OptimisePipeline, GivenCalibrationSkipsTheFitAndMatchesTheFittedRun) {
  sim::SimulationConfig config;
  config.seed = 51;
  const sim::SimulatedDrive donuts = sim::Simulate(config, sim::DonutsRoute(3, 10.0, 4.0));
  config.seed = 52;
  const sim::SimulatedDrive drive = sim::Simulate(
      config, sim::ParseRouteText("yaw_deg 90\nspeed 10\nstop 6\nstraight 150\nturn left 15 90\n"
                                  "straight 150\nstop 6\n",
                                  "short", 11.0));
  OptimiseSettings settings;
  const OptimiseResult fitted = RunOptimisePipeline(donuts.drive, drive.drive, settings);
  const OptimiseResult given = RunOptimisePipeline(fitted.mag.calibration, drive.drive, settings);
  EXPECT_FALSE(fitted.circle_xy_tesla.empty());
  EXPECT_TRUE(given.circle_xy_tesla.empty());
  EXPECT_EQ(given.mag.calibration.hard_iron_tesla, fitted.mag.calibration.hard_iron_tesla);
  ASSERT_EQ(given.mag_yaw_enu_rad.size(), fitted.mag_yaw_enu_rad.size());
  const std::size_t middle = given.mag_yaw_enu_rad.size() / 2;
  EXPECT_DOUBLE_EQ(given.mag_yaw_enu_rad[middle], fitted.mag_yaw_enu_rad[middle]);
  EXPECT_NEAR(given.joint.heading_offset_rad, fitted.joint.heading_offset_rad, 1e-9);
  ASSERT_EQ(given.lever_samples.size(), fitted.lever_samples.size());
  ASSERT_GT(given.lever_samples.size(), 100u);
  settings.lever_arm_window_s = 0.5;
  const OptimiseResult wide = RunOptimisePipeline(fitted.mag.calibration, drive.drive, settings);
  // A wider central difference leaves out more samples at the ends and smooths omegadot.
  EXPECT_LT(wide.lever_samples.size(), given.lever_samples.size());
}

}  // namespace
}  // namespace nav::pipeline
