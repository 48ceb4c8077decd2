// `nav compare` end to end on a small simulated drive: every metric for both columns, the
// optimised heading and speed errors lower than the closed-form ones, the truth rows with --truth;
// and the truth.csv reader against the simulator's own truth.
#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "commands.h"
#include "common/test_support.h"
#include "nav/core/error.h"
#include "nav/io/assembly/drive_tables.h"
#include "nav/io/ros1/ros1_bag_writer.h"
#include "nav/sim/route.h"
#include "nav/sim/simulator.h"
#include "nav/sim/truth_io.h"

namespace nav::solvers {
namespace {

struct Row {
  std::string unit;
  double closed_form = std::nan("");
  double optimised = std::nan("");
};

// comparison.csv as "group/metric" -> row.
std::map<std::string, Row> ReadComparison(const std::string& path) {
  std::ifstream in(path);
  std::string line;
  std::getline(in, line);
  EXPECT_EQ(line, "group,metric,unit,closed_form,optimised");
  std::map<std::string, Row> rows;
  while (std::getline(in, line)) {
    std::istringstream fields(line);
    std::string group, metric, unit, closed, optimised;
    std::getline(fields, group, ',');
    std::getline(fields, metric, ',');
    std::getline(fields, unit, ',');
    std::getline(fields, closed, ',');
    std::getline(fields, optimised, ',');
    rows[group + "/" + metric] = {unit, std::stod(closed), std::stod(optimised)};
  }
  return rows;
}

class CompareCommand : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = new std::string(nav::testing::ScratchDir("CompareCommand"));
    sim::SimulationConfig config;
    config.seed = 61;
    const sim::SimulatedDrive donuts = sim::Simulate(config, sim::DonutsRoute(4, 12.0, 4.0));
    config.seed = 62;
    const std::string route =
        "yaw_deg 90\nspeed 12\nstraight 200\nstop 8\nturn left 15 90\nstraight 300\n"
        "turn right 20 90\nstraight 250\nroundabout 12 90\nstraight 300\nstop 5\nlaps 2\n";
    const sim::SimulatedDrive drive =
        sim::Simulate(config, sim::ParseRouteText(route, "city", 13.0));
    WriteRos1BagFile(*dir_ + "/circles.bag", DriveToTables(donuts.drive));
    WriteRos1BagFile(*dir_ + "/drive.bag", DriveToTables(drive.drive));
    sim::WriteTruthCsv(*dir_ + "/drive.truth.csv", drive.truth, 4);
    truth_ = new sim::Truth(drive.truth);
  }
  static void TearDownTestSuite() {
    delete dir_;
    delete truth_;
  }
  static std::vector<std::string> Args(const std::string& out) {
    return {"--calibration",
            *dir_ + "/circles.bag",
            "--drive",
            *dir_ + "/drive.bag",
            "--out",
            out,
            "--outage-durations",
            "30",
            "--outage-spacing",
            "90"};
  }
  static std::string* dir_;
  static sim::Truth* truth_;
};
std::string* CompareCommand::dir_ = nullptr;
sim::Truth* CompareCommand::truth_ = nullptr;

TEST_F(CompareCommand, EveryMetricForBothAndOptimisedBetter) {
  const std::string out = *dir_ + "/plain";
  ASSERT_EQ(cli::RunCompare(Args(out)), 0);
  const auto rows = ReadComparison(out + "/comparison.csv");
  for (const char* key :
       {"heading/mag_rms", "heading/mag_p95", "heading/fused_rms", "heading/fused_p95",
        "heading/full_rms", "heading/full_p95", "speed/rmse", "speed/rmse_joint",
        "dead_reckoning/final_error", "dead_reckoning/error_at_10s", "gps_outage/outage_30s_mean",
        "gps_outage/outage_30s_max", "magnetometer/circles_cv",
        "magnetometer/circles_heading_rms_vs_gyro", "constant/hard_iron_x", "constant/x_c"}) {
    ASSERT_TRUE(rows.count(key)) << key;
    EXPECT_TRUE(std::isfinite(rows.at(key).closed_form)) << key;
    EXPECT_TRUE(std::isfinite(rows.at(key).optimised)) << key;
  }
  EXPECT_GT(rows.at("gps_outage/outage_30s_count").optimised, 0.0);
  EXPECT_LT(rows.at("heading/fused_rms").optimised, rows.at("heading/fused_rms").closed_form);
  EXPECT_LT(rows.at("heading/mag_rms").optimised, rows.at("heading/mag_rms").closed_form);
  EXPECT_LT(rows.at("speed/rmse").optimised, rows.at("speed/rmse").closed_form);
  EXPECT_LT(rows.at("magnetometer/circles_cv").optimised,
            rows.at("magnetometer/circles_cv").closed_form);
  EXPECT_EQ(rows.count("truth/x_c_error"), 0u);  // no truth given
  EXPECT_TRUE(std::filesystem::exists(out + "/comparison.txt"));
  EXPECT_FALSE(std::filesystem::exists(out + "/comparison.md"));
}

TEST_F(CompareCommand, TruthRowsWithTruthFile) {
  const std::string out = *dir_ + "/truth";
  std::vector<std::string> args = Args(out);
  args.insert(args.end(),
              {"--truth", *dir_ + "/drive.truth.csv", "--markdown", "--outage-metric", "false"});
  ASSERT_EQ(cli::RunCompare(args), 0);
  const auto rows = ReadComparison(out + "/comparison.csv");
  EXPECT_EQ(rows.count("gps_outage/outage_30s_mean"), 0u);  // switched off
  for (const char* key : {"truth/hard_iron_error", "truth/soft_iron_axis_ratio_error",
                          "truth/x_c_error", "truth/heading_mag_rms", "truth/heading_fused_rms",
                          "truth/speed_rmse", "truth/position_rms"}) {
    ASSERT_TRUE(rows.count(key)) << key;
    EXPECT_TRUE(std::isfinite(rows.at(key).closed_form)) << key;
    EXPECT_TRUE(std::isfinite(rows.at(key).optimised)) << key;
  }
  EXPECT_LT(std::abs(rows.at("truth/x_c_error").optimised),
            std::abs(rows.at("truth/x_c_error").closed_form));
  EXPECT_LT(rows.at("truth/heading_fused_rms").optimised,
            rows.at("truth/heading_fused_rms").closed_form);
  EXPECT_LT(rows.at("truth/speed_rmse").optimised, rows.at("truth/speed_rmse").closed_form);
  // The joint smoother with GPS is within the GPS fixes' own error.
  EXPECT_LT(rows.at("truth/position_rms").optimised,
            rows.at("truth/gps_fix_position_rms").optimised);
  // The calibration's share of the magnetometer heading error is below the all-in figure, and the
  // Ceres calibration's below the closed-form one; outside the disturbance bursts the all-in error
  // is smaller than with them.
  const auto& calibration = rows.at("truth/heading_mag_calibration_rms");
  const auto& undisturbed = rows.at("truth/heading_mag_undisturbed_rms");
  const auto& all_in = rows.at("truth/heading_mag_rms");
  EXPECT_LT(calibration.optimised, calibration.closed_form);
  EXPECT_LT(calibration.optimised, 0.5);
  EXPECT_LT(calibration.optimised, undisturbed.optimised);
  EXPECT_LE(undisturbed.optimised, all_in.optimised);
  EXPECT_LE(undisturbed.closed_form, all_in.closed_form + 0.05);
  // Accelerometer bias: the joint's against the chip's case-x bias within the 0.02 m/s^2 target;
  // the speed + bias problem (bias plus road gravity) measured.
  EXPECT_TRUE(std::isnan(rows.at("truth/accel_bias_rms_error_joint").closed_form));
  EXPECT_LT(rows.at("truth/accel_bias_rms_error_joint").optimised, 0.02);
  EXPECT_LT(rows.at("truth/accel_bias_gravity_rms_error_joint").optimised, 0.02);
  EXPECT_LT(rows.at("truth/accel_bias_rms_error").optimised, 0.1);
  std::ifstream md(out + "/comparison.md");
  std::string first;
  std::getline(md, first);
  EXPECT_EQ(first, "| group | metric | unit | closed-form | optimised |");
}

TEST_F(CompareCommand, TruthCsvReadsBackTheSimulatorsTruth) {
  const sim::Truth read = sim::ReadTruthCsv(*dir_ + "/drive.truth.csv");
  const sim::TruthConstants& c = truth_->constants;
  EXPECT_EQ(read.constants.seed, c.seed);
  EXPECT_NEAR(read.constants.lever_arm_m.x(), c.lever_arm_m.x(), 1e-9);
  EXPECT_NEAR((read.constants.hard_iron_tesla - c.hard_iron_tesla).norm(), 0.0, 1e-13);
  EXPECT_NEAR((read.constants.soft_iron - c.soft_iron).norm(), 0.0, 1e-6);
  EXPECT_NEAR(read.constants.mount_pitch_rad, c.mount_pitch_rad, 1e-9);
  ASSERT_EQ(read.samples.size(), (truth_->samples.size() + 3) / 4);
  const sim::TruthSample& a = read.samples[10];
  const sim::TruthSample& b = truth_->samples[40];
  EXPECT_EQ(a.time_ns, b.time_ns);
  EXPECT_NEAR(a.yaw_enu_rad, b.yaw_enu_rad, 1e-6);
  EXPECT_NEAR((a.position_enu_m - b.position_enu_m).norm(), 0.0, 1e-3);
  EXPECT_NEAR(a.speed_mps, b.speed_mps, 1e-4);
  EXPECT_NEAR((a.accel_bias_mps2 - b.accel_bias_mps2).norm(), 0.0, 1e-7);
  double disturbance = 0.0;
  for (std::size_t i = 0; i < read.samples.size(); ++i) {
    const Eigen::Vector3d d = truth_->samples[4 * i].mag_disturbance_tesla;
    EXPECT_NEAR((read.samples[i].mag_disturbance_tesla - d).norm(), 0.0, 1e-12 + 1e-3 * d.norm());
    disturbance = std::max(disturbance, d.norm());
  }
  EXPECT_GT(disturbance, 1e-6);  // the drive has bursts, and they are read back
}

TEST_F(CompareCommand, BadTruthFileNamesTheLine) {
  const std::string path = *dir_ + "/bad.truth.csv";
  std::ofstream(path) << "# seed = 3\n# lever_arm_m = 0.3, 0\n";
  try {
    sim::ReadTruthCsv(path);
    FAIL() << "no error";
  } catch (const Error& error) {
    EXPECT_NE(std::string(error.what()).find("line 2"), std::string::npos) << error.what();
    EXPECT_NE(std::string(error.what()).find("lever_arm_m"), std::string::npos) << error.what();
  }
  EXPECT_THROW(sim::ReadTruthCsv(*dir_ + "/absent.csv"), Error);
}

}  // namespace
}  // namespace nav::solvers
