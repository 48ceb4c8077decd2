// The chain of `nav optimise` (optimise_pipeline.h) on a simulated hilly drive, against the
// simulator's truth: the speed problem's road-pitch state, the lever arm with its mounting-yaw term
// and sandwich interval, and the tilt-compensated magnetometer heading.
#include <algorithm>
#include <cmath>
#include <iostream>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "nav/core/frames.h"
#include "nav/pipeline/optimise_pipeline.h"
#include "nav/sim/route.h"
#include "nav/sim/simulator.h"
#include "solvers/test_helpers.h"

namespace nav::pipeline {
namespace {

TEST(OptimisePipeline, HillyDriveAgainstTruth) {
  // GIVEN donuts and a two-lap hilly drive (1 deg grades) of the same car, other seeds
  sim::SimulationConfig config;
  config.seed = 41;
  const sim::SimulatedDrive donuts = sim::Simulate(config, sim::DonutsRoute(5, 8.0, 2.5));
  config.seed = 42;
  config.motion.road_pitch_amplitude_rad = 1.0 * M_PI / 180.0;
  const std::string route =
      "yaw_deg 0\nspeed 14\nstraight 400\nturn left 20 90\nstraight 600\nstop 10\n"
      "roundabout 15 270\nstraight 300\nuturn right 12\nstraight 500\nturn right 25 90\n"
      "straight 400\nstop 8\nlaps 2\n";
  const sim::SimulatedDrive drive = sim::Simulate(config, sim::ParseRouteText(route, "ring", 14));
  // WHEN running the chain with and without the magnetometer's tilt compensation
  OptimiseSettings settings;
  const OptimiseResult r = RunOptimisePipeline(donuts.drive, drive.drive, settings);
  settings.mag_tilt_compensation = false;
  const OptimiseResult flat = RunOptimisePipeline(donuts.drive, drive.drive, settings);
  // THEN speed, x_c and the magnetometer heading match the truth
  double sum = 0.0;
  const std::size_t n = std::min(drive.truth.samples.size(), r.speed_series_mps.size());
  for (std::size_t k = 0; k < n; ++k) {
    const double e = r.speed_series_mps[k] - drive.truth.samples[k].speed_mps;
    sum += e * e;
  }
  const double speed_rmse = std::sqrt(sum / n);
  const double x_c = drive.truth.constants.lever_arm_m.x();
  ASSERT_TRUE(r.lever.has_value()) << r.lever_message;
  const double heading = solvers::testing::HeadingRmsDeg(drive, r.mag_yaw_enu_rad);
  const double heading_flat = solvers::testing::HeadingRmsDeg(drive, flat.mag_yaw_enu_rad);
  std::cout << "[ metric ] hilly drive: speed RMSE " << speed_rmse << " m/s, x_c " << r.lever->x_c_m
            << " m [" << r.lever->x_c_ci95_low_m << ", " << r.lever->x_c_ci95_high_m << "] (truth "
            << x_c << "), kappa " << r.lever->kappa << ", GPS latency " << r.speed.gps_latency_s
            << " s, magnetometer heading " << heading << " deg (without tilt compensation "
            << heading_flat << ")\n";
  EXPECT_LT(speed_rmse, 0.1);
  EXPECT_NEAR(r.lever->x_c_m, x_c, 0.03);
  EXPECT_LE(r.lever->x_c_ci95_low_m, x_c);
  EXPECT_GE(r.lever->x_c_ci95_high_m, x_c);
  EXPECT_NEAR(r.lever->kappa, -std::sin(drive.truth.constants.mount_yaw_rad), 0.01);
  EXPECT_LT(heading, 0.7 * heading_flat);
}

}  // namespace
}  // namespace nav::pipeline
