// The joint smoother's heading on a simulated 1 Hz drive (ramirez-adr's IMU rate) against the
// truth: with a magnetometer calibration that does not belong to the drive (the magnetic heading
// re-weighting, OptimiseSettings::mag_reweight) and with keyframe stride 1 (one IMU sample per
// keyframe interval). docs/solvers.md, "Magnetometer re-weighting" and "Low-rate IMU logs".
#include <cmath>
#include <iostream>
#include <vector>

#include <gtest/gtest.h>

#include "nav/sim/route.h"
#include "nav/sim/simulator.h"
#include "nav/solvers/mag_calibration.h"
#include "nav/solvers/optimise_pipeline.h"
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
double JointHeadingRmsDeg(const sim::SimulatedDrive& drive, const OptimiseResult& r) {
  return testing::HeadingRmsDeg(drive, [&](std::size_t k) { return r.joint.YawAt(r.t_s[k]); });
}

OptimiseResult RunOneHertz(const MagCalibration2d& calibration, const OptimiseSettings& settings) {
  return RunOptimisePipeline(calibration, OneHertzDrive().drive.drive, settings);
}

TEST(LowRateHeading, WrongCalibrationIsDownWeighted) {
  const LowRateDrive& d = OneHertzDrive();
  // Another car's calibration: the hard iron 40 % of the field off (a heading error of up to
  // 24 deg that turns with the heading).
  MagCalibration2d wrong = d.calibration;
  wrong.hard_iron_tesla += 0.4 * d.calibration.field_tesla * Eigen::Vector2d(0.6, -0.8);
  OptimiseSettings settings;
  const OptimiseResult matched = RunOneHertz(d.calibration, settings);
  const OptimiseResult reweighted = RunOneHertz(wrong, settings);
  settings.mag_reweight = false;
  const OptimiseResult followed = RunOneHertz(wrong, settings);
  const double matched_deg = JointHeadingRmsDeg(d.drive, matched);
  const double reweighted_deg = JointHeadingRmsDeg(d.drive, reweighted);
  const double followed_deg = JointHeadingRmsDeg(d.drive, followed);
  const double mag_deg = testing::HeadingRmsDeg(d.drive, reweighted.mag_yaw_enu_rad);
  std::cout << "[ metric ] joint heading RMSE vs truth: matched calibration " << matched_deg
            << " deg, wrong calibration re-weighted " << reweighted_deg << " deg (whitened RMS "
            << reweighted.mag_reweight.whitened_rms_before << " -> "
            << reweighted.mag_reweight.whitened_rms_after << ", sigma "
            << reweighted.mag_reweight.sigma_before_rad * 180.0 / M_PI << " -> "
            << reweighted.mag_reweight.sigma_after_rad * 180.0 / M_PI << " deg, "
            << reweighted.mag_reweight.passes << " passes), not re-weighted " << followed_deg
            << " deg; the wrong magnetometer itself " << mag_deg << " deg\n";
  EXPECT_GT(reweighted.mag_reweight.passes, 0);
  EXPECT_GT(reweighted.mag_reweight.whitened_rms_before, settings.mag_reweight_threshold);
  EXPECT_LT(std::fabs(reweighted.mag_reweight.whitened_rms_after - 1.0), 0.3);
  ASSERT_EQ(reweighted.warnings.size(), 1u);
  EXPECT_EQ(reweighted.warnings[0].code, "mag-heading-reweighted");
  EXPECT_EQ(followed.mag_reweight.passes, 0);
  EXPECT_TRUE(followed.warnings.empty());
  // The re-weighted smoother stays near what GPS and the gyro give with a good magnetometer;
  // without the re-weighting it follows the wrong one.
  EXPECT_LT(reweighted_deg, matched_deg + 2.0);
  EXPECT_GT(followed_deg, 2.0 * reweighted_deg);
}

}  // namespace
}  // namespace nav::solvers
