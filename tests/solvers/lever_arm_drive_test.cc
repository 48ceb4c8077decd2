// Lever arm x_c on simulated drives with the TRUE forward speed (so that only the lateral model is
// tested, not the speed problem): the window-mean form of the lateral equation and the road-tilt
// regressors, against the simulator's x_c; and AddRoadTiltRegressors' high-pass. Last, the whole
// chain with the estimated speed on the simulated `track` drive (errors in variables).
#include <cmath>
#include <iostream>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "commands.h"
#include "common/test_support.h"
#include "nav/core/error.h"
#include "nav/io/assembly/load.h"
#include "nav/pipeline/optimise_pipeline.h"
#include "nav/sim/route.h"
#include "nav/sim/simulator.h"
#include "nav/sim/truth_io.h"
#include "nav/solvers/lever_arm.h"

namespace nav::solvers {
namespace {

// The lever-arm fit of a simulated drive with the true speed, omegadot over +-half_window
// samples, road-tilt regressors when `tilt` (high-pass +-30 s).
LeverArmResult FitWithTrueSpeed(const sim::SimulatedDrive& sim, int half_window, bool tilt) {
  std::vector<double> t, gx, gz, v, ax, ay, p;
  for (std::size_t k = 0; k < sim.drive.imu.samples.size(); ++k) {
    const ImuSample& s = sim.drive.imu.samples[k];
    t.push_back(NanosToSeconds(s.time_ns - sim.drive.imu.samples.front().time_ns));
    gx.push_back(s.gyro_radps.x());
    gz.push_back(s.gyro_radps.z());
    ax.push_back(s.accel_mps2.x());
    ay.push_back(s.accel_mps2.y());
    v.push_back(sim.truth.samples[k].speed_mps);
    p.push_back(9.80665 * std::sin(sim.truth.samples[k].pitch_rad));
  }
  auto samples = LeverArmSamplesFromSeries(t, gz, v, ay, ax, half_window);
  if (tilt) AddRoadTiltRegressors(t, gx, gz, p, half_window, 30.0, 9.80665, &samples);
  LeverArmOptions options;
  options.sample_interval_s = t[1] - t[0];
  return EstimateLeverArm(samples, options);
}

sim::SimulatedDrive SimulateDefaultRoute(std::uint64_t seed, double bank_deg, double pitch_deg) {
  sim::SimulationConfig config;
  config.seed = seed;
  config.motion.road_bank_amplitude_rad = bank_deg * M_PI / 180.0;
  config.motion.road_pitch_amplitude_rad = pitch_deg * M_PI / 180.0;
  const auto route = sim::ReadRouteFile(testing::SourcePath("datasets/default/drive_route.txt"),
                                        config.motion.max_speed_mps);
  return sim::Simulate(config, route);
}

void Print(const std::string& label, const LeverArmResult& r, double truth) {
  std::cout << "[ metric ] " << label << ": x_c error " << (r.x_c_m - truth) * 100 << " cm, 95 % ["
            << (r.x_c_ci95_low_m - truth) * 100 << ", " << (r.x_c_ci95_high_m - truth) * 100
            << "] cm, road tilt gains " << r.road_tilt.transpose() << "\n";
}

// The central difference is omegadot's mean over its window; the point values of y_obs and
// omega Xdot against it overestimated x_c by the filter's loss (+2.4 cm with a +-0.4 s window on
// this drive before the window means).
TEST(LeverArmOnSimulatedDrive, WindowMeansRemoveTheFilterBias) {
  // GIVEN the default route on a flat road (simulator defaults: noise, vibration, biases)
  const sim::SimulatedDrive sim = SimulateDefaultRoute(12, 0.0, 0.0);
  const double truth = sim.truth.constants.lever_arm_m.x();
  for (int half_window : {8, 16}) {
    // WHEN fitting with the true speed and omegadot over +-0.2 s and +-0.4 s
    const LeverArmResult r = FitWithTrueSpeed(sim, half_window, true);
    Print("flat, h = " + std::to_string(half_window), r, truth);
    // THEN x_c is within 5 mm with an interval containing the truth
    EXPECT_NEAR(r.x_c_m, truth, 0.005);
    EXPECT_LE(r.x_c_ci95_low_m, truth);
    EXPECT_GE(r.x_c_ci95_high_m, truth);
  }
}

// A banked road (1 deg, wavelengths 150 m and 62 m) puts g sin(bank) into y_obs; the roll gyro's
// high-passed integral carries it. Without the road-tilt terms x_c is off by more than 2 cm.
TEST(LeverArmOnSimulatedDrive, RoadTiltTermsRemoveTheBankBias) {
  // GIVEN the default route on a banked, hilly road
  const sim::SimulatedDrive sim = SimulateDefaultRoute(5, 1.0, 0.8);
  const double truth = sim.truth.constants.lever_arm_m.x();
  // WHEN fitting with the true speed with and without the road-tilt regressors
  const LeverArmResult with = FitWithTrueSpeed(sim, 8, true);
  const LeverArmResult without = FitWithTrueSpeed(sim, 8, false);
  Print("banked, road tilt", with, truth);
  Print("banked, without road tilt", without, truth);
  // THEN x_c is within 1 cm with an interval containing the truth; without, beyond 2 cm
  EXPECT_NEAR(with.x_c_m, truth, 0.01);
  EXPECT_LE(with.x_c_ci95_low_m, truth);
  EXPECT_GE(with.x_c_ci95_high_m, truth);
  EXPECT_GT(std::abs(without.x_c_m - truth), 0.02);
  // The roll gain is that of the roll angle's gravity; the heading gain sin(-case pitch).
  EXPECT_NEAR(with.road_tilt[0], 1.0, 0.3);
  EXPECT_NEAR(with.road_tilt[1], std::sin(-sim.truth.constants.mount_pitch_rad), 0.01);
  EXPECT_LT(with.x_c_ci95_high_m - with.x_c_ci95_low_m,
            0.5 * (without.x_c_ci95_high_m - without.x_c_ci95_low_m));
}

TEST(AddRoadTiltRegressors, HighPassRemovesAConstantGyroBiasAndChecksSizes) {
  // GIVEN 200 s at 10 Hz of a constant roll-gyro bias and a 0.01 rad step of roll at 100 s
  std::vector<double> t, gx, gz, zero;
  for (int k = 0; k <= 2000; ++k) {
    t.push_back(0.1 * k);
    gx.push_back(1e-3 + (k == 1000 ? 0.1 : 0.0));  // 0.1 rad/s over 0.1 s (trapezoid: 0.01 rad)
    gz.push_back(0.0);
    zero.push_back(0.0);
  }
  auto samples = LeverArmSamplesFromSeries(t, zero, zero, zero, 1);
  AddRoadTiltRegressors(t, gx, gz, 1, 10.0, 10.0, &samples);
  // THEN far from the step and the ends the ramp of the bias is gone; 5 s after the step the roll
  // is 0.01 rad and its +-10 s mean 0.0075 (5 s before: 0 and 0.0025), so g (Phi - mean) is
  // +-10 x 0.0025 (sample j is IMU sample j + 1)
  EXPECT_NEAR(samples[499].roll_gravity_mps2, 0.0, 1e-9);
  EXPECT_NEAR(samples[1049].roll_gravity_mps2, 0.025, 1e-3);
  EXPECT_NEAR(samples[949].roll_gravity_mps2, -0.025, 1e-3);
  EXPECT_NEAR(samples[1049].heading_gravity_mps2, 0.0, 1e-12);
  samples.pop_back();
  EXPECT_THROW(AddRoadTiltRegressors(t, gx, gz, 1, 10.0, 10.0, &samples), Error);
}

// The whole chain (pipeline::RunOptimisePipeline) on the drive make_results.sh calls `track`,
// simulated by `nav simulate` as that script does: the car driven along the real ampomah-i GPS
// track (seed 32; circles seed 31). Before the speed problem's x_c and m took the lateral fit's
// values and the speed's posterior was propagated, x_c was -1.5 cm off with a sandwich interval
// [-2.9, -0.1] cm that missed the truth.
TEST(LeverArmOnSimulatedDrive, TrackDriveIntervalCarriesTheSpeedsUncertainty) {
  NAV_REQUIRE_SHARED(gnss, "ampomah-i/LAB4/Analysis/data_driving/gnss.csv");
  const std::string dir = testing::ScratchDir("TrackDriveLeverArm");
  ::testing::internal::CaptureStdout();
  cli::RunSimulate({"--donuts", "--seed", "31", "--out", dir, "--name", "circles"});
  cli::RunSimulate({"--route-from-gps", gnss, "--seed", "32", "--truth-every", "4", "--out", dir,
                    "--name", "drive"});
  ::testing::internal::GetCapturedStdout();
  const Drive circles = LoadDrive({dir + "/circles.bag"}, LoadOptions());
  const Drive drive = LoadDrive({dir + "/drive.bag"}, LoadOptions());
  const pipeline::OptimiseResult r =
      pipeline::RunOptimisePipeline(circles, drive, pipeline::OptimiseSettings());
  ASSERT_TRUE(r.lever.has_value()) << r.lever_message;
  const double truth = sim::ReadTruthCsv(dir + "/drive.truth.csv").constants.lever_arm_m.x();
  const LeverArmResult& fit = *r.lever;
  Print("track drive, whole chain", fit, truth);
  std::cout << "[ metric ] sigma(x_c): sandwich " << fit.x_c_sandwich_sigma_m * 100
            << " cm, speed's propagated " << std::sqrt(fit.speed_covariance(0, 0)) * 100 << " cm\n";
  EXPECT_NEAR(fit.x_c_m, truth, 0.01);
  EXPECT_LE(fit.x_c_ci95_low_m, truth);
  EXPECT_GE(fit.x_c_ci95_high_m, truth);
  EXPECT_GT(fit.speed_covariance(0, 0), 0.0);
  EXPECT_LT(fit.x_c_ci95_high_m - fit.x_c_ci95_low_m, 0.06);  // not uselessly wide
}

}  // namespace
}  // namespace nav::solvers
