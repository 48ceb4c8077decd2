// The speed + accelerometer-bias problem of `nav optimise` (accel_bias.h, through the pipeline's
// GPS speeds and stationary windows) on a drive like the embedded default one (its route, 0.8 deg
// grades, 0.5 deg road bank, a 15 s GPS outage, simulator-default GPS with Gauss-Markov bias and
// outlier fixes), against the simulator's truth: the accuracy targets, speed RMSE <= 0.1 m/s and
// bias + road gravity RMS error <= 0.02 m/s^2.
#include <algorithm>
#include <cmath>
#include <iostream>
#include <vector>

#include <gtest/gtest.h>

#include "common/test_support.h"
#include "nav/metrics/sim_truth.h"
#include "nav/pipeline/optimise_pipeline.h"
#include "nav/sim/route.h"
#include "nav/sim/simulator.h"

namespace nav::solvers {
namespace {

struct SpeedFigures {
  double speed_rmse_mps = 0.0;
  double bias_gravity_rms_mps2 = 0.0;
};

// Speed RMSE against the truth at every IMU sample, and the RMS error of bias + road gravity
// against the chip's bias plus gravity along the case x axis (as `nav compare` measures it).
SpeedFigures Measure(const sim::SimulatedDrive& drive, const pipeline::OptimiseResult& r) {
  double sum = 0.0;
  const std::size_t n = std::min(drive.truth.samples.size(), r.speed_series_mps.size());
  for (std::size_t k = 0; k < n; ++k) {
    const double e = r.speed_series_mps[k] - drive.truth.samples[k].speed_mps;
    sum += e * e;
  }
  const metrics::AccelBiasTruth b = metrics::AccelBiasTruthSeries(drive.truth, r.t0_ns);
  std::vector<double> truth(b.t_s.size()), estimate;
  for (std::size_t i = 0; i < b.t_s.size(); ++i) truth[i] = b.bias_x_mps2[i] + b.gravity_x_mps2[i];
  for (std::size_t i = 0; i < r.speed.keyframe_time_s.size(); ++i) {
    estimate.push_back(r.speed.BiasAt(r.speed.keyframe_time_s[i]) + r.speed.road_gravity_mps2[i]);
  }
  return {std::sqrt(sum / n),
          metrics::RmsErrorAtTruthTimes(r.speed.keyframe_time_s, estimate, b.t_s, truth)};
}

TEST(SpeedAndBiasAgainstTruth, BankedHillyCityDriveMeetsTheTargets) {
  // GIVEN donuts and the default route on a banked, hilly road (datasets/default/drive.cfg's
  // settings, other seeds)
  sim::SimulationConfig config;
  config.seed = 4;
  const sim::SimulatedDrive donuts = sim::Simulate(config, sim::DonutsRoute(5, 8.0, 2.0));
  config.seed = 15;
  config.lead_in_s = 20.0;
  config.lead_out_s = 15.0;
  config.motion.road_pitch_amplitude_rad = 0.8 * M_PI / 180.0;
  config.motion.road_bank_amplitude_rad = 0.5 * M_PI / 180.0;
  config.gps.outages.push_back({430.0, 15.0});
  const sim::SimulatedDrive drive = sim::Simulate(
      config,
      sim::ReadRouteFile(nav::testing::SourcePath("datasets/default/drive_route.txt"), 13.0));
  // WHEN running the chain (defaults), then without the re-estimated GPS-speed sigma and
  // without the case roll from the lateral accelerometer
  pipeline::OptimiseSettings settings;
  const pipeline::OptimiseResult r =
      pipeline::RunOptimisePipeline(donuts.drive, drive.drive, settings);
  settings.speed_gps_sigma_estimate = false;
  settings.speed_roll_from_lateral_accel = false;
  const pipeline::OptimiseResult fixed =
      pipeline::RunOptimisePipeline(donuts.drive, drive.drive, settings);
  // THEN the targets hold with the defaults, and the GPS-speed sigma matches the scatter of
  // speeds from differenced fixes (sqrt(2) 0.4 m HDOP 1.2 over 1 s, plus the Gauss-Markov part)
  const SpeedFigures with = Measure(drive, r), without = Measure(drive, fixed);
  std::cout << "[ metric ] banked hilly city drive: speed RMSE " << with.speed_rmse_mps
            << " m/s, bias + gravity RMS " << with.bias_gravity_rms_mps2
            << " m/s^2, GPS speed sigma " << r.speed.gps_speed_sigma_mps
            << " m/s (fixed 0.2 m/s sigma, constant roll: " << without.speed_rmse_mps << " m/s, "
            << without.bias_gravity_rms_mps2 << " m/s^2)\n";
  EXPECT_LE(with.speed_rmse_mps, 0.1);
  EXPECT_LE(with.bias_gravity_rms_mps2, 0.02);
  EXPECT_LT(with.speed_rmse_mps, without.speed_rmse_mps);
  EXPECT_GT(r.speed.gps_speed_sigma_mps, 0.6);
  EXPECT_LT(r.speed.gps_speed_sigma_mps, 1.0);
  EXPECT_DOUBLE_EQ(fixed.speed.gps_speed_sigma_mps, 0.2);
}

}  // namespace
}  // namespace nav::solvers
