// GPS error states of the joint smoother (JointSmootherOptions::gps.bias_sigma_m): the functors
// against hand values and numeric derivatives, GpsBiasAt, the option checks, and a simulated
// drive whose GPS error is mostly a Gauss-Markov bias (the simulator's default GPS), solved with
// and without the error states.
#include <cmath>
#include <iomanip>
#include <iostream>
#include <memory>
#include <utility>
#include <vector>

#include <gtest/gtest.h>
#include <Eigen/LU>

#include "nav/core/error.h"
#include "nav/core/time.h"
#include "nav/geo/geodesy.h"
#include "nav/pipeline/optimise_pipeline.h"
#include "nav/sim/route.h"
#include "nav/sim/simulator.h"
#include "nav/solvers/joint_smoother.h"
#include "nav/solvers/joint_smoother_factors.h"
#include "solvers/jacobian_check.h"
#include "solvers/test_helpers.h"

namespace nav::solvers {
namespace {

TEST(GpsBiasFactors, MatchHandValuesAndNumericJacobians) {
  // Keyframes (0, 0) and (2, 0) 0.2 s apart, the fix at w = 0.5 with a time offset of 0.1 s: the
  // position (1, 0) - 0.1 (2, 0) / 0.2 = (0, 0); fix (0, 1), error state (1, 0.5), sigma 2:
  // r = ((0, 0) + (1, 0.5) - (0, 1)) / 2 = (0.5, -0.25).
  const double p0[2] = {0.0, 0.0}, p1[2] = {2.0, 0.0}, delay = 0.1, bias[2] = {1.0, 0.5};
  double r[2];
  const GpsPositionResidual gps{{true, true}, 0.5, 0.2, Eigen::Vector2d(0.0, 1.0), 2.0};
  ASSERT_TRUE(gps(p0, p1, &delay, bias, r));
  EXPECT_NEAR(r[0], 0.5, 1e-12);
  EXPECT_NEAR(r[1], -0.25, 1e-12);
  // Fixes 60 s apart, tau 120 s, sigma_b 2 m: phi = exp(-0.5) = 0.6065307, sigma = 2 sqrt(1 -
  // exp(-1)) = 1.5901202; b0 = (1, 2), b1 = (0.5, 1): r = (b1 - phi b0) / sigma.
  std::unique_ptr<ceres::CostFunction> process(GpsBiasProcessResidual::Create(60.0, 2.0, 120.0));
  const double b0[2] = {1.0, 2.0}, b1[2] = {0.5, 1.0};
  const double* blocks[2] = {b0, b1};
  ASSERT_TRUE(process->Evaluate(blocks, r, nullptr));
  EXPECT_NEAR(r[0], -0.0669953504, 1e-9);
  EXPECT_NEAR(r[1], -0.1339907009, 1e-9);
  // The stationary variance is kept: phi^2 sigma_b^2 + sigma^2 = sigma_b^2, also at 1 s.
  std::unique_ptr<ceres::CostFunction> one_second(GpsBiasProcessResidual::Create(1.0, 2.0, 120.0));
  const double zero[2] = {0.0, 0.0}, unit[2] = {1.0, 1.0};
  const double* unit_blocks[2] = {zero, unit};
  ASSERT_TRUE(one_second->Evaluate(unit_blocks, r, nullptr));
  const double sigma_1s = 1.0 / r[0];
  const double phi_1s = std::exp(-1.0 / 120.0);
  EXPECT_NEAR(phi_1s * phi_1s * 4.0 + sigma_1s * sigma_1s, 4.0, 1e-12);

  std::unique_ptr<ceres::CostFunction> gps_cost(
      GpsPositionResidual::Create({true, true}, 0.3, 0.2, Eigen::Vector2d(0.5, 1.0), 0.5));
  testing::ExpectJacobiansMatchNumeric(*gps_cost, {{0.0, 0.1}, {2.0, 0.3}, {0.07}, {0.8, -1.2}});
  testing::ExpectJacobiansMatchNumeric(*process, {{1.0, 2.0}, {0.5, 1.0}});
}

TEST(GpsBiasAt, InterpolatesBetweenStatesAndDecaysOutside) {
  JointSmootherResult result;
  EXPECT_EQ(result.GpsBiasAt(5.0), Eigen::Vector2d::Zero());  // no error states
  result.gps_bias_stamp_s = {10.0, 20.0};
  result.gps_bias_enu_m = {Eigen::Vector2d(1.0, -2.0), Eigen::Vector2d(3.0, 0.0)};
  result.gps_bias_tau_s = 100.0;
  EXPECT_NEAR((result.GpsBiasAt(15.0) - Eigen::Vector2d(2.0, -1.0)).norm(), 0.0, 1e-12);
  EXPECT_NEAR((result.GpsBiasAt(20.0) - Eigen::Vector2d(3.0, 0.0)).norm(), 0.0, 1e-12);
  const double decay = std::exp(-0.5);  // 50 s at tau 100 s
  EXPECT_NEAR((result.GpsBiasAt(70.0) - decay * Eigen::Vector2d(3.0, 0.0)).norm(), 0.0, 1e-12);
  EXPECT_NEAR((result.GpsBiasAt(-40.0) - decay * Eigen::Vector2d(1.0, -2.0)).norm(), 0.0, 1e-12);
}

TEST(GpsBiasOptions, BadValuesThrow) {
  JointSmootherInput input;
  input.time_s = {0.0, 0.1, 0.2};
  input.gyro_z_radps = input.forward_accel_mps2 = input.mag_yaw_enu_rad = {0.0, 0.0, 0.0};
  input.gps = {{0.05, Eigen::Vector2d::Zero(), 1.0}};
  JointSmootherOptions options;
  options.gps.bias_sigma_m = -1.0;
  EXPECT_THROW(SmoothDrive(input, options), Error);
  options.gps.bias_sigma_m = 2.0;
  options.gps.bias_tau_s = 0.0;
  EXPECT_THROW(SmoothDrive(input, options), Error);
  pipeline::OptimiseSettings settings;
  settings.gps_bias_sigma_m = 2.0;
  settings.gps_bias_tau_s = -5.0;
  EXPECT_THROW(pipeline::CheckOptimiseSettings(settings), Error);
}

struct DriveErrors {
  double position_rms_m = 0.0;  // per axis, at the keyframes
  double coverage = 0.0;        // share of covariance keyframes inside the 95 % ellipse
  double sigma_rms_m = 0.0;     // reported position sigma per axis, RMS
};

DriveErrors Evaluate(const JointSmootherResult& joint, const std::vector<Eigen::Vector2d>& truth) {
  DriveErrors d;
  std::vector<Eigen::Vector2d> errors;
  for (std::size_t i = 0; i < truth.size(); ++i)
    errors.push_back(joint.position_enu_m[i] - truth[i]);
  d.position_rms_m = testing::AxisRms(errors);
  double inside = 0.0, sigma_sq = 0.0;
  for (std::size_t j = 0; j < joint.covariance_keyframes.size(); ++j) {
    const Eigen::Vector2d& e = errors[joint.covariance_keyframes[j]];
    const Eigen::Matrix2d& p = joint.position_covariance_m2[j];
    inside += e.dot(p.inverse() * e) <= 5.991 ? 1.0 : 0.0;
    sigma_sq += p.trace() / 2.0;
  }
  const double n = static_cast<double>(joint.covariance_keyframes.size());
  d.coverage = inside / n;
  d.sigma_rms_m = std::sqrt(sigma_sq / n);
  return d;
}

TEST(GpsBiasSmoother, SimulatedDriveWithGaussMarkovGpsError) {
  // GIVEN donuts and a two-lap city drive with the simulator's default GPS (Gauss-Markov bias
  // 2 m per axis over 120 s, white 0.4 m at HDOP 1, outliers)
  const testing::DonutsAndCity recorded = testing::SimulateDonutsAndCity(51, 5, 12.0, 4.0, 2);
  const sim::SimulatedDrive& drive = recorded.drive;
  // WHEN solving without GPS error states (the white model) and with them at the simulator's
  // values
  pipeline::OptimiseSettings white;
  white.gps_error_model = "white";
  const pipeline::OptimiseResult off =
      pipeline::RunOptimisePipeline(recorded.donuts.drive, recorded.drive.drive, white);
  JointSmootherOptions on_options = off.joint_options;
  on_options.gps.sigma_m = 0.4;
  on_options.gps.bias_sigma_m = 2.0;
  on_options.gps.bias_tau_s = 120.0;
  const JointSmootherResult on = SmoothDrive(off.JointInput(), on_options, off.joint);
  // THEN
  const std::vector<Eigen::Vector2d> truth = testing::TruthAtKeyframes(drive, off);
  const DriveErrors e_off = Evaluate(off.joint, truth);
  const DriveErrors e_on = Evaluate(on, truth);
  // The error states follow the GPS's own error (measured - true, outliers left out).
  std::vector<Eigen::Vector2d> gps_error, bias_error;
  for (const auto& g : drive.truth.gps) {
    if (g.outlier) continue;
    const double stamp = NanosToSeconds(g.time_ns) - NanosToSeconds(off.t0_ns);
    gps_error.push_back(g.error_enu_m.head<2>());
    bias_error.push_back(on.GpsBiasAt(stamp) - g.error_enu_m.head<2>());
  }
  std::cout << "[ metric ] city drive, GPS error " << testing::AxisRms(gps_error)
            << " m per axis: position RMSE per axis without / with GPS error states "
            << e_off.position_rms_m << " / " << e_on.position_rms_m << " m, reported sigma "
            << e_off.sigma_rms_m << " / " << e_on.sigma_rms_m << " m, 95 % ellipse coverage "
            << e_off.coverage << " / " << e_on.coverage << "; error states against the GPS error "
            << testing::AxisRms(bias_error) << " m\n";
  // ... the position is closer to the truth (1.60 against 1.88 m per axis when written), and
  // its covariance now covers the error (without the states the fixes' error is taken as
  // independent and the reported sigma, 0.43 m, is a quarter of the error)
  EXPECT_LT(e_on.position_rms_m, 0.9 * e_off.position_rms_m);
  EXPECT_GT(e_on.coverage, 0.9);
  EXPECT_LT(e_off.coverage, 0.5);
  EXPECT_GT(e_on.sigma_rms_m, 2.0 * e_off.sigma_rms_m);
  // ... and the error states are what the fixes hold beyond the position: z = p + b + white, so
  // b - (z - p_true) is the position's error again (and no smaller than the white part)
  EXPECT_LT(testing::AxisRms(bias_error), testing::AxisRms(gps_error));
}

TEST(GpsBiasSmoother, LogEvidencePrefersTheSimulatorsErrorModel) {
  // GIVEN the two-lap city drive with the simulator's Gauss-Markov GPS error (2 m, 120 s)
  const pipeline::OptimiseResult r = testing::WhiteSolveOfCity(51, 2);
  EXPECT_TRUE(std::isnan(r.joint.log_evidence));  // not asked
  // WHEN the evidence of error models is computed, the simulator's and ones 4x off in sigma_b
  const auto evidence = [&](double sigma_b_m, double tau_s) {
    JointSmootherOptions o = r.joint_options;
    o.covariance.compute = false;
    o.solve.compute_log_evidence = true;
    o.gps.sigma_m = 0.4;
    o.gps.bias_sigma_m = sigma_b_m;
    o.gps.bias_tau_s = tau_s;
    return SmoothDrive(r.JointInput(), o, r.joint).log_evidence;
  };
  const double truth = evidence(2.0, 120.0);
  const double small = evidence(0.5, 120.0);
  const double large = evidence(8.0, 120.0);
  std::cout << "[ metric ] log evidence: sigma_b 0.5 / 2 / 8 m at 120 s: " << small << " / "
            << truth << " / " << large << "\n";
  // THEN it is finite and highest at the truth: a smaller sigma_b leaves the bias in the
  // residuals (cost), a larger one pays in the normaliser and ln det (without sum ln sigma, the
  // largest sigma_b would always win)
  ASSERT_TRUE(std::isfinite(truth));
  EXPECT_GT(truth, small + 10.0);
  EXPECT_GT(truth, large + 10.0);
}

TEST(GpsBiasSmoother, LogEvidenceWithoutASolveIsTheSolvedOnes) {
  // GIVEN the two-lap city drive's white solve and a solve with error states at 2 m, 60 s
  const pipeline::OptimiseResult r = testing::WhiteSolveOfCity(51, 2);
  JointSmootherOptions o = r.joint_options;
  o.covariance.compute = false;
  o.solve.compute_log_evidence = true;
  o.gps.sigma_m = 0.4;
  o.gps.bias_sigma_m = 2.0;
  o.gps.bias_tau_s = 60.0;
  const JointSmootherResult at_60 = SmoothDrive(r.JointInput(), o, r.joint);
  // WHEN the evidence of 2 m over 120 s and 240 s is taken at that solve without solving (the
  // Gauss-Newton model's minimum about it) and by solving from it
  const auto evidence = [&](double tau_s, bool solve) {
    JointSmootherOptions other = o;
    other.gps.bias_tau_s = tau_s;
    other.solve.run = solve;
    return SmoothDrive(r.JointInput(), other, at_60).log_evidence;
  };
  // THEN they agree to about a unit one factor 2 away from the solve and a few units at 4x
  // (measured: 120 s 1.1 units apart, 240 s 3.6; sigma_b held at 2 m, so the process
  // weights change more than along the search's sigma_b = sqrt(q tau))
  for (const auto& [tau_s, tolerance] : {std::pair{120.0, 1.5}, std::pair{240.0, 5.0}}) {
    const double linearised = evidence(tau_s, false);
    const double solved = evidence(tau_s, true);
    std::cout << "[ metric ] log evidence at " << tau_s
              << " s, linearised / solved: " << std::setprecision(9) << linearised << " / "
              << solved << "\n";
    EXPECT_NEAR(linearised, solved, tolerance);
  }
}

}  // namespace
}  // namespace nav::solvers
