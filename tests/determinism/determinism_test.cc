// Determinism: the same inputs and options give bit-identical outputs across runs and thread
// counts. Outputs are compared through a fingerprint holding the bytes of every number (so NaN
// payloads, -0.0 and the last bit count) and every string, in order.
#include <cstdio>
#include <cstring>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "common/synthetic_drive.h"
#include "common/test_support.h"
#include "nav/closed_form/pipeline.h"
#include "nav/io/assembly/drive_tables.h"
#include "nav/io/assembly/load.h"
#include "nav/io/ros1/ros1_bag.h"
#include "nav/io/ros1/ros1_bag_writer.h"
#include "nav/io/ros2/mcap.h"
#include "nav/io/ros2/rosbag2.h"
#include "nav/io/text/csv.h"
#include "nav/io/text/csv_writer.h"
#include "nav/solvers/mag_calibration.h"

namespace nav {
namespace {

class Fingerprint {
 public:
  template <typename T>
  void Raw(const T& value) {
    char bytes[sizeof(T)];
    std::memcpy(bytes, &value, sizeof(T));
    out_.append(bytes, sizeof(T));
  }
  void Text(const std::string& text) {
    Raw(text.size());
    out_ += text;
  }
  void Numbers(const std::vector<double>& values) {
    Raw(values.size());
    for (const double v : values) Raw(v);
  }
  void Texts(const std::vector<std::string>& texts) {
    Raw(texts.size());
    for (const std::string& t : texts) Text(t);
  }
  template <typename Derived>
  void Matrix(const Eigen::MatrixBase<Derived>& m) {
    for (Eigen::Index i = 0; i < m.size(); ++i) Raw(m.derived().data()[i]);
  }
  void Skips(const SkipCounts& skips) {
    for (const auto& [kind, count] : skips.counts()) {
      Text(kind);
      Raw(count);
    }
  }
  void Warnings(const std::vector<Warning>& warnings) {
    for (const Warning& w : warnings) {
      Text(w.code);
      Text(w.message);
    }
  }
  const std::string& str() const { return out_; }

 private:
  std::string out_;
};

std::string Of(const LogContents& contents) {
  Fingerprint f;
  f.Texts(contents.files);
  f.Text(contents.format);
  for (const MessageTable& table : contents.tables) {
    f.Text(table.topic);
    f.Text(table.message_type);
    f.Text(table.message_definition);
    f.Raw(table.record_time_ns.size());
    for (const TimeNs t : table.record_time_ns) f.Raw(t);
    for (const Column& column : table.columns) {
      f.Text(column.name);
      f.Numbers(column.numbers);
      f.Texts(column.texts);
    }
  }
  f.Warnings(contents.warnings);
  f.Skips(contents.skipped);
  return f.str();
}

void AddStream(Fingerprint& f, const StreamInfo& s) {
  f.Texts(s.source_files);
  f.Text(s.topic);
  f.Text(s.message_type);
  f.Text(s.clock);
  f.Text(s.clock_reason);
  f.Raw(s.count);
  f.Raw(s.rate_hz);
  f.Raw(s.duration_s);
  for (const Gap& g : s.gaps) {
    f.Raw(g.start_ns);
    f.Raw(g.end_ns);
  }
}

std::string Of(const Drive& drive) {
  Fingerprint f;
  for (const ImuSample& s : drive.imu.samples) {
    f.Raw(s.time_ns);
    f.Matrix(s.accel_mps2);
    f.Matrix(s.gyro_radps);
    f.Matrix(s.mag_tesla);
    f.Raw(s.onboard.yaw_enu_rad);
    f.Raw(s.onboard.pitch_rad);
    f.Raw(s.onboard.roll_rad);
  }
  f.Texts(drive.imu.raw_sentences);
  for (const GpsFix& g : drive.gps.fixes) {
    f.Raw(g.time_ns);
    for (const double v : {g.latitude_deg, g.longitude_deg, g.altitude_m, g.hdop, g.utm_easting_m,
                           g.utm_northing_m}) {
      f.Raw(v);
    }
    for (const int v : {g.fix_quality, g.satellites, g.utm_zone, g.utm_northern ? 1 : 0}) f.Raw(v);
  }
  f.Texts(drive.gps.raw_sentences);
  const DriveMetadata& m = drive.metadata;
  f.Texts(m.source_files);
  f.Text(m.format);
  AddStream(f, m.imu);
  AddStream(f, m.gps);
  f.Text(m.mag_unit_detected);
  f.Text(m.gyro_unit_detected);
  for (const RecordingSegment& s : m.segments) {
    f.Raw(s.start_ns);
    f.Raw(s.end_ns);
  }
  f.Warnings(m.warnings);
  f.Skips(m.skipped);
  return f.str();
}

// A 6-minute city drive at 40 Hz with noise (its IMU CSV is over 2 MiB, so two CSV threads
// split it) and 3 minutes of circles.
struct Drives {
  Drive circles;
  Drive city;
};

const Drives& TestDrives() {
  static const Drives drives = [] {
    testing::SyntheticOptions o;
    o.accel_noise_mps2 = 0.05;
    o.gyro_noise_radps = 0.002;
    o.mag_noise_tesla = 2e-7;
    o.gps_noise_m = 2.0;
    o.hard_iron = {3e-6, -2e-6};
    o.accel_x_bias_mps2 = 0.1;
    Drives d;
    d.circles = testing::MakeCircles(o, 180.0).drive;
    d.city = testing::MakeSyntheticDrive(testing::CityDrive(6.0), o).drive;
    return d;
  }();
  return drives;
}

LogContents ReadCsvs(const std::vector<MessageTable>& tables, int threads) {
  LogContents contents;
  CsvReadOptions options;
  options.threads = threads;
  for (const MessageTable& table : tables) {
    const std::string text = WriteCsv(table);
    LogContents one = ReadCsv({table.topic + ".csv", text}, options);
    contents.format = one.format;
    contents.files.push_back(table.topic + ".csv");
    for (MessageTable& t : one.tables) contents.tables.push_back(std::move(t));
    contents.warnings.insert(contents.warnings.end(), one.warnings.begin(), one.warnings.end());
    contents.skipped.Merge(one.skipped);
  }
  return contents;
}

TEST(Determinism, CsvReadAndAssemblyIdenticalAcrossRunsAndThreadCounts) {
  const std::vector<MessageTable> tables = DriveToTables(TestDrives().city);
  ASSERT_GT(WriteCsv(tables.front()).size(), 2u << 20);  // large enough to be split
  const LogContents one = ReadCsvs(tables, 1);
  const std::string reference = Of(one);
  EXPECT_EQ(Of(ReadCsvs(tables, 1)), reference);
  const LogContents two = ReadCsvs(tables, 2);
  EXPECT_TRUE(Of(two) == reference) << "CSV with 2 threads differs from 1 thread";
  const Drive drive_one = AssembleDrive(one, LoadOptions{});
  ASSERT_GT(drive_one.imu.size(), 10000u);
  EXPECT_TRUE(Of(AssembleDrive(one, LoadOptions{})) == Of(drive_one));
  EXPECT_TRUE(Of(AssembleDrive(two, LoadOptions{})) == Of(drive_one));
}

TEST(Determinism, BinaryReadersIdenticalAcrossRuns) {
  const std::vector<MessageTable> lab4 = DriveToTables(TestDrives().city);
  DriveTablesOptions ros2_options;
  ros2_options.ros2 = true;
  const std::vector<MessageTable> ros2 = DriveToTables(TestDrives().city, ros2_options);

  const std::string bag = WriteRos1Bag(lab4, {Ros1Compression::kLz4});
  const LogContents bag_a = ReadRos1Bag({"d.bag", bag});
  EXPECT_TRUE(Of(ReadRos1Bag({"d.bag", bag})) == Of(bag_a));
  const Drive drive_a = AssembleDrive(bag_a, LoadOptions{});
  EXPECT_TRUE(Of(AssembleDrive(ReadRos1Bag({"d.bag", bag}), LoadOptions{})) == Of(drive_a));

  const std::string mcap = EncodeMcap(ros2, {});
  const LogContents mcap_a = ReadMcap({"d.mcap", mcap}, {});
  EXPECT_TRUE(Of(ReadMcap({"d.mcap", mcap}, {})) == Of(mcap_a));

  const std::string folder = testing::ScratchDir("determinism_rosbag2") + "/bag";
  Rosbag2WriteOptions rosbag2_options;
  rosbag2_options.write_message_definitions = true;  // the lab4 types are not built in
  WriteRosbag2(folder, ros2, rosbag2_options);
  const LogContents db_a = ReadRosbag2(folder, {});
  ASSERT_FALSE(db_a.tables.empty());
  EXPECT_TRUE(Of(ReadRosbag2(folder, {})) == Of(db_a));
}

std::string Of(const closed_form::ClosedFormResult& r) {
  Fingerprint f;
  f.Raw(r.calibrated);
  const closed_form::MagCalibration& c = r.calibration.calibration;
  for (const double v : {c.center_x_tesla, c.center_y_tesla, c.theta_rad, c.sigma}) f.Raw(v);
  f.Raw(r.initial_yaw_rad);
  f.Numbers(r.gyro_yaw_rad);
  f.Numbers(r.onboard_yaw_rad);
  f.Numbers(r.DeadReckoningYawSeries());
  const closed_form::DeadReckoningResult& d = r.dead_reckoning;
  for (const auto* v :
       {&d.ve_mps, &d.vn_mps, &d.east_m, &d.north_m, &d.east_aligned_m, &d.north_aligned_m}) {
    f.Numbers(*v);
  }
  f.Raw(d.rotation_rad);
  f.Raw(d.offset_east_m);
  f.Raw(d.offset_north_m);
  f.Warnings(r.warnings);
  return f.str();
}

TEST(Determinism, ClosedFormPipelineIdenticalAcrossRuns) {
  const closed_form::ClosedFormPipeline pipeline{closed_form::ClosedFormOptions{}};
  closed_form::ClosedFormResult a, b;
  pipeline.Run(&TestDrives().circles, TestDrives().city, &a);
  pipeline.Run(&TestDrives().circles, TestDrives().city, &b);
  ASSERT_TRUE(a.calibrated);
  ASSERT_FALSE(a.dead_reckoning.east_m.empty());
  EXPECT_TRUE(Of(a) == Of(b));
}

template <int kDim>
std::string Of(const solvers::MagCalibrationResult<kDim>& r) {
  Fingerprint f;
  f.Matrix(r.calibration.hard_iron_tesla);
  f.Matrix(r.calibration.soft_iron);
  f.Raw(r.calibration.field_tesla);
  f.Raw(r.rms_distance_tesla);
  f.Raw(r.noise_sigma_tesla);
  f.Raw(r.variance_factor);
  f.Raw(r.outliers);
  f.Raw(static_cast<int>(r.fit_type));
  f.Raw(r.summary.final_cost);
  f.Raw(r.summary.iterations.size());
  for (const solvers::MagFitCandidate& c : r.candidates) f.Raw(c.bic);
  if (r.covariance) f.Matrix(*r.covariance);
  return f.str();
}

// The magnetometer fits (dense, small: MakeSolverOptions evaluates them on one thread whatever
// `threads` says) give the same bits with 1, 2 and 4 threads. Before, Ceres summed per-thread
// partial costs, and the planar 3D fit's weakly held soft-iron terms differed by ~1e-7.
TEST(Determinism, MagnetometerFitsIdenticalAcrossRunsAndThreadCounts) {
  std::vector<Eigen::Vector3d> mag;
  std::vector<Eigen::Vector2d> horizontal;
  for (const ImuSample& s : TestDrives().circles.imu.samples) {
    mag.push_back(s.mag_tesla);
    horizontal.push_back(s.mag_tesla.head<2>());
  }
  auto options = [](int threads) {
    solvers::MagCalibrationOptions o;
    o.solver.threads = threads;
    return o;
  };
  const std::string ellipsoid = Of(solvers::FitMagEllipsoid(mag, options(1)));
  const std::string ellipse = Of(solvers::FitMagEllipse(horizontal, options(1)));
  for (const int threads : {1, 2, 4}) {
    SCOPED_TRACE(threads);
    EXPECT_TRUE(Of(solvers::FitMagEllipsoid(mag, options(threads))) == ellipsoid);
    EXPECT_TRUE(Of(solvers::FitMagEllipse(horizontal, options(threads))) == ellipse);
  }
}

}  // namespace
}  // namespace nav
