// The joint smoother's heading on a simulated 1 Hz drive (ramirez-adr's IMU rate) against the
// truth: with a magnetometer calibration that does not belong to the drive (the magnetic heading
// re-weighting, pipeline::OptimiseSettings::mag_reweight) and with keyframe stride 1 (one IMU
// sample per keyframe interval). docs/solvers/mag-reweighting.md, "Magnetometer re-weighting" and
// "Low-rate IMU logs".
#include <cmath>
#include <iostream>
#include <vector>

#include <gtest/gtest.h>
#include <Eigen/Geometry>

#include "nav/core/frames.h"
#include "nav/pipeline/optimise_pipeline.h"
#include "nav/sim/route.h"
#include "nav/sim/simulator.h"
#include "nav/solvers/initial_yaw.h"
#include "nav/solvers/mag_calibration.h"
#include "test_helpers.h"

namespace nav::solvers {
namespace {

// Circles (40 Hz donuts, seed 5) and a two-lap city drive of the same car with its IMU at 1 Hz
// (seed 6); `calibration` is the 2D fit on the circles.
struct LowRateDrive {
  sim::SimulatedDrive drive;
  MagCalibration2d calibration;
};

const LowRateDrive& OneHertzDrive() {
  static const LowRateDrive data = [] {
    LowRateDrive d;
    sim::SimulationConfig config;
    config.seed = 5;
    std::vector<Eigen::Vector2d> xy;
    for (const auto& s : sim::Simulate(config, sim::DonutsRoute(3, 12.0, 4.0)).drive.imu.samples) {
      xy.push_back(s.mag_tesla.head<2>());
    }
    const MagCalibrationOptions mag_options;
    d.calibration = FitMagEllipse(xy, mag_options).calibration;
    config.seed = 6;
    config.imu.rate_hz = 1.0;
    d.drive = testing::SimulateCity(config, 2);
    return d;
  }();
  return data;
}

// Joint smoother heading RMSE against the truth [deg] (constant offset removed, outside
// magnetic disturbances).
double JointHeadingRmsDeg(const sim::SimulatedDrive& drive, const pipeline::OptimiseResult& r) {
  return testing::HeadingRmsDeg(drive, [&](std::size_t k) { return r.joint.YawAt(r.t_s[k]); });
}

pipeline::OptimiseResult RunOneHertz(const MagCalibration2d& calibration,
                                     const pipeline::OptimiseSettings& settings) {
  return pipeline::RunOptimisePipeline(calibration, OneHertzDrive().drive.drive, settings);
}

TEST(LowRateHeading, WrongCalibrationIsDownWeighted) {
  const LowRateDrive& d = OneHertzDrive();
  // Another car's calibration: the hard iron 40 % of the field off (a heading error of up to
  // 24 deg that turns with the heading).
  MagCalibration2d wrong = d.calibration;
  wrong.hard_iron_tesla += 0.4 * d.calibration.field_tesla * Eigen::Vector2d(0.6, -0.8);
  pipeline::OptimiseSettings settings;
  settings.mag_error_model = "reweight";  // the global inflation (not the error model)
  const pipeline::OptimiseResult reweighted = RunOneHertz(wrong, settings);
  // The level GPS and the gyro reach alone: the drive without magnetometer samples.
  Drive no_mag = d.drive.drive;
  for (auto& s : no_mag.imu.samples) s.mag_tesla.setConstant(kNaN);
  const pipeline::OptimiseResult gps_gyro =
      pipeline::RunOptimisePipeline(d.calibration, no_mag, settings);
  settings.mag_reweight = false;
  const pipeline::OptimiseResult followed = RunOneHertz(wrong, settings);
  const double reweighted_deg = JointHeadingRmsDeg(d.drive, reweighted);
  const double gps_gyro_deg = JointHeadingRmsDeg(d.drive, gps_gyro);
  const double followed_deg = JointHeadingRmsDeg(d.drive, followed);
  const double mag_deg = testing::HeadingRmsDeg(d.drive, reweighted.mag_yaw_enu_rad);
  const pipeline::OptimiseResult::MagReweight& w = reweighted.mag_reweight;
  std::cout << "[ metric ] joint heading RMSE vs truth: GPS + gyro only " << gps_gyro_deg
            << " deg, wrong calibration re-weighted " << reweighted_deg << " deg (whitened RMS "
            << w.whitened_rms_before << " -> " << w.whitened_rms_after << ", sigma "
            << w.sigma_before_rad * 180.0 / M_PI << " -> " << w.sigma_after_rad * 180.0 / M_PI
            << " deg, " << w.passes << " passes), not re-weighted " << followed_deg
            << " deg; the wrong magnetometer itself " << mag_deg << " deg\n";
  EXPECT_EQ(gps_gyro.joint.mag_factors, 0u);
  EXPECT_GT(w.passes, 0);
  EXPECT_GT(w.whitened_rms_before, settings.mag_reweight_threshold);
  EXPECT_GT(w.sigma_after_rad, 10.0 * w.sigma_before_rad);
  EXPECT_LT(w.whitened_rms_after, 1.2);
  ASSERT_EQ(reweighted.warnings.size(), 1u);
  EXPECT_EQ(reweighted.warnings[0].code, "mag-heading-reweighted");
  EXPECT_EQ(followed.mag_reweight.passes, 0);
  EXPECT_TRUE(followed.warnings.empty());
  // The re-weighted smoother stays near what GPS and the gyro give without a magnetometer;
  // without the re-weighting it follows the wrong one.
  EXPECT_LT(reweighted_deg, gps_gyro_deg + 1.0);
  EXPECT_GT(followed_deg, 2.0 * reweighted_deg);
}

TEST(LowRateHeading, MatchedCalibrationAt40HzIsNotReweighted) {
  // The same car at 40 Hz: the magnetometer fits its sigma, so the default stays.
  sim::SimulationConfig config;
  config.seed = 6;
  const sim::SimulatedDrive drive = testing::SimulateCity(config, 1);
  const pipeline::OptimiseResult r = pipeline::RunOptimisePipeline(
      OneHertzDrive().calibration, drive.drive, pipeline::OptimiseSettings{});
  std::cout << "[ metric ] 40 Hz matched calibration: magnetic heading whitened RMS "
            << r.mag_reweight.whitened_rms_before << "\n";
  EXPECT_EQ(r.mag_reweight.passes, 0);
  EXPECT_LT(r.mag_reweight.whitened_rms_before, 2.0);
  EXPECT_DOUBLE_EQ(r.mag_reweight.sigma_after_rad, r.mag_reweight.sigma_before_rad);
  EXPECT_FALSE(r.joint_options.mag_error.On());  // nor an error model: white within its sigma
  EXPECT_TRUE(r.warnings.empty());
}

TEST(LowRateHeading, InitialYawGuessFiltersABurst) {
  // The gyro says straight on; the magnetic yaw reads 10 deg but turns a full circle in a
  // disturbance burst (130, 250, 10 deg: three jumps of 120 deg, none of them beyond 180 deg).
  const double d = M_PI / 180.0;
  const std::vector<double> mag = {10 * d, 10 * d, 130 * d, 250 * d, 10 * d, kNaN, 10 * d};
  const std::vector<double> zero(6, 0.0), one_second(6, 1.0);
  const std::vector<double> yaw = InitialYawGuess(mag, zero, one_second, 0.0, 2.0);
  ASSERT_EQ(yaw.size(), mag.size());
  // Gain T / (tau + T) = 1/3: y2 = 10 + 120 / 3 = 50 deg; y3 = 50 + wrap(200) / 3 = 50 - 160 / 3.
  EXPECT_NEAR(yaw[1], 10 * d, 1e-12);
  EXPECT_NEAR(yaw[2], 50 * d, 1e-12);
  EXPECT_NEAR(yaw[3], (50.0 - 160.0 / 3.0) * d, 1e-12);
  EXPECT_NEAR(yaw[5], yaw[4], 1e-12);  // no magnetometer: the gyro increment (0)
  // The guess winds no turn: the wrapped steps sum to the net change.
  double wound = 0.0;
  for (std::size_t i = 0; i + 1 < yaw.size(); ++i) {
    const double step = WrapAngle(yaw[i + 1] - yaw[i]);
    EXPECT_LE(std::fabs(step), M_PI / 2.0 + 1e-12);
    wound += step;
  }
  EXPECT_NEAR(wound, WrapAngle(yaw.back() - yaw.front()), 1e-12);
  // With a longer interval the gain stops at 1/2.
  EXPECT_NEAR(InitialYawGuess({0.0, 100 * d}, {0.0}, {8.0}, 0.0, 2.0)[1], 50 * d, 1e-12);
  EXPECT_THROW(InitialYawGuess({0.0, 0.0, 0.0}, {0.0}, {1.0}, 0.0), Error);
}

// The 1 Hz drive with magnetic disturbance bursts that turn the measured field through a full
// circle in three samples (120 deg steps about the hard-iron centre), as ramirez-adr's magnetometer
// does at 445-449 s.
Drive WithWindingBursts(const LowRateDrive& d) {
  Drive drive = d.drive.drive;
  auto& imu = drive.imu.samples;
  const Eigen::Vector2d centre = d.calibration.hard_iron_tesla;
  for (const double fraction : {0.3, 0.5, 0.7}) {
    const auto begin = static_cast<std::size_t>(fraction * static_cast<double>(imu.size()));
    for (std::size_t j = 0; j < 2; ++j) {
      const Eigen::Rotation2Dd turn(2.0 * M_PI / 3.0 * static_cast<double>(j + 1));
      Eigen::Vector3d& m = imu[begin + j].mag_tesla;
      m.head<2>() = centre + turn * (m.head<2>() - centre);
    }
  }
  return drive;
}

TEST(LowRateHeading, StrideOneAtOneHertz) {
  const LowRateDrive& d = OneHertzDrive();
  const Drive bursts = WithWindingBursts(d);
  pipeline::OptimiseSettings settings;
  settings.mag_reweight = false;  // the stride alone
  settings.mag_error_model = "white";
  const pipeline::OptimiseResult two =
      pipeline::RunOptimisePipeline(d.calibration, bursts, settings);
  settings.max_keyframe_interval_s = 1.0;
  const pipeline::OptimiseResult one =
      pipeline::RunOptimisePipeline(d.calibration, bursts, settings);
  ASSERT_EQ(two.keyframe_stride, 2);
  ASSERT_EQ(one.keyframe_stride, 1);
  const double two_deg = JointHeadingRmsDeg(d.drive, two);
  const double one_deg = JointHeadingRmsDeg(d.drive, one);
  const double yaw_two =
      testing::HeadingRmsDeg(d.drive, [&](std::size_t k) { return two.yaw.YawAt(two.t_s[k]); });
  const double yaw_one =
      testing::HeadingRmsDeg(d.drive, [&](std::size_t k) { return one.yaw.YawAt(one.t_s[k]); });
  std::cout << "[ metric ] 1 Hz drive with winding bursts, heading RMSE vs truth: joint stride 2 "
            << two_deg << " deg, stride 1 " << one_deg << " deg; yaw smoother stride 2 " << yaw_two
            << " deg, stride 1 " << yaw_one << " deg\n";
  EXPECT_LT(one_deg, two_deg + 1.0);
  EXPECT_LT(one_deg, 5.0);
  EXPECT_LT(yaw_one, yaw_two + 2.0);
}

}  // namespace
}  // namespace nav::solvers
