// The files nav closed-form writes, on a synthetic run: every step's CSV with its header and one
// row per sample, the constants, the metrics and the TUM trajectory.
#include "nav/metrics/closed_form_output.h"

#include <filesystem>
#include <fstream>
#include <string>

#include <gtest/gtest.h>

#include "common/output_check.h"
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
  EXPECT_NE(text.find("\nt0_unix,1700000000,s,,,\n"), std::string::npos) << text;  // exact
  // Every file meets its definition (nav/output/output_files.cc).
  for (const std::string& path : written) {
    EXPECT_EQ(testing::CheckOutputFile(path), std::vector<std::string>()) << path;
  }
}

std::string FileText(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  return std::string((std::istreambuf_iterator<char>(in)), {});
}

TEST(ClosedFormOutputTest, TwoWritingThreadsWriteTheSameFilesAsOne) {
  // GIVEN one closed-form run
  const auto circles = testing::MakeCircles(testing::SyntheticOptions{}, 60.0);
  const auto drive = testing::MakeSyntheticDrive(testing::CityDrive(3.0), {});
  closed_form::ClosedFormResult result;
  closed_form::ClosedFormPipeline(closed_form::ClosedFormOptions{})
      .Run(&circles.drive, drive.drive, &result);
  const MetricsTable table = EvaluateClosedForm(result, ClosedFormMetricsOptions{});
  const std::string dir = testing::ScratchDir("ClosedFormOutputThreads");
  // WHEN its files are written on one thread and on two
  const std::vector<std::string> one = WriteClosedFormFiles(result, table, dir + "/one", 1);
  const std::vector<std::string> two = WriteClosedFormFiles(result, table, dir + "/two", 2);
  // THEN the same files, listed in the same order, hold the same bytes
  ASSERT_EQ(one.size(), 13u);
  ASSERT_EQ(two.size(), one.size());
  for (std::size_t i = 0; i < one.size(); ++i) {
    const std::string name = std::filesystem::path(one[i]).filename().string();
    EXPECT_EQ(std::filesystem::path(two[i]).filename().string(), name);
    const std::string text = FileText(one[i]);
    EXPECT_FALSE(text.empty() && name != "warnings.txt") << name;
    EXPECT_EQ(FileText(two[i]), text) << name;
  }
}

}  // namespace
}  // namespace nav::metrics
