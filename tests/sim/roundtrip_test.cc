// Round trips: simulate -> write each format through the real writers -> LoadDrive -> the same
// numbers within the format's precision (ROS and CSV fields are float64: exact up to the frame
// and unit conversions; the onboard attitude goes through the orientation quaternion).
#include <cmath>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "common/test_support.h"
#include "nav/io/assembly/load.h"
#include "nav/io/file_bytes.h"
#include "nav/io/ros2/mcap.h"
#include "nav/io/ros2/rosbag2.h"
#include "nav/sim/drive_files.h"
#include "nav/sim/simulator.h"
#include "sim_test_support.h"

namespace nav::sim {
namespace {

struct Case {
  std::string format;
  std::string mag_unit;
};

class SimulatorRoundTrip : public ::testing::TestWithParam<Case> {};

void ExpectSameDrive(const Drive& expected, const Drive& actual) {
  ASSERT_EQ(actual.imu.size(), expected.imu.size());
  ASSERT_EQ(actual.gps.size(), expected.gps.size());
  for (std::size_t k = 0; k < expected.imu.size(); ++k) {
    const ImuSample& e = expected.imu.samples[k];
    const ImuSample& a = actual.imu.samples[k];
    ASSERT_EQ(a.time_ns, e.time_ns) << k;
    ASSERT_LT((a.accel_mps2 - e.accel_mps2).norm(), 1e-12) << k;
    ASSERT_LT((a.gyro_radps - e.gyro_radps).norm(), 1e-12) << k;
    ASSERT_LT((a.mag_tesla - e.mag_tesla).norm(), 1e-17) << k;
    ASSERT_TRUE(a.has_onboard()) << k;
    // $VNYMR carries the angles to 0.001 deg (8.7e-6 rad half a digit).
    ASSERT_NEAR(WrapAngle(a.onboard.yaw_enu_rad - e.onboard.yaw_enu_rad), 0.0, 9e-6) << k;
    ASSERT_NEAR(a.onboard.pitch_rad, e.onboard.pitch_rad, 9e-6) << k;
    ASSERT_NEAR(a.onboard.roll_rad, e.onboard.roll_rad, 9e-6) << k;
  }
  for (std::size_t k = 0; k < expected.gps.size(); ++k) {
    const GpsFix& e = expected.gps.fixes[k];
    const GpsFix& a = actual.gps.fixes[k];
    ASSERT_EQ(a.time_ns, e.time_ns) << k;
    ASSERT_NEAR(a.latitude_deg, e.latitude_deg, 1e-9) << k;
    ASSERT_NEAR(a.longitude_deg, e.longitude_deg, 1e-9) << k;
    ASSERT_NEAR(a.altitude_m, e.altitude_m, 1e-6) << k;
    ASSERT_NEAR(a.hdop, e.hdop, 1e-6) << k;
    ASSERT_NEAR(a.utm_easting_m, e.utm_easting_m, 1e-3) << k;
  }
}

// Through LoadDrive; rosbag2 and MCAP through their readers and the assembler directly (the same
// two steps LoadDrive takes), so that each reader is checked on its own.
Drive Load(const std::string& format, const std::vector<std::string>& paths) {
  if (format == "db3") return AssembleDrive(ReadRosbag2(paths.at(0), {}), LoadOptions{});
  if (format == "mcap") {
    const FileBytes file(paths.at(0));
    return AssembleDrive(ReadMcap(file.view(), {}), LoadOptions{});
  }
  return LoadDrive(paths, LoadOptions{});
}

TEST_P(SimulatorRoundTrip, ReadsBackTheSameNumbers) {
  // GIVEN two minutes of a noisy simulated drive with GPS gaps
  SimulationConfig config;
  config.duration_s = 120.0;
  config.gps.outages = {{50.0, 12.0}};
  config.raw_sentences = true;
  const SimulatedDrive sim = Simulate(config, testing::MixedRoute());
  // WHEN it is written and loaded back
  DriveFileOptions options;
  options.format = GetParam().format;
  options.mag_unit = GetParam().mag_unit;
  options.directory =
      nav::testing::ScratchDir("sim_roundtrip_" + options.format + "_" + options.mag_unit);
  options.name = "sim";
  const std::vector<std::string> paths = WriteDriveFiles(sim.drive, options);
  const Drive loaded = Load(options.format, paths);
  // THEN the numbers, units and raw sentences are the simulator's
  ExpectSameDrive(sim.drive, loaded);
  EXPECT_EQ(loaded.metadata.mag_unit_detected, options.mag_unit);
  // A CSV export has no message type; ROS1 bags carry lab4_driver/Vectornav and ROS2 files the
  // ROS2 students' imu_msg/msg/IMUmsg (nav/io/assembly/drive_tables.h).
  if (options.format == "bag") {
    EXPECT_NE(loaded.metadata.imu.message_type.find("Vectornav"), std::string::npos)
        << loaded.metadata.imu.message_type;
  } else if (options.format != "csv") {
    EXPECT_NE(loaded.metadata.imu.message_type.find("IMUmsg"), std::string::npos)
        << loaded.metadata.imu.message_type;
  }
  ASSERT_EQ(loaded.imu.raw_sentences.size(), loaded.imu.size());
  EXPECT_EQ(loaded.imu.raw_sentences[100], sim.drive.imu.raw_sentences[100]);
  EXPECT_EQ(loaded.metadata.skipped.Total(), 0u);
  EXPECT_EQ(loaded.metadata.gps.gaps.size(), 1u);
}

TEST(SimulatorRoundTripSentences, WritersFormatTheSameSentencesTheSimulatorKeeps) {
  SimulationConfig config;
  config.duration_s = 30.0;
  const SimulatedDrive plain = Simulate(config, testing::MixedRoute());
  config.raw_sentences = true;
  const SimulatedDrive kept = Simulate(config, testing::MixedRoute());
  DriveFileOptions options;
  options.directory = nav::testing::ScratchDir("sim_roundtrip_sentences");
  options.name = "plain";
  const Drive loaded = LoadDrive(WriteDriveFiles(plain.drive, options), LoadOptions{});
  ASSERT_EQ(loaded.imu.raw_sentences.size(), kept.drive.imu.raw_sentences.size());
  for (std::size_t k = 0; k < kept.drive.imu.size(); ++k) {
    ASSERT_EQ(loaded.imu.raw_sentences[k], kept.drive.imu.raw_sentences[k]) << k;
  }
}

INSTANTIATE_TEST_SUITE_P(Formats, SimulatorRoundTrip,
                         ::testing::Values(Case{"bag", "gauss"}, Case{"bag", "tesla"},
                                           Case{"csv", "gauss"}, Case{"db3", "gauss"},
                                           Case{"mcap", "tesla"}),
                         [](const ::testing::TestParamInfo<Case>& param_info) {
                           return param_info.param.format + "_" + param_info.param.mag_unit;
                         });

TEST(SimulatorFiles, RejectsUnknownFormatsAndUnits) {
  DriveFileOptions options;
  options.format = "xls";
  EXPECT_THROW(CheckDriveFileOptions(options), Error);
  options.format = "bag";
  options.mag_unit = "oersted";
  EXPECT_THROW(CheckDriveFileOptions(options), Error);
}

}  // namespace
}  // namespace nav::sim
