// The files nav closed-form writes, on a synthetic run: every step's CSV with its header and one
// row per sample, the constants, the metrics and the TUM trajectory.
#include "nav/metrics/closed_form_output.h"

#include <filesystem>
#include <fstream>
#include <string>

#include <gtest/gtest.h>

#include "common/synthetic_drive.h"
#include "common/test_support.h"

namespace nav::metrics {
namespace {

std::size_t CountLines(const std::string& path, std::string* first_line) {
  std::ifstream in(path);
  std::string line;
  std::size_t lines = 0;
  while (std::getline(in, line)) {
    if (lines == 0) *first_line = line;
    ++lines;
  }
  return lines;
}

TEST(ClosedFormOutputTest, WritesEveryStepsSeries) {
  testing::SyntheticOptions o;
  o.hard_iron = Eigen::Vector2d(5e-6, 2e-6);
  const auto circles = testing::MakeCircles(o, 60.0);
  const auto drive = testing::MakeSyntheticDrive(testing::CityDrive(3.0), o);
  closed_form::ClosedFormResult result;
  closed_form::ClosedFormPipeline(closed_form::ClosedFormOptions{})
      .Run(&circles.drive, drive.drive, &result);
  const MetricsTable table = EvaluateClosedForm(result, ClosedFormMetricsOptions{});
  const std::string dir = testing::ScratchDir("ClosedFormOutputTest") + "/out";
  const std::vector<std::string> written = WriteClosedFormFiles(result, table, dir);
  EXPECT_EQ(written.size(), 13u);
  std::string header;
  EXPECT_EQ(CountLines(dir + "/yaw.csv", &header), result.imu.size() + 1);
  EXPECT_EQ(header,
            "t_s,yaw_mag_raw_rad,yaw_mag_calibrated_rad,yaw_gyro_rad,yaw_complementary_rad,"
            "cf_gyro_part_rad,cf_mag_part_rad,yaw_onboard_rad");
  EXPECT_EQ(CountLines(dir + "/calibration.csv", &header), result.circles.size() + 1);
  EXPECT_EQ(CountLines(dir + "/forward_velocity.csv", &header), result.imu.size() + 1);
  EXPECT_EQ(CountLines(dir + "/gps_velocity.csv", &header), result.gps_velocity.t_s.size() + 1);
  EXPECT_EQ(CountLines(dir + "/dead_reckoning.csv", &header), result.imu.size() + 1);
  EXPECT_EQ(CountLines(dir + "/lateral.csv", &header), result.imu.size() + 1);
  EXPECT_EQ(CountLines(dir + "/stationary_windows.csv", &header),
            result.stationary.windows.size() + 1);
  EXPECT_EQ(CountLines(dir + "/metrics.csv", &header), table.rows.size() + 1);
  EXPECT_EQ(header, "group,metric,estimate,value,unit");
  EXPECT_EQ(CountLines(dir + "/trajectory_dead_reckoning.tum", &header), result.imu.size() + 1);
  EXPECT_EQ(CountLines(dir + "/trajectory_gps.tum", &header), result.gps.size() + 1);
  std::ifstream constants(dir + "/constants.csv");
  const std::string text((std::istreambuf_iterator<char>(constants)), {});
  EXPECT_NE(text.find("hard_iron_x,4.99999"), std::string::npos) << text;
  EXPECT_NE(text.find("t0_unix,1700000000.000000000,s"), std::string::npos);
}

}  // namespace
}  // namespace nav::metrics
