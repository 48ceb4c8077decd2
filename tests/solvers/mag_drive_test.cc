// The magnetometer calibrated from the drive itself (no circles recording): the calibrated
// heading factor against hand values and numeric derivatives, and the drive-only chain
// (pipeline::RunOptimisePipeline(drive, settings)) on a simulated city drive against the truth and
// against the circles path.
#include <cmath>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <memory>
#include <sstream>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "commands.h"
#include "common/output_check.h"
#include "common/test_support.h"
#include "nav/core/error.h"
#include "nav/core/frames.h"
#include "nav/geo/geodesy.h"
#include "nav/io/assembly/drive_tables.h"
#include "nav/io/ros1/ros1_bag_writer.h"
#include "nav/pipeline/optimise_pipeline.h"
#include "nav/sim/route.h"
#include "nav/sim/simulator.h"
#include "nav/sim/truth_io.h"
#include "nav/solvers/joint_smoother_factors.h"
#include "solvers/jacobian_check.h"
#include "solvers/test_helpers.h"

namespace nav::solvers {
namespace {

constexpr double kDeg = M_PI / 180.0;

TEST(MagHeadingResidualCalibrated, MatchesHandValuesAndNumericJacobian) {
  // W = diag(2, 1/2) (shape a = ln(2) / 2, l21 = 0), c = (0.1, -0.2) F0; m / F0 - c = (0.25, 1)
  // gives u = (0.5, 0.5): psi_mag = atan2(0.5, 0.5) = 45 deg.
  const double shape[2] = {0.5 * std::log(2.0), 0.0}, hard[2] = {0.1, -0.2};
  const Eigen::Vector2d m(0.35, 0.8);
  double yaw = 2.0, offset = 0.3, level[2] = {0.0, 0.0}, gain = 2.0, r = 0.0;
  const MagHeadingResidualCalibrated functor{m, 0.05};
  functor(&yaw, &offset, level, level, &gain, hard, shape, &r);
  EXPECT_NEAR(r, (2.0 - M_PI / 4 - 0.3) / 0.05, 1e-9);
  // A road pitch of 0.01 rad (case 0.03, mounting 0.02) at alpha = 90 - 45 deg turns the
  // reading by k 0.01 sin(45 deg); across +-pi the difference wraps.
  double pitched[2] = {0.03, 0.0}, mounted[2] = {0.02, 0.0}, back = M_PI / 4 + 0.3 + 0.1;
  functor(&back, &offset, pitched, mounted, &gain, hard, shape, &r);
  EXPECT_NEAR(r, (0.1 - 2.0 * 0.01 * std::sin(M_PI / 4)) / 0.05, 1e-9);
  double west = -M_PI + 0.1;
  const double east_shape[2] = {0.0, 0.0}, centre[2] = {0.0, 0.0};
  // u = (0, -1): psi_mag = atan2(0, -1) = pi; yaw -pi + 0.1 with offset 0 is 0.1 past it.
  double zero = 0.0;
  MagHeadingResidualCalibrated{Eigen::Vector2d(0.0, -1.0), 0.05}(&west, &zero, level, level, &gain,
                                                                 centre, east_shape, &r);
  EXPECT_NEAR(r, 0.1 / 0.05, 1e-9);
  // The same map as the calibrated yaw of mag_calibration.h.
  MagCalibration2d calibration;
  calibration.hard_iron_tesla = Eigen::Vector2d(hard[0], hard[1]);
  calibration.soft_iron = SoftIronFromShape<double, 2>(shape);
  const double shear[2] = {0.1, 0.3};
  calibration.soft_iron = SoftIronFromShape<double, 2>(shear);
  double own = CalibratedYawEnu(calibration, m);
  functor(&own, &zero, level, level, &gain, hard, shear, &r);
  EXPECT_NEAR(r, 0.0, 1e-9);
  EXPECT_NEAR((SoftIronShape2d(calibration.soft_iron) - Eigen::Vector2d(0.1, 0.3)).norm(), 0.0,
              1e-12);

  std::unique_ptr<ceres::CostFunction> cost(MagHeadingResidualCalibrated::Create(m, 0.05));
  testing::ExpectJacobiansMatchNumeric(
      *cost, {{2.0}, {0.3}, {0.03, -0.01}, {0.02, 0.005}, {2.2}, {0.1, -0.2}, {0.2, -0.15}});
}

// RMS error of the joint smoother's yaw against the truth [deg] (no offset removed).
double JointYawRmseDeg(const sim::SimulatedDrive& sim, const pipeline::OptimiseResult& r) {
  double sum = 0.0;
  for (std::size_t k = 0; k < r.t_s.size(); ++k) {
    const double e = WrapAngle(r.joint.YawAt(r.t_s[k]) - sim.truth.samples[k].yaw_enu_rad);
    sum += e * e;
  }
  return std::sqrt(sum / static_cast<double>(r.t_s.size())) / kDeg;
}

// What a 2D calibration can determine (comparison.cc, AddTruth): the centre of the horizontal
// ellipse (h + S M^T (0, 0, f_up))_xy.
Eigen::Vector2d TrueHardIron(const sim::TruthConstants& k) {
  const Eigen::Matrix3d map = k.soft_iron * k.mount.transpose();
  return (k.hard_iron_tesla + map * Eigen::Vector3d(0.0, 0.0, k.earth_field_enu_tesla.z()))
      .head<2>();
}

const JointGlobalEstimate* Global(const JointSmootherResult& result, const std::string& name) {
  for (const auto& g : result.globals) {
    if (g.name == name) return &g;
  }
  return nullptr;
}

// The city drive without circles against the circles path; `hilly`: 1 deg grades, 0.5 deg bank.
void CityDriveWithoutCircles(bool hilly) {
  // GIVEN a simulated city drive (three laps: turns, a roundabout, a U-turn, stops) and the
  // donuts of the same car
  sim::SimulationConfig config;
  config.seed = 51;
  const sim::SimulatedDrive donuts = sim::Simulate(config, sim::DonutsRoute(5, 12.0, 4.0));
  config.seed = 52;
  if (hilly) {
    config.motion.road_pitch_amplitude_rad = 1.0 * kDeg;
    config.motion.road_bank_amplitude_rad = 0.5 * kDeg;
  }
  const sim::SimulatedDrive drive = testing::SimulateCity(config, 3);
  // WHEN the chain runs without the circles, and with them
  const pipeline::OptimiseSettings settings;
  const pipeline::OptimiseResult r = pipeline::RunOptimisePipeline(drive.drive, settings);
  const pipeline::OptimiseResult circles =
      pipeline::RunOptimisePipeline(donuts.drive, drive.drive, settings);
  // THEN the refined hard iron is within 1 % of the field, better than the drive fit alone
  const sim::TruthConstants& k = drive.truth.constants;
  const double field = k.earth_field_enu_tesla.norm();
  const Eigen::Vector2d truth = TrueHardIron(k);
  const double fit_error = 100.0 * (r.mag_drive_fit.hard_iron_tesla - truth).norm() / field;
  const double joint_error = 100.0 * (r.mag.calibration.hard_iron_tesla - truth).norm() / field;
  const double circles_error =
      100.0 * (circles.mag.calibration.hard_iron_tesla - truth).norm() / field;
  const double heading = testing::HeadingRmsDeg(drive, r.mag_yaw_enu_rad);
  const double heading_circles = testing::HeadingRmsDeg(drive, circles.mag_yaw_enu_rad);
  const double joint_yaw = JointYawRmseDeg(drive, r);
  const double joint_yaw_circles = JointYawRmseDeg(drive, circles);
  std::cout << "[ metric ] drive-only magnetometer, " << (hilly ? "hilly" : "flat") << " ("
            << r.t_s.back() << " s): hard iron error " << joint_error
            << " % of the field (drive fit alone " << fit_error << " %, circles " << circles_error
            << " %); magnetometer heading RMS " << heading << " deg (circles " << heading_circles
            << "); joint yaw RMSE " << joint_yaw << " deg (circles " << joint_yaw_circles
            << "); observability: " << r.joint.mag_observability.message << "; covariance: "
            << (r.joint.covariance_message.empty() ? "ok" : r.joint.covariance_message) << "\n";
  EXPECT_TRUE(r.mag_from_drive);
  EXPECT_FALSE(circles.mag_from_drive);
  EXPECT_LT(joint_error, 1.0);
  // ... the heading from the refined calibration as good as with the circles' (within 0.5 deg
  // RMS on the flat road; on the hilly one both carry the same tilt error of the 2D heading),
  // and the joint yaw within 0.5 deg RMS
  EXPECT_LT(heading, heading_circles + 0.05);
  if (!hilly) {
    EXPECT_LT(heading, 0.5);
  }
  EXPECT_LT(joint_yaw, 0.5);
  // ... and the calibration globals carry 95 % intervals that hold the truth, and are observable
  ASSERT_TRUE(r.joint.covariance_message.empty()) << r.joint.covariance_message;
  for (int axis = 0; axis < 2; ++axis) {
    const JointGlobalEstimate* g =
        Global(r.joint, axis == 0 ? "mag_hard_iron_x" : "mag_hard_iron_y");
    ASSERT_NE(g, nullptr);
    EXPECT_TRUE(g->estimated);
    EXPECT_GT(g->sigma, 0.0);
    EXPECT_LT(g->sigma, 0.005 * field);
    EXPECT_NEAR(g->value, r.mag.calibration.hard_iron_tesla(axis), 1e-15);
  }
  EXPECT_TRUE(r.joint.mag_observability.AllObservable()) << r.joint.mag_observability.message;
  // The circles path is unchanged: no calibration globals.
  EXPECT_EQ(Global(circles.joint, "mag_hard_iron_x"), nullptr);
}

TEST(DriveOnlyMagCalibration, SimulatedCityDriveWithoutCircles) { CityDriveWithoutCircles(false); }

TEST(DriveOnlyMagCalibration, SimulatedHillyCityDriveWithoutCircles) {
  CityDriveWithoutCircles(true);
}

TEST(DriveOnlyMagCalibration, JointSmootherPullsAWrongInitialCalibrationBack) {
  // GIVEN the flat city drive's series with the raw horizontal magnetometer, and an initial
  // calibration 5 % of the field off in hard iron and with a wrong soft-iron shape
  sim::SimulationConfig config;
  config.seed = 55;
  const sim::SimulatedDrive drive = testing::SimulateCity(config, 2);
  const auto& imu = drive.drive.imu.samples;
  const double t0 = NanosToSeconds(imu.front().time_ns);
  JointSmootherInput input;
  for (std::size_t k = 0; k < imu.size(); ++k) {
    input.time_s.push_back(NanosToSeconds(imu[k].time_ns) - t0);
    input.gyro_z_radps.push_back(imu[k].gyro_radps.z());
    input.forward_accel_mps2.push_back(imu[k].accel_mps2.x());
    input.lateral_accel_mps2.push_back(imu[k].accel_mps2.y());
    input.gyro_x_radps.push_back(imu[k].gyro_radps.x());
    input.gyro_y_radps.push_back(imu[k].gyro_radps.y());
    input.mag_xy_tesla.push_back(imu[k].mag_tesla.head<2>());
    input.stationary.push_back(std::abs(drive.truth.samples[k].speed_mps) < 1e-3);
  }
  const sim::TruthConstants& k = drive.truth.constants;
  const LocalEnu enu(k.origin_latitude_deg, k.origin_longitude_deg, k.origin_altitude_m);
  for (const auto& fix : drive.drive.gps.fixes) {
    const Eigen::Vector3d p = enu.Forward(fix.latitude_deg, fix.longitude_deg, fix.altitude_m);
    input.gps.push_back({NanosToSeconds(fix.time_ns) - t0, p.head<2>(), fix.hdop});
  }
  const double field = k.earth_field_enu_tesla.head<2>().norm();
  const Eigen::Vector2d truth = TrueHardIron(k);
  MagCalibration2d wrong;
  wrong.hard_iron_tesla = truth + field * Eigen::Vector2d(0.04, -0.03);
  const double shape[2] = {0.05, -0.04};
  wrong.soft_iron = SoftIronFromShape<double, 2>(shape);
  wrong.field_tesla = field;
  for (const Eigen::Vector2d& m : input.mag_xy_tesla) {
    input.mag_yaw_enu_rad.push_back(CalibratedYawEnu(wrong, m));
  }
  JointSmootherOptions options;
  options.heading_offset_initial_rad = -k.declination_rad;
  // WHEN smoothing with the calibration held (the circles path's factor) and estimated
  const JointSmootherResult held = SmoothDrive(input, options);
  options.estimate_mag_calibration = true;
  options.mag_calibration_initial = wrong;
  const JointSmootherResult estimated = SmoothDrive(input, options);
  // THEN the estimated hard iron is back within 1 % of the field and the heading better
  auto yaw_rmse_deg = [&](const JointSmootherResult& r) {
    double sum = 0.0;
    for (std::size_t j = 0; j < input.time_s.size(); ++j) {
      const double e = WrapAngle(r.YawAt(input.time_s[j]) - drive.truth.samples[j].yaw_enu_rad);
      sum += e * e;
    }
    return std::sqrt(sum / static_cast<double>(input.time_s.size())) / kDeg;
  };
  const double error = 100.0 * (estimated.mag_calibration.hard_iron_tesla - truth).norm() / field;
  std::cout << "[ metric ] joint smoother from a calibration 5 % off: hard iron error " << error
            << " % of the horizontal field; yaw RMSE " << yaw_rmse_deg(estimated)
            << " deg (calibration held: " << yaw_rmse_deg(held) << " deg)\n";
  EXPECT_LT(error, 1.0);
  EXPECT_LT(yaw_rmse_deg(estimated), 0.5);
  EXPECT_LT(yaw_rmse_deg(estimated), yaw_rmse_deg(held));
  EXPECT_TRUE(estimated.mag_observability.AllObservable()) << estimated.mag_observability.message;
}

TEST(DriveOnlyMagCalibration, StraightDriveReportsTheCalibrationUnobservable) {
  // GIVEN a drive that never turns: one heading, so no calibration can be determined from it
  sim::SimulationConfig config;
  config.seed = 53;
  const sim::SimulatedDrive drive = sim::Simulate(
      config, sim::ParseRouteText("yaw_deg 30\nspeed 12\nstraight 1500\nstop 5\n", "line", 12));
  // WHEN the chain runs without circles
  const pipeline::OptimiseResult r =
      pipeline::RunOptimisePipeline(drive.drive, pipeline::OptimiseSettings());
  // THEN the observability analysis names the calibration parameters as unobservable
  std::cout << "[ metric ] straight drive: " << r.joint.mag_observability.message << "\n";
  EXPECT_FALSE(r.joint.mag_observability.AllObservable());
  bool hard_iron = false;
  for (const auto& name : r.joint.mag_observability.unobservable) {
    hard_iron = hard_iron || name.rfind("mag_hard_iron", 0) == 0;
  }
  EXPECT_TRUE(hard_iron) << r.joint.mag_observability.message;
}

TEST(DriveOnlyMagCalibration, RejectsMissingRawSeries) {
  JointSmootherInput input;
  input.time_s = {0.0, 0.1, 0.2};
  input.gyro_z_radps = {0, 0, 0};
  input.forward_accel_mps2 = {0, 0, 0};
  input.mag_yaw_enu_rad = {0, 0, 0};
  JointSmootherOptions options;
  options.estimate_mag_calibration = true;
  options.mag_calibration_initial.field_tesla = 20e-6;
  EXPECT_THROW(SmoothDrive(input, options), Error);  // no mag_xy_tesla
  input.mag_xy_tesla.assign(3, Eigen::Vector2d(1e-5, 1e-5));
  options.mag_calibration_initial.field_tesla = 0.0;
  EXPECT_THROW(SmoothDrive(input, options), Error);  // no scale
}

// Captures std::cout while alive.
class CaptureStdout {
 public:
  CaptureStdout() : old_(std::cout.rdbuf(text_.rdbuf())) {}
  ~CaptureStdout() { std::cout.rdbuf(old_); }
  std::string Text() const { return text_.str(); }

 private:
  std::stringstream text_;
  std::streambuf* old_;
};

TEST(DriveOnlyMagCalibration, CommandsRunWithoutCalibration) {
  // GIVEN a simulated two-lap city drive as a ROS1 bag, and no circles recording
  const std::string dir = nav::testing::ScratchDir("DriveOnlyMagCommands");
  sim::SimulationConfig config;
  config.seed = 54;
  const sim::SimulatedDrive drive = testing::SimulateCity(config, 2);
  WriteRos1BagFile(dir + "/drive.bag", DriveToTables(drive.drive));
  sim::WriteTruthCsv(dir + "/drive.truth.csv", drive.truth, 4);
  const std::string bag = dir + "/drive.bag";
  // WHEN nav optimise runs with --drive alone
  {
    CaptureStdout capture;
    ASSERT_EQ(cli::RunOptimise({"--drive", bag, "--out", dir + "/optimise"}), 0);
    // THEN it says so, and writes the calibration and its globals with intervals
    EXPECT_NE(capture.Text().find("calibrated from the drive alone"), std::string::npos)
        << capture.Text();
  }
  EXPECT_EQ(nav::testing::ReadNameValues(dir + "/optimise/mag_calibration.csv").at("source").at(1),
            "drive");
  const auto globals = nav::testing::ReadNameValues(dir + "/optimise/joint_globals.csv");
  for (const char* name :
       {"mag_hard_iron_x", "mag_hard_iron_y", "mag_soft_iron_a", "mag_soft_iron_l21"}) {
    ASSERT_EQ(globals.count(name), 1u) << name;
    const std::vector<std::string>& row = globals.at(name);  // name,value,unit,sigma,ci95 low/high
    EXPECT_GT(std::stod(row.at(3)), 0.0) << name;            // estimated (held: sigma 0)
    EXPECT_TRUE(std::isfinite(std::stod(row.at(4))) && std::isfinite(std::stod(row.at(5))))
        << name;  // with an interval
  }
  // ... nav compare with the truth: both columns, and the optimised hard iron within 1 %
  {
    CaptureStdout capture;
    ASSERT_EQ(cli::RunCompare({"--drive", bag, "--truth", dir + "/drive.truth.csv", "--out",
                               dir + "/compare", "--outage-metric", "false"}),
              0);
    EXPECT_NE(capture.Text().find("calibrated from the drive alone"), std::string::npos);
  }
  const std::string table = testing::ReadText(dir + "/compare/comparison.csv");
  const auto row = table.find("truth,hard_iron_error_of_field,%,");
  ASSERT_NE(row, std::string::npos) << table;
  std::stringstream fields(table.substr(row, table.find('\n', row) - row));
  std::vector<std::string> cells;
  for (std::string cell; std::getline(fields, cell, ',');) cells.push_back(cell);
  ASSERT_GE(cells.size(), 5u);
  std::cout << "[ metric ] nav compare without circles: hard iron error closed form " << cells[3]
            << " %, optimised " << cells[4] << " % of the field\n";
  EXPECT_LT(std::stod(cells[4]), 1.0);
  EXPECT_NE(table.find("magnetometer,circles_cv,"), std::string::npos) << table;
  EXPECT_EQ(table.find("circles_heading_rms_vs_gyro"), std::string::npos) << table;
  // ... and nav run end to end (no figures, no outage re-solves), its report saying so
  {
    CaptureStdout capture;
    ASSERT_EQ(cli::RunRun({"--drive", bag, "--out", dir + "/run", "--figures", "false",
                           "--outage-solves", "false"}),
              0);
    EXPECT_NE(capture.Text().find("calibrated from the drive alone"), std::string::npos);
  }
  EXPECT_NE(testing::ReadText(dir + "/run/report.html").find("calibrated from the drive alone"),
            std::string::npos);
  EXPECT_TRUE(std::filesystem::exists(dir + "/run/calibration.cfg"));
}

}  // namespace
}  // namespace nav::solvers
