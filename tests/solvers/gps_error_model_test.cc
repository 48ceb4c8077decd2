// The automatic GPS error model (gps_error_model.h): on a simulated drive with the simulator's
// Gauss-Markov GPS error it is detected and its sigma and correlation time found; on a white GPS
// the white model is kept without further solves; bad option values throw.
#include <chrono>
#include <iostream>
#include <string>

#include <gtest/gtest.h>

#include "nav/core/error.h"
#include "nav/sim/route.h"
#include "nav/sim/simulator.h"
#include "nav/solvers/gps_error_model.h"
#include "nav/solvers/optimise_pipeline.h"
#include "solvers/test_helpers.h"

namespace nav::solvers {
namespace {

// Donuts and a `laps`-lap city drive (testing::SimulateCity) with the GPS model of `gps`.
OptimiseResult SolveAuto(std::uint64_t seed, const sim::GpsConfig& gps, int laps) {
  sim::SimulationConfig config;
  config.seed = seed;
  config.gps = gps;
  const sim::SimulatedDrive donuts = sim::Simulate(config, sim::DonutsRoute(5, 12.0, 4.0));
  config.seed = seed + 1;
  const sim::SimulatedDrive drive = testing::SimulateCity(config, laps);
  OptimiseSettings settings;
  settings.gps_error_model = "auto";
  const auto start = std::chrono::steady_clock::now();
  OptimiseResult r = RunOptimisePipeline(donuts.drive, drive.drive, settings);
  std::cout << "[ metric ] " << r.gps_error_model.Describe() << " ("
            << std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count()
            << " s)\n";
  return r;
}

TEST(GpsErrorModel, FindsTheSimulatorsGaussMarkovError) {
  // GIVEN the simulator's default GPS: white 0.4 m at HDOP 1, Gauss-Markov 2 m per axis over
  // 120 s, 1 % outliers
  const sim::GpsConfig gps;
  // WHEN the model is found from the data
  const OptimiseResult r = SolveAuto(61, gps, 4);
  // THEN the error is found correlated, sigma_b within 1.5x and tau within 2x of the truth, and
  // the solve has the error states with those values
  const GpsErrorModelEstimate& e = r.gps_error_model;
  EXPECT_TRUE(e.residuals.Correlated());
  EXPECT_EQ(e.chosen, "gauss-markov");
  EXPECT_GT(e.bias_sigma_m, gps.bias_sigma_m / 1.5);
  EXPECT_LT(e.bias_sigma_m, gps.bias_sigma_m * 1.5);
  EXPECT_GT(e.bias_tau_s, gps.bias_time_s / 2.0);
  EXPECT_LT(e.bias_tau_s, gps.bias_time_s * 2.0);
  EXPECT_GT(e.white_sigma_m, gps.white_sigma_m / 1.5);
  EXPECT_LT(e.white_sigma_m, gps.white_sigma_m * 1.5);
  EXPECT_EQ(r.joint_options.gps_bias_sigma_m, e.bias_sigma_m);
  EXPECT_FALSE(r.joint.gps_bias_enu_m.empty());
}

TEST(GpsErrorModel, FindsTheErrorAtHalfAHertz) {
  // GIVEN the simulator's default error from a receiver giving a fix every 2 s
  sim::GpsConfig gps;
  gps.rate_hz = 0.5;
  // WHEN the model is found (the lags and the lag-one pairs in fix intervals)
  const OptimiseResult r = SolveAuto(61, gps, 4);
  // THEN the error is found correlated, its diffusion q = sigma_b^2 / tau within 1.5x of the
  // truth (at 1 s lags and pairs of at most 1.5 s there were none: it stayed white)
  const GpsErrorModelEstimate& e = r.gps_error_model;
  EXPECT_TRUE(e.residuals.Correlated());
  EXPECT_EQ(e.chosen, "gauss-markov");
  const double q_true = gps.bias_sigma_m * gps.bias_sigma_m / gps.bias_time_s;
  EXPECT_GT(e.residuals.diffusion_m2_per_s, q_true / 1.5);
  EXPECT_LT(e.residuals.diffusion_m2_per_s, q_true * 1.5);
}

TEST(GpsErrorModel, KeepsWhiteOnAWhiteGps) {
  sim::GpsConfig gps;
  gps.bias_sigma_m = 0.0;
  gps.outlier_probability = 0.0;
  const OptimiseResult r = SolveAuto(71, gps, 2);
  const GpsErrorModelEstimate& e = r.gps_error_model;
  EXPECT_FALSE(e.residuals.Correlated());
  EXPECT_EQ(e.chosen, "white");
  EXPECT_EQ(e.passes, 0);
  EXPECT_TRUE(r.joint.gps_bias_enu_m.empty());
  EXPECT_GT(e.white_sigma_m, gps.white_sigma_m / 1.5);
  EXPECT_LT(e.white_sigma_m, gps.white_sigma_m * 1.5);
}

TEST(GpsErrorModel, ExplicitErrorStatesAreGaussMarkov) {
  OptimiseSettings settings;
  EXPECT_EQ(GpsErrorSettings(settings).model, GpsErrorModel::kAuto);  // the default
  settings.gps_error_model = "white";
  EXPECT_EQ(GpsErrorSettings(settings).model, GpsErrorModel::kWhite);
  settings.gps_error_model = "auto";
  settings.gps_bias_sigma_m = 2.0;  // given: the model, whatever the name
  EXPECT_EQ(GpsErrorSettings(settings).model, GpsErrorModel::kGaussMarkov);
}

TEST(GpsErrorModel, BadValuesThrow) {
  EXPECT_THROW(ParseGpsErrorModel("markov"), Error);
  OptimiseSettings settings;
  settings.gps_error_model = "gaussian";
  EXPECT_THROW(CheckOptimiseSettings(settings), Error);
  settings.gps_error_model = "gauss-markov";  // needs a positive bias sigma
  EXPECT_THROW(CheckOptimiseSettings(settings), Error);
  settings.gps_bias_sigma_m = 2.0;
  EXPECT_NO_THROW(CheckOptimiseSettings(settings));
  GpsErrorModelSettings model;
  model.model = GpsErrorModel::kAuto;
  model.structure_lags_s = {1.0};
  EXPECT_THROW(CheckGpsErrorModelSettings(model), Error);
  model.structure_lags_s = {1.0, 2.0};
  model.start_tau_s = 0.0;
  EXPECT_THROW(CheckGpsErrorModelSettings(model), Error);
  model.start_tau_s = 300.0;
  model.min_correlation = 1.5;
  EXPECT_THROW(CheckGpsErrorModelSettings(model), Error);
}

}  // namespace
}  // namespace nav::solvers
