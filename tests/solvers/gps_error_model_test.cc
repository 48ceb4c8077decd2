// The automatic GPS error model (gps_error_model.h): on a simulated drive with the simulator's
// Gauss-Markov GPS error it is detected, its white sigma and diffusion found, its correlation time
// chosen by the evidence and the position about as good as with the true model; on a white GPS
// the white model is kept without further solves; bad option values throw.
#include <algorithm>
#include <chrono>
#include <iostream>
#include <string>

#include <gtest/gtest.h>

#include "nav/core/error.h"
#include "nav/pipeline/optimise_pipeline.h"
#include "nav/sim/route.h"
#include "nav/sim/simulator.h"
#include "nav/solvers/gps_error_model.h"
#include "solvers/test_helpers.h"

namespace nav::solvers {
namespace {

// Donuts and a `laps`-lap city drive (testing::SimulateCity) with the GPS model of `gps`, solved
// with the automatic GPS error model.
struct AutoSolve {
  sim::SimulatedDrive drive;
  pipeline::OptimiseResult result;
};
AutoSolve SolveAuto(std::uint64_t seed, const sim::GpsConfig& gps, int laps) {
  sim::SimulationConfig config;
  config.seed = seed;
  config.gps = gps;
  const sim::SimulatedDrive donuts = sim::Simulate(config, sim::DonutsRoute(5, 12.0, 4.0));
  config.seed = seed + 1;
  AutoSolve out{testing::SimulateCity(config, laps), {}};
  pipeline::OptimiseSettings settings;
  settings.gps_error_model = "auto";
  const auto start = std::chrono::steady_clock::now();
  out.result = pipeline::RunOptimisePipeline(donuts.drive, out.drive.drive, settings);
  std::cout << "[ metric ] " << out.result.gps_error_model.Describe() << " ("
            << std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count()
            << " s)\n";
  return out;
}

// The error found correlated, Gauss-Markov, with its diffusion q = sigma_b^2 / tau within 1.5x
// of the truth of `gps`.
void ExpectCorrelatedWithTheTrueDiffusion(const GpsErrorModelEstimate& e,
                                          const sim::GpsConfig& gps) {
  EXPECT_TRUE(e.residuals.Correlated());
  EXPECT_EQ(e.chosen, "gauss-markov");
  const double q_true = gps.bias_sigma_m * gps.bias_sigma_m / gps.bias_time_s;
  EXPECT_GT(e.residuals.diffusion_m2_per_s, q_true / 1.5);
  EXPECT_LT(e.residuals.diffusion_m2_per_s, q_true * 1.5);
}

// Per-axis position RMSE [m] of a solve of r's input against the truth.
double PositionRms(const sim::SimulatedDrive& drive, const pipeline::OptimiseResult& r,
                   const JointSmootherResult& joint) {
  const std::vector<Eigen::Vector2d> truth = testing::TruthAtKeyframes(drive, r);
  std::vector<Eigen::Vector2d> errors;
  for (std::size_t i = 0; i < truth.size(); ++i)
    errors.push_back(joint.position_enu_m[i] - truth[i]);
  return testing::AxisRms(errors);
}

TEST(GpsErrorModel, FindsTheSimulatorsGaussMarkovError) {
  // GIVEN the simulator's default GPS: white 0.4 m at HDOP 1, Gauss-Markov 2 m per axis over
  // 120 s, 1 % outliers
  const sim::GpsConfig gps;
  // WHEN the model is found from the data
  const AutoSolve solve = SolveAuto(61, gps, 4);
  const pipeline::OptimiseResult& r = solve.result;
  // THEN the error is found correlated, with the white sigma and the diffusion q = sigma_b^2 /
  // tau (what the data determine) within 1.5x of the truth, and the solve has the error states
  const GpsErrorModelEstimate& e = r.gps_error_model;
  ExpectCorrelatedWithTheTrueDiffusion(e, gps);
  EXPECT_NEAR(e.bias_sigma_m * e.bias_sigma_m / e.bias_tau_s, e.residuals.diffusion_m2_per_s, 1e-9);
  EXPECT_GT(e.white_sigma_m, gps.white_sigma_m / 1.5);
  EXPECT_LT(e.white_sigma_m, gps.white_sigma_m * 1.5);
  EXPECT_EQ(r.joint_options.gps_bias_sigma_m, e.bias_sigma_m);
  EXPECT_FALSE(r.joint.gps_bias_enu_m.empty());
  // ... tau from the evidence: the best correlation time tried lies between two worse ones, and
  // the chosen tau (the parabola's peak) within a factor 2 of it
  ASSERT_GE(e.evidence.size(), 3U);
  const auto best = std::max_element(
      e.evidence.begin(), e.evidence.end(),
      [](const TauEvidence& a, const TauEvidence& b) { return a.log_evidence < b.log_evidence; });
  const auto count = [&](bool shorter) {
    return std::count_if(e.evidence.begin(), e.evidence.end(), [&](const TauEvidence& t) {
      return shorter ? t.tau_s < best->tau_s : t.tau_s > best->tau_s;
    });
  };
  EXPECT_GT(count(true), 0);
  EXPECT_GT(count(false), 0);
  EXPECT_GT(e.bias_tau_s, best->tau_s / 2.0);
  EXPECT_LT(e.bias_tau_s, best->tau_s * 2.0);
  EXPECT_EQ(e.passes, static_cast<int>(e.evidence.size()) + 1);
  // ... and the position about as good as with the simulator's model given (1.44 against
  // 1.52 m per axis when written: a drive a few correlation times long tells tau only roughly,
  // the evidence over 15-120 s spans 5 units, and the realised error can favour another tau)
  JointSmootherOptions told = r.joint_options;
  told.compute_covariance = false;
  told.gps_sigma_m = gps.white_sigma_m;
  told.gps_bias_sigma_m = gps.bias_sigma_m;
  told.gps_bias_tau_s = gps.bias_time_s;
  const double auto_rms = PositionRms(solve.drive, r, r.joint);
  const double told_rms = PositionRms(solve.drive, r, SmoothDrive(r.JointInput(), told, r.joint));
  std::cout << "[ metric ] position RMSE per axis: auto " << auto_rms << " m, told the model "
            << told_rms << " m\n";
  EXPECT_LT(auto_rms, 1.15 * told_rms);
}

TEST(GpsErrorModel, FindsTheErrorAtHalfAHertz) {
  // GIVEN the simulator's default error from a receiver giving a fix every 2 s
  sim::GpsConfig gps;
  gps.rate_hz = 0.5;
  // WHEN the model is found (the lags and the lag-one pairs in fix intervals)
  const pipeline::OptimiseResult r = SolveAuto(61, gps, 4).result;
  // THEN the error is found correlated, its diffusion q = sigma_b^2 / tau within 1.5x of the
  // truth (at 1 s lags and pairs of at most 1.5 s there were none: it stayed white)
  const GpsErrorModelEstimate& e = r.gps_error_model;
  ExpectCorrelatedWithTheTrueDiffusion(e, gps);
}

TEST(GpsErrorModel, KeepsWhiteOnAWhiteGps) {
  sim::GpsConfig gps;
  gps.bias_sigma_m = 0.0;
  gps.outlier_probability = 0.0;
  const pipeline::OptimiseResult r = SolveAuto(71, gps, 2).result;
  const GpsErrorModelEstimate& e = r.gps_error_model;
  EXPECT_FALSE(e.residuals.Correlated());
  EXPECT_EQ(e.chosen, "white");
  EXPECT_EQ(e.passes, 0);
  EXPECT_TRUE(r.joint.gps_bias_enu_m.empty());
  EXPECT_GT(e.white_sigma_m, gps.white_sigma_m / 1.5);
  EXPECT_LT(e.white_sigma_m, gps.white_sigma_m * 1.5);
}

TEST(GpsErrorModel, ExplicitErrorStatesAreGaussMarkov) {
  pipeline::OptimiseSettings settings;
  EXPECT_EQ(pipeline::GpsErrorSettings(settings).model, GpsErrorModel::kAuto);  // the default
  settings.gps_error_model = "white";
  EXPECT_EQ(pipeline::GpsErrorSettings(settings).model, GpsErrorModel::kWhite);
  settings.gps_error_model = "auto";
  settings.gps_bias_sigma_m = 2.0;  // given: the model, whatever the name
  EXPECT_EQ(pipeline::GpsErrorSettings(settings).model, GpsErrorModel::kGaussMarkov);
}

TEST(GpsErrorModel, BadValuesThrow) {
  EXPECT_THROW(ParseGpsErrorModel("markov"), Error);
  pipeline::OptimiseSettings settings;
  settings.gps_error_model = "gaussian";
  EXPECT_THROW(pipeline::CheckOptimiseSettings(settings), Error);
  settings.gps_error_model = "gauss-markov";  // needs a positive bias sigma
  EXPECT_THROW(pipeline::CheckOptimiseSettings(settings), Error);
  settings.gps_bias_sigma_m = 2.0;
  EXPECT_NO_THROW(pipeline::CheckOptimiseSettings(settings));
  GpsErrorModelSettings model;
  model.model = GpsErrorModel::kAuto;
  model.structure_lags_s = {1.0};
  EXPECT_THROW(CheckGpsErrorModelSettings(model), Error);
  model.structure_lags_s = {1.0, 2.0};
  model.start_tau_s = 0.0;
  EXPECT_THROW(CheckGpsErrorModelSettings(model), Error);
  model.start_tau_s = 60.0;
  model.max_tau_s = 30.0;  // below the start
  EXPECT_THROW(CheckGpsErrorModelSettings(model), Error);
  model.max_tau_s = 3600.0;
  model.min_correlation = 1.5;
  EXPECT_THROW(CheckGpsErrorModelSettings(model), Error);
}

}  // namespace
}  // namespace nav::solvers
