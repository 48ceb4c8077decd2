// The solver problems on drives from the simulator (nav/sim), checked against its ground truth.
#include <algorithm>
#include <cmath>
#include <iostream>
#include <vector>

#include <gtest/gtest.h>
#include <Eigen/Geometry>

#include "nav/core/frames.h"
#include "nav/sim/route.h"
#include "nav/sim/simulator.h"
#include "nav/solvers/mag_calibration.h"
#include "nav/solvers/yaw_smoother.h"
#include "solvers/test_helpers.h"

namespace nav::solvers {
namespace {

using testing::HeadingRmsDeg;

constexpr double kDeg = M_PI / 180.0;

TEST(SimulatedDonuts, MagEllipseFitBeatsReportCalibration) {
  // GIVEN the simulator's donuts recording (5 circles of 12 m at 4 m/s, default distortion,
  // noise and disturbance bursts)
  sim::SimulationConfig config;
  config.seed = 11;
  config.mag.disturbance_rate_per_min = 3.0;
  const sim::SimulatedDrive sim = sim::Simulate(config, sim::DonutsRoute(5, 12.0, 4.0));
  std::vector<Eigen::Vector2d> xy;
  for (const auto& sample : sim.drive.imu.samples) xy.push_back(sample.mag_tesla.head<2>());
  // WHEN fitting the 2D ellipse (auto fit type)
  MagCalibrationOptions options;
  const auto result = FitMagEllipse(xy, options);
  // THEN the hard iron matches the truth's effective 2D centre: the 3D offset plus the
  // distorted vertical field, which is constant in the sensor frame of a level car
  const auto& constants = sim.truth.constants;
  const Eigen::Vector3d vertical_case =
      constants.mount.transpose() * Eigen::Vector3d(0, 0, constants.earth_field_enu_tesla.z());
  const Eigen::Vector2d centre_truth =
      (constants.hard_iron_tesla + constants.soft_iron * vertical_case).head<2>();
  const double field = constants.earth_field_enu_tesla.norm();
  const double centre_error = (result.calibration.hard_iron_tesla - centre_truth).norm();
  EXPECT_LT(centre_error, 0.01 * field)
      << "centre " << result.calibration.hard_iron_tesla.transpose() << " truth "
      << centre_truth.transpose();
  EXPECT_EQ(result.fit_type, MagFitType::kSym);
  // ... and the heading error is below 0.5 deg RMS and below the report-style calibration's
  const double rms = HeadingRmsDeg(
      sim, [&](std::size_t k) { return CalibratedYawEnu(result.calibration, xy[k]); });
  Eigen::Vector2d lo = xy.front(), hi = xy.front();
  for (const auto& p : xy) lo = lo.cwiseMin(p), hi = hi.cwiseMax(p);
  const Eigen::Vector2d report_centre = (lo + hi) / 2.0;
  double r_max = 0.0, r_min = 1.0, angle = 0.0;
  for (const auto& p : xy) {
    const double r = (p - report_centre).norm();
    if (r > r_max)
      r_max = r, angle = std::atan2(p.y() - report_centre.y(), p.x() - report_centre.x());
    r_min = std::min(r_min, r);
  }
  const Eigen::Matrix2d rot = Eigen::Rotation2Dd(angle).toRotationMatrix();
  const Eigen::Matrix2d report_soft =
      rot * Eigen::Vector2d(r_min / r_max, 1.0).asDiagonal() * rot.transpose();
  const double report_rms = HeadingRmsDeg(sim, [&](std::size_t k) {
    const Eigen::Vector2d u = report_soft * (xy[k] - report_centre);
    return MagneticYawEnu(u.x(), u.y());
  });
  std::cout << "[ metric ] simulated donuts: heading RMS " << rms << " deg (report-style "
            << report_rms << " deg), centre error " << centre_error * 1e6 << " uT, "
            << result.outliers << " outliers of " << result.samples << "\n";
  EXPECT_LT(rms, 0.5);
  EXPECT_LT(rms, report_rms);
  // Started from the closed-form pipeline's calibration, the fit lands on the same solution.
  std::vector<double> x, y;
  for (const auto& p : xy) x.push_back(p.x()), y.push_back(p.y());
  const closed_form::SoftIronOptions closed_options{closed_form::SoftIronAngleRule::kAtan2, true};
  const auto closed = closed_form::CalibrateMagnetometer(x, y, closed_options).calibration;
  const auto from_closed = FitMagEllipse(xy, options, InitialFromClosedForm(closed, xy));
  EXPECT_LT((from_closed.calibration.hard_iron_tesla - result.calibration.hard_iron_tesla).norm(),
            1e-9);
  EXPECT_LT((from_closed.calibration.soft_iron - result.calibration.soft_iron).norm(), 1e-4);
}

TEST(SimulatedDrive, YawSmootherWithDonutsCalibration) {
  // GIVEN a donuts recording and a city drive of the same car (same distortion, other seeds)
  sim::SimulationConfig config;
  config.seed = 21;
  const sim::SimulatedDrive donuts = sim::Simulate(config, sim::DonutsRoute(5, 12.0, 4.0));
  config.seed = 22;
  const std::string route_text =
      "yaw_deg 90\nspeed 12\nstraight 200\nturn left 15 90\nstraight 300\nstop 10\n"
      "turn right 20 90\nstraight 200\nroundabout 12 90\nstraight 300\nuturn left 10\n"
      "straight 400\nstop 5\nlaps 3\n";
  const sim::SimulatedDrive drive =
      sim::Simulate(config, sim::ParseRouteText(route_text, "city", 13.0));
  std::vector<Eigen::Vector2d> donut_xy;
  for (const auto& sample : donuts.drive.imu.samples)
    donut_xy.push_back(sample.mag_tesla.head<2>());
  MagCalibrationOptions mag_options;
  const auto calibration = FitMagEllipse(donut_xy, mag_options).calibration;
  // WHEN smoothing yaw from the gyro and the calibrated magnetometer (offset: the declination)
  YawSmootherInput input;
  for (const auto& sample : drive.drive.imu.samples) {
    input.time_s.push_back(NanosToSeconds(sample.time_ns - drive.drive.imu.samples[0].time_ns));
    input.gyro_z_radps.push_back(sample.gyro_radps.z());
    input.mag_yaw_enu_rad.push_back(
        CalibratedYawEnu(calibration, Eigen::Vector2d(sample.mag_tesla.head<2>())));
  }
  YawSmootherOptions options;
  options.heading_offset_rad = -drive.truth.constants.declination_rad;
  const YawSmootherResult result = SmoothYaw(input, options);
  // THEN the yaw error (after its constant part, the mounting yaw) is below 0.5 deg RMS and
  // far below the calibrated magnetometer's own
  const double rms =
      HeadingRmsDeg(drive, [&](std::size_t k) { return result.YawAt(input.time_s[k]); });
  const double mag_rms = HeadingRmsDeg(
      drive, [&](std::size_t k) { return input.mag_yaw_enu_rad[k] + options.heading_offset_rad; });
  std::cout << "[ metric ] simulated city drive (" << input.time_s.back()
            << " s): smoothed yaw RMS " << rms << " deg, calibrated magnetometer " << mag_rms
            << " deg\n";
  EXPECT_LT(rms, 0.5);
  EXPECT_LT(rms, 0.5 * mag_rms);
}

}  // namespace
}  // namespace nav::solvers
