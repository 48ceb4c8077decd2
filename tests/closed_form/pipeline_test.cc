// The whole closed-form pipeline on synthetic recordings with known truth, and its warnings.
#include "nav/closed_form/pipeline.h"

#include <cmath>
#include <iostream>

#include <gtest/gtest.h>

#include "common/synthetic_drive.h"
#include "nav/core/units.h"
#include "nav/metrics/closed_form_metrics.h"

namespace nav::closed_form {
namespace {

using testing::SyntheticOptions;

SyntheticOptions Realistic() {
  SyntheticOptions o;
  const double phi = 0.5;
  Eigen::Matrix2d r;
  r << std::cos(phi), -std::sin(phi), std::sin(phi), std::cos(phi);
  o.soft_iron = r * Eigen::Vector2d(1.2, 0.9).asDiagonal() * r.transpose();
  o.hard_iron = Eigen::Vector2d(15e-6, -8e-6);
  o.mag_noise_tesla = 0.1e-6;
  o.accel_noise_mps2 = 0.03;
  o.gyro_noise_radps = 0.002;
  o.gyro_z_bias_radps = 0.0005;
  o.accel_x_bias_mps2 = 0.1;
  o.gps_noise_m = 0.3;
  o.initial_yaw_rad = 0.7;
  o.x_c_m = 0.3;
  return o;
}

struct PipelineRun {
  testing::SyntheticDrive circles, drive;
  ClosedFormResult result;
  metrics::MetricsTable table;
};

void RunPipeline(const SyntheticOptions& o, double minutes, const ClosedFormOptions& options,
                 PipelineRun* run, bool with_circles = true) {
  SyntheticOptions circles_options = o;
  circles_options.seed = o.seed + 100;
  run->circles = testing::MakeCircles(circles_options);
  run->drive = testing::MakeSyntheticDrive(testing::CityDrive(minutes), o);
  ClosedFormPipeline(options).Run(with_circles ? &run->circles.drive : nullptr, run->drive.drive,
                                  &run->result);
  run->table = metrics::EvaluateClosedForm(run->result, metrics::ClosedFormMetricsOptions{});
}

TEST(PipelineTest, SyntheticDriveEndToEnd) {
  // GIVEN circles and a 10-minute city drive with hard/soft iron, biases and noise
  PipelineRun run;
  RunPipeline(Realistic(), 10.0, ClosedFormOptions{}, &run);
  const ClosedFormResult& r = run.result;
  std::cout << run.table.ToText();
  // THEN no warning, every step produced its series on the IMU times
  EXPECT_TRUE(r.warnings.empty()) << r.warnings.front().code;
  EXPECT_TRUE(r.calibrated);
  EXPECT_NEAR(r.imu_rate_hz, 40.0, 1e-6);
  const std::size_t n = r.imu.size();
  EXPECT_EQ(r.complementary.yaw_enu_rad.size(), n);
  EXPECT_EQ(r.forward_velocity.speed_mps.size(), n);
  EXPECT_EQ(r.dead_reckoning.east_aligned_m.size(), n);
  // The hard iron is found (circles: C = (max + min)/2 of the distorted circle is its centre).
  EXPECT_NEAR(r.calibration.calibration.center_x_tesla, 15e-6, 0.3e-6);
  EXPECT_NEAR(r.calibration.calibration.center_y_tesla, -8e-6, 0.3e-6);
  // Calibration makes the circles rounder: the coefficient of variation drops (the report's asin
  // rule only partly here: FirstOrderFilterAndAtan2RuleAreSelectable shows the full drop).
  EXPECT_LT(run.table.Get("magnetometer", "circles_cv", "calibrated"),
            0.5 * run.table.Get("magnetometer", "circles_cv", "raw"));
  EXPECT_LT(run.table.Get("magnetometer", "circles_heading_rms_vs_gyro", "calibrated"),
            0.5 * run.table.Get("magnetometer", "circles_heading_rms_vs_gyro", "raw"));
  // Heading: calibrated magnetometer better than raw; complementary filter and onboard good.
  const double raw = run.table.Get("heading", "rms", "mag_raw");
  const double cal = run.table.Get("heading", "rms", "mag_calibrated");
  EXPECT_LT(cal, 0.5 * raw);
  // The onboard yaw is the truth here: what remains is the GPS course's own noise.
  EXPECT_LT(run.table.Get("heading", "rms", "onboard"), 3.5);
  EXPECT_LT(run.table.Get("heading", "rms", "complementary"), 8.0);
  // Speed and stops: 10 stop windows plus the initial rest are found.
  EXPECT_LT(run.table.Get("speed", "rmse", "accelerometer"), 1.0);
  EXPECT_GE(r.stationary.windows.size(), 8u);
  // Dead reckoning is aligned and its drift grows with time.
  ASSERT_TRUE(r.dead_reckoning.aligned);
  EXPECT_LT(run.table.Get("dead_reckoning", "error_at_10s", "dr"), 10.0);
  EXPECT_TRUE(std::isfinite(run.table.Get("dead_reckoning", "final_error_percent", "dr")));
  EXPECT_GT(run.table.Get("gps_outage", "outage_30s_count", "dr"), 5.0);
  EXPECT_LT(run.table.Get("gps_outage", "outage_30s_mean", "dr"),
            run.table.Get("gps_outage", "outage_120s_mean", "dr"));
  // Against the truth.
  metrics::Truth truth;
  truth.t_s = run.drive.truth.t_s;
  truth.yaw_enu_rad = run.drive.truth.yaw_rad;
  truth.speed_mps = run.drive.truth.speed_mps;
  const metrics::TruthMetrics tm = metrics::AgainstTruth(
      truth, r.imu.t_s, r.complementary.yaw_enu_rad, r.forward_velocity.speed_mps, {}, {});
  EXPECT_LT(tm.heading_rms_deg, 5.0);
  EXPECT_LT(tm.speed_rmse_mps, 1.0);
}

TEST(PipelineTest, FirstOrderFilterAndAtan2RuleAreSelectable) {
  ClosedFormOptions options;
  options.complementary.mode = ComplementaryMode::kFirstOrder;
  options.soft_iron.angle_rule = SoftIronAngleRule::kAtan2;
  options.soft_iron.rotate_back = true;
  PipelineRun run;
  RunPipeline(Realistic(), 6.0, options, &run);
  EXPECT_TRUE(run.result.warnings.empty());
  // atan2 finds the major axis whichever end is farthest: the circles become round ...
  EXPECT_LT(run.table.Get("magnetometer", "circles_cv", "calibrated"),
            0.05 * run.table.Get("magnetometer", "circles_cv", "raw"));
  EXPECT_LT(run.table.Get("magnetometer", "circles_heading_rms_vs_gyro", "calibrated"), 2.0);
  EXPECT_LT(run.table.Get("magnetometer", "drive_cv", "calibrated"), 0.05);
  // ... and with rotate-back the calibrated yaw keeps magnetic north (no theta offset).
  EXPECT_NEAR(run.table.Get("heading", "offset", "mag_calibrated"), 0.0, 2.0);
  // The first-order filter bounds the gyro drift: close to the GPS-noise floor of the onboard yaw.
  EXPECT_LT(run.table.Get("heading", "rms", "complementary"),
            run.table.Get("heading", "rms", "onboard") + 1.0);
  EXPECT_LT(run.table.Get("dead_reckoning", "final_error_percent", "dr"), 2.0);
}

TEST(PipelineTest, OneHertzImuCompletesAndWarns) {
  // GIVEN a 1 Hz IMU (as ramirez-adr's)
  SyntheticOptions o = Realistic();
  o.imu_rate_hz = 1.0;
  PipelineRun run;
  RunPipeline(o, 6.0, ClosedFormOptions{}, &run);
  // THEN the pipeline completes and says the rate is too low for gyro integration
  EXPECT_TRUE(run.result.HasWarning("imu-low-rate"));
  EXPECT_NEAR(run.result.imu_rate_hz, 1.0, 1e-6);
  EXPECT_EQ(run.result.dead_reckoning.east_aligned_m.size(), run.result.imu.size());
}

TEST(PipelineTest, MissingSensorsAreWarnedNotFatal) {
  SyntheticOptions o = Realistic();
  o.with_mag = false;
  o.with_gps = false;
  o.with_onboard = false;
  PipelineRun run;
  RunPipeline(o, 4.0, ClosedFormOptions{}, &run, /*with_circles=*/false);
  const ClosedFormResult& r = run.result;
  EXPECT_TRUE(r.HasWarning("no-calibration"));
  EXPECT_TRUE(r.HasWarning("no-magnetometer"));
  EXPECT_TRUE(r.HasWarning("no-gps"));
  EXPECT_FALSE(r.dead_reckoning.aligned);
  EXPECT_TRUE(std::isnan(run.table.Get("heading", "rms", "complementary")));
  // The complementary filter falls back on the gyro.
  EXPECT_NEAR(r.complementary.yaw_enu_rad.back(), r.gyro_yaw_rad.back(), 1e-9);
  const Drive empty;
  ClosedFormResult result;
  EXPECT_THROW(ClosedFormPipeline(ClosedFormOptions{}).Run(nullptr, empty, &result), Error);
}

}  // namespace
}  // namespace nav::closed_form
