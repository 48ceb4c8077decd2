// Drive -> tables -> writers -> readers -> AssembleDrive gives the Drive back (to the sentences'
// printed resolution), in every layout and mounting.
#include "nav/io/assembly/drive_tables.h"

#include <algorithm>
#include <cmath>

#include <gtest/gtest.h>

#include "common/test_support.h"
#include "nav/core/units.h"
#include "nav/geo/geodesy.h"
#include "nav/io/assembly/drive_assembler.h"
#include "nav/io/assembly/load.h"
#include "nav/io/file_bytes.h"
#include "nav/io/ros1/ros1_bag.h"
#include "nav/io/ros1/ros1_bag_writer.h"
#include "nav/io/ros2/mcap.h"
#include "nav/io/ros2/rosbag2.h"
#include "nav/io/text/csv.h"
#include "nav/io/text/csv_writer.h"

namespace nav {
namespace {

constexpr TimeNs kT0 = 1679683297 * kNanosPerSecond;

// A car turning left at 0.2 rad/s: 20 s of 40 Hz IMU and 1 Hz GPS, in the vehicle frame.
Drive TurningDrive(SensorMounting mounting) {
  Drive drive;
  drive.metadata.mounting = mounting;
  for (int i = 0; i < 800; ++i) {
    ImuSample s;
    s.time_ns = kT0 + TimeNs{i} * 25'000'000;
    const double yaw = 0.3 + 0.2 * i * 0.025;
    s.accel_mps2 = {0.2, 0.8, 9.81};
    s.gyro_radps = {0.001, -0.002, 0.2};
    s.mag_tesla = {20e-6 * std::cos(yaw), -20e-6 * std::sin(yaw), -45e-6};
    s.onboard.yaw_enu_rad = WrapAngle(yaw);
    s.onboard.pitch_rad = 0.02;
    s.onboard.roll_rad = -0.01;
    drive.imu.samples.push_back(s);
  }
  for (int i = 0; i < 20; ++i) {
    GpsFix f;
    f.time_ns = kT0 + i * kNanosPerSecond + 50'000'000;
    f.latitude_deg = 42.33694 + 2e-5 * std::sin(0.2 * i);
    f.longitude_deg = -71.0896 + 2e-5 * std::cos(0.2 * i);
    f.altitude_m = 14.2;
    f.hdop = 1.2;
    f.fix_quality = 2;
    f.satellites = 10;
    const UtmCoordinate utm = LatLonToUtm(f.latitude_deg, f.longitude_deg);
    f.utm_easting_m = utm.easting_m;
    f.utm_northing_m = utm.northing_m;
    f.utm_zone = utm.zone;
    drive.gps.fixes.push_back(f);
  }
  return drive;
}

void ExpectSameDrive(const Drive& expected, const Drive& actual) {
  ASSERT_EQ(actual.imu.size(), expected.imu.size());
  ASSERT_EQ(actual.gps.size(), expected.gps.size());
  for (std::size_t i = 0; i < expected.imu.size(); i += 97) {
    const ImuSample& e = expected.imu.samples[i];
    const ImuSample& a = actual.imu.samples[i];
    EXPECT_EQ(a.time_ns, e.time_ns);
    EXPECT_LT((a.accel_mps2 - e.accel_mps2).norm(), 1e-9) << i;
    EXPECT_LT((a.gyro_radps - e.gyro_radps).norm(), 1e-9) << i;
    EXPECT_LT((a.mag_tesla - e.mag_tesla).norm(), 1e-12) << i;
    // Onboard attitude comes from the $VNYMR sentence (3 decimals of a degree).
    EXPECT_NEAR(WrapAngle(a.onboard.yaw_enu_rad - e.onboard.yaw_enu_rad), 0.0, 1e-5) << i;
    EXPECT_NEAR(a.onboard.pitch_rad, e.onboard.pitch_rad, 1e-5);
    EXPECT_NEAR(a.onboard.roll_rad, e.onboard.roll_rad, 1e-5);
  }
  for (std::size_t i = 0; i < expected.gps.size(); ++i) {
    EXPECT_EQ(actual.gps.fixes[i].time_ns, expected.gps.fixes[i].time_ns);
    EXPECT_NEAR(actual.gps.fixes[i].utm_easting_m, expected.gps.fixes[i].utm_easting_m, 1e-6);
    EXPECT_NEAR(actual.gps.fixes[i].hdop, 1.2, 1e-12);
  }
}

LogContents Contents(std::vector<MessageTable> tables) {
  LogContents contents;
  contents.files = {"drive"};
  contents.format = "tables";
  contents.tables = std::move(tables);
  return contents;
}

TEST(DriveTables, Lab4LayoutRoundTripsThroughTheAssembler) {
  for (SensorMounting mounting : {SensorMounting::kForwardFrd, SensorMounting::kBackwardFrd}) {
    const Drive drive = TurningDrive(mounting);
    const std::vector<MessageTable> tables = DriveToTables(drive);
    ASSERT_EQ(tables.size(), 2u);
    EXPECT_EQ(tables[0].message_type, "lab4_driver/Vectornav");
    EXPECT_NE(tables[0].message_definition.find("MSG: sensor_msgs/Imu"), std::string::npos);
    LoadOptions options;
    options.mounting = mounting;
    const Drive back = AssembleDrive(Contents(tables), options);
    ExpectSameDrive(drive, back);
    EXPECT_EQ(back.metadata.mag_unit_detected, "gauss");
    EXPECT_FALSE(back.metadata.HasWarning("imu-sentence-mismatch"));
    EXPECT_EQ(back.metadata.gps.clock, "Header.stamp");
  }
}

TEST(DriveTables, SensorFrameIsRecoveredWithTheInverseMounting) {
  const Drive drive = TurningDrive(SensorMounting::kBackwardFrd);
  const std::vector<MessageTable> tables = DriveToTables(drive);
  // Vehicle (0.2, 0.8, 9.81) with a backward FRD sensor reads (-0.2, 0.8, -9.81).
  EXPECT_DOUBLE_EQ(tables[0].Find("imu.linear_acceleration.x")->numbers[0], -0.2);
  EXPECT_DOUBLE_EQ(tables[0].Find("imu.linear_acceleration.y")->numbers[0], 0.8);
  EXPECT_DOUBLE_EQ(tables[0].Find("imu.linear_acceleration.z")->numbers[0], -9.81);
}

TEST(DriveTables, StandardLayoutInTeslaRoundTrips) {
  const Drive drive = TurningDrive(SensorMounting::kForwardFrd);
  DriveTablesOptions options;
  options.layout = DriveTableLayout::kStandard;
  options.mag_unit = "tesla";
  options.gps_topic = "/fix";
  const std::vector<MessageTable> tables = DriveToTables(drive, options);
  ASSERT_EQ(tables.size(), 3u);
  EXPECT_EQ(tables[1].message_type, "sensor_msgs/MagneticField");
  EXPECT_EQ(tables[2].message_type, "sensor_msgs/NavSatFix");
  const Drive back = AssembleDrive(Contents(tables), {});
  EXPECT_EQ(back.metadata.mag_unit_detected, "tesla");
  EXPECT_TRUE(back.metadata.HasWarning("mag-separate-topic"));
  ASSERT_EQ(back.imu.size(), drive.imu.size());
  EXPECT_LT((back.imu.samples[5].mag_tesla - drive.imu.samples[5].mag_tesla).norm(), 1e-12);
  // Onboard attitude from the quaternion (no sentence in the standard types).
  EXPECT_NEAR(
      WrapAngle(back.imu.samples[5].onboard.yaw_enu_rad - drive.imu.samples[5].onboard.yaw_enu_rad),
      0.0, 1e-9);
  EXPECT_EQ(back.gps.size(), drive.gps.size());
  EXPECT_EQ(back.gps.fixes[0].fix_quality, 2);
  EXPECT_THROW(DriveToTables(drive, {DriveTableLayout::kLab4, "furlong"}), Error);
}

TEST(DriveTables, ThroughRos1BagWithLz4AndBackThroughReadLogs) {
  const Drive drive = TurningDrive(SensorMounting::kForwardFrd);
  DriveTablesOptions options;
  options.gps_sentence_column = true;
  options.record_delay_ns = 3'000'000;
  const std::string dir = testing::ScratchDir("DriveTables.Bag");
  WriteRos1BagFile(dir + "/drive.bag", DriveToTables(drive, options), {Ros1Compression::kLz4});
  const Drive back = LoadDrive({dir + "/drive.bag"}, {});
  EXPECT_EQ(back.metadata.format, "ros1-bag");
  ExpectSameDrive(drive, back);
  EXPECT_EQ(back.gps.raw_sentences.size(), drive.gps.size());
  EXPECT_EQ(back.gps.raw_sentences[0].rfind("$GPGGA,", 0), 0u);
  EXPECT_FALSE(back.metadata.HasWarning("gps-sentence-mismatch"));
}

TEST(DriveTables, ThroughBagpyCsvFilesAndBack) {
  const Drive drive = TurningDrive(SensorMounting::kForwardFrd);
  const std::vector<MessageTable> tables = DriveToTables(drive);
  const std::string dir = testing::ScratchDir("DriveTables.Csv");
  WriteCsvFile(dir + "/imu.csv", tables[0]);
  WriteCsvFile(dir + "/gps.csv", tables[1]);
  const Drive back = LoadDrive({dir + "/imu.csv", dir + "/gps.csv"}, {});
  ExpectSameDrive(drive, back);
}

TEST(DriveTables, Ros2LayoutThroughRosbag2AndMcap) {
  const Drive drive = TurningDrive(SensorMounting::kForwardFrd);
  DriveTablesOptions options;
  options.ros2 = true;
  options.mag_unit = "tesla";
  options.record_delay_ns = 1'000'000;
  const std::vector<MessageTable> tables = DriveToTables(drive, options);
  EXPECT_EQ(tables[0].message_type, "imu_msg/msg/IMUmsg");
  EXPECT_EQ(tables[1].message_type, "gps_driver_msgs/msg/GpsMsg");
  const std::string dir = testing::ScratchDir("DriveTables.Ros2");
  Rosbag2WriteOptions rosbag2;
  rosbag2.write_message_definitions = true;  // Iron's table: the custom types need no .msg files
  WriteRosbag2(dir + "/bag", tables, rosbag2);
  const Drive from_db3 = LoadDrive({dir + "/bag"}, {});
  EXPECT_EQ(from_db3.metadata.format, "rosbag2-sqlite3");
  ExpectSameDrive(drive, from_db3);
  EXPECT_EQ(from_db3.metadata.mag_unit_detected, "tesla");
  for (const char* compression : {"", "zstd", "lz4"}) {
    McapWriteOptions mcap;
    mcap.compression = compression;
    WriteMcap(dir + "/drive.mcap", tables, mcap);
    const Drive from_mcap = LoadDrive({dir + "/drive.mcap"}, {});
    EXPECT_EQ(from_mcap.metadata.format, "mcap") << compression;
    ExpectSameDrive(drive, from_mcap);
  }
}

// 60 s of driving a 50 m circle at 10 m/s (omega 0.2 rad/s, lateral accel 2 m/s^2).
Drive CircleDrive() {
  Drive drive;
  const LocalEnu enu(42.33694, -71.0896);
  const double v = 10.0, omega = 0.2, radius = v / omega;
  for (int i = 0; i < 60 * 40; ++i) {
    ImuSample s;
    s.time_ns = kT0 + TimeNs{i} * 25'000'000;
    s.accel_mps2 = {0.0, v * omega, 9.81};
    s.gyro_radps = {0.0, 0.0, omega};
    s.mag_tesla = {20e-6, 0.0, -45e-6};
    drive.imu.samples.push_back(s);
  }
  for (int i = 0; i <= 60; ++i) {
    GpsFix f;
    f.time_ns = kT0 + i * kNanosPerSecond;
    const double angle = omega * i;
    const Eigen::Vector3d lla =
        enu.Reverse(Eigen::Vector3d(radius * std::sin(angle), radius * (1 - std::cos(angle)), 0));
    f.latitude_deg = lla.x();
    f.longitude_deg = lla.y();
    f.altitude_m = 0.0;
    f.hdop = 1.0;
    f.fix_quality = 1;
    const UtmCoordinate utm = LatLonToUtm(f.latitude_deg, f.longitude_deg);
    f.utm_easting_m = utm.easting_m;
    f.utm_northing_m = utm.northing_m;
    f.utm_zone = utm.zone;
    drive.gps.fixes.push_back(f);
  }
  return drive;
}

TEST(DriveTables, GyroScaleIsCheckedAgainstAccelConsistentTurning) {
  Drive drive = CircleDrive();
  EXPECT_EQ(GyroUnitFromTurning(drive.imu, drive.gps).unit, "rad/s");
  EXPECT_EQ(GyroUnitFromTurning(drive.imu, drive.gps).warning, "");
  // GIVEN standard-type tables without orientation and a gyro pi/180 too small.
  DriveTablesOptions options;
  options.layout = DriveTableLayout::kStandard;
  options.mag_unit = "tesla";
  std::vector<MessageTable> tables = DriveToTables(drive, options);
  auto& columns = tables[0].columns;
  columns.erase(std::remove_if(columns.begin(), columns.end(),
                               [](const Column& c) { return c.name.rfind("orientation", 0) == 0; }),
                columns.end());
  for (const char* name : {"angular_velocity.x", "angular_velocity.y", "angular_velocity.z"}) {
    for (double& w : tables[0].Find(name)->numbers) w *= kDegToRad;
  }
  const Drive back = AssembleDrive(Contents(tables), {});
  ASSERT_TRUE(back.metadata.HasWarning("gyro-scale-suspected"));
  for (const Warning& w : back.metadata.warnings) {
    if (w.code == "gyro-scale-suspected") {
      EXPECT_NE(w.message.find("rad/s-twice"), std::string::npos) << w.message;
    }
  }
}

}  // namespace
}  // namespace nav
