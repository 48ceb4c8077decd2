// The magnetometer error model's factors (Jacobians against numeric derivatives, the exact
// Gauss-Markov discretisation) and its fit (the structure function of white and Gauss-Markov
// heading errors, sigma and tau recovered).
#include <cmath>
#include <memory>
#include <random>
#include <vector>

#include <gtest/gtest.h>

#include "jacobian_check.h"
#include "nav/core/error.h"
#include "nav/solvers/joint_state_factors.h"
#include "nav/solvers/mag_error_factors.h"
#include "nav/solvers/mag_error_model.h"
#include "nav/solvers/yaw_smoother_factors.h"

namespace nav::solvers {
namespace {

constexpr double kDeg = M_PI / 180.0;

TEST(MagErrorFactors, JacobiansMatchNumericDerivatives) {
  const std::unique_ptr<ceres::CostFunction> process(
      MagDisturbanceProcessResidual::Create(0.2, 8.0 * kDeg, 5.0));
  testing::ExpectJacobiansMatchNumeric(*process, {{0.05}, {-0.02}});
  const std::unique_ptr<ceres::CostFunction> heading(
      MagHeadingDisturbedResidual::Create(3.0, 0.3, 2.0 * kDeg));
  testing::ExpectJacobiansMatchNumeric(*heading, {{-2.9}, {0.1}});  // across +-pi
  const std::unique_ptr<ceres::CostFunction> gyro(GyroYawScaledResidual::Create(0.3, 0.2, 1e-3));
  testing::ExpectJacobiansMatchNumeric(*gyro, {{0.1}, {0.41}, {2e-3}, {0.012}});
  const std::unique_ptr<ceres::CostFunction> tilted(
      MagTiltedDisturbedOnState::Create({0.7, 2.0 * kDeg}));
  testing::ExpectJacobiansMatchNumeric(*tilted, {{0.8, 10.0, 1e-3, 0.02},
                                                 {0.05},
                                                 {0.01, -0.02},
                                                 {0.005, 0.01},
                                                 {2.2},
                                                 {0.03},
                                                 {0.01, -0.02, 0.005, 0.003}});
  const std::unique_ptr<ceres::CostFunction> calibrated(
      MagCalibratedDisturbedOnState::Create({Eigen::Vector2d(0.3, 0.35), 2.0 * kDeg}, 0.7));
  testing::ExpectJacobiansMatchNumeric(*calibrated, {{0.8, 10.0, 1e-3, 0.02},
                                                     {0.05},
                                                     {0.01, -0.02},
                                                     {0.005, 0.01},
                                                     {2.2},
                                                     {0.02, -0.01},
                                                     {0.03, 0.01},
                                                     {-0.04},
                                                     {0.01, -0.02, 0.005, 0.003}});
}

TEST(MagErrorFactors, DisturbedHeadingIsTheOffsetPlusTheDisturbanceAndTheDeviation) {
  // The disturbance and the deviation curve at the magnetic heading add to the heading offset.
  const MagHeadingResidualTilted f{0.7, 2.0 * kDeg};
  const double x[4] = {0.8, 10.0, 0.0, 0.0}, tilt[2] = {0.01, -0.02}, mount[2] = {0.0, 0.0};
  const double gain[1] = {2.2}, offset[1] = {0.05}, d[1] = {0.03};
  const double curve[4] = {0.01, -0.02, 0.005, 0.003};
  const double deviation =
      0.01 * std::sin(0.7) - 0.02 * std::cos(0.7) + 0.005 * std::sin(1.4) + 0.003 * std::cos(1.4);
  const double both[1] = {0.08 + deviation};
  double plain = 0.0, shifted = 0.0;
  ASSERT_TRUE(MagTiltedOnState{f}(x, both, tilt, mount, gain, &plain));
  ASSERT_TRUE(MagTiltedDisturbedOnState{f}(x, offset, tilt, mount, gain, d, curve, &shifted));
  EXPECT_NEAR(shifted, plain, 1e-12);
  // The scaled gyro factor at s = 0 is the plain one; at s the increment is (G - b T) / (1 + s).
  const GyroYawScaledResidual scaled{0.3, 0.2, 1e-3};
  const GyroYawResidual unscaled{0.3, 0.2, 1e-3};
  const double y0[1] = {0.1}, y1[1] = {0.41}, b[1] = {2e-3}, zero[1] = {0.0}, s[1] = {0.02};
  double r0 = 0.0, r1 = 0.0, r2 = 0.0;
  ASSERT_TRUE(scaled(y0, y1, b, zero, &r0));
  ASSERT_TRUE(unscaled(y0, y1, b, &r1));
  EXPECT_NEAR(r0, r1, 1e-12);
  ASSERT_TRUE(scaled(y0, y1, b, s, &r2));
  EXPECT_NEAR(r2 * 1e-3, 0.41 - 0.1 - (0.3 - 2e-3 * 0.2) / 1.02, 1e-12);
}

TEST(MagErrorFactors, DiscretisationIsExactOverAnyStep) {
  // k steps of dt compose to one step of k dt: phi(dt)^k = phi(k dt) and the accumulated noise
  // sum_j phi^(2j) q(dt) = q(k dt) (a first-order q = 2 sigma^2 dt / tau would not compose).
  const double sigma = 8.0 * kDeg, tau = 5.0, dt = 0.2;
  const int k = 25;
  const double phi = std::exp(-dt / tau);
  const double q = std::pow(MagDisturbanceProcessResidual::Sigma(dt, sigma, tau), 2);
  double accumulated = 0.0;
  for (int j = 0; j < k; ++j) accumulated += std::pow(phi, 2 * j) * q;
  EXPECT_NEAR(std::pow(phi, k), std::exp(-k * dt / tau), 1e-14);
  EXPECT_NEAR(accumulated, std::pow(MagDisturbanceProcessResidual::Sigma(k * dt, sigma, tau), 2),
              1e-14);
  // and the stationary variance is sigma^2: q / (1 - phi^2)
  EXPECT_NEAR(q / (1.0 - phi * phi), sigma * sigma, 1e-14);
}

// A heading error series at `rate_hz` for `duration_s`: white sigma_w plus Gauss-Markov sigma_d,
// tau (exact discretisation), seeded.
void GaussMarkovSeries(double duration_s, double rate_hz, double white, double sigma, double tau,
                       std::uint64_t seed, std::vector<double>* t, std::vector<double>* e) {
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> n(0.0, 1.0);
  const double dt = 1.0 / rate_hz, phi = std::exp(-dt / tau);
  double d = sigma * n(rng);
  for (double time = 0.0; time < duration_s; time += dt) {
    t->push_back(time);
    e->push_back(d + white * n(rng));
    d = phi * d + sigma * std::sqrt(1.0 - phi * phi) * n(rng);
  }
}

TEST(MagErrorFit, StructureFunctionOfWhiteNoiseIsItsVariance) {
  std::vector<double> t, e;
  GaussMarkovSeries(3600.0, 5.0, 2.0 * kDeg, 0.0, 1.0, 7, &t, &e);
  const MagErrorFitSettings settings;
  for (double lag : {0.2, 1.0, 10.0}) {
    const double s = HeadingStructureFunction(t, e, lag, 0.1, settings);
    EXPECT_NEAR(std::sqrt(s) / kDeg, 2.0, 0.05) << lag;
  }
  // A fit of white noise finds no disturbance worth a model: the white sigma carries it.
  const MagErrorFit fit = FitMagErrorModel(t, e, settings);
  ASSERT_TRUE(fit.ok());
  EXPECT_NEAR(fit.white_sigma_rad / kDeg, 2.0, 0.1);
  EXPECT_LT(fit.sigma_rad, 0.3 * kDeg);
}

TEST(MagErrorFit, RecoversSigmaAndTauOfAGaussMarkovHeadingError) {
  // GIVEN 2 h at 5 Hz of white 2 deg + Gauss-Markov 8 deg, 5 s (the real city drive's scale)
  std::vector<double> t, e;
  GaussMarkovSeries(7200.0, 5.0, 2.0 * kDeg, 8.0 * kDeg, 5.0, 11, &t, &e);
  const MagErrorFit fit = FitMagErrorModel(t, e, MagErrorFitSettings());
  // THEN sigma_d within 10 %, tau within 25 %, the white sigma within 0.5 deg
  ASSERT_TRUE(fit.ok());
  EXPECT_NEAR(fit.sigma_rad / kDeg, 8.0, 0.8);
  EXPECT_NEAR(fit.tau_s, 5.0, 1.25);
  EXPECT_NEAR(fit.white_sigma_rad / kDeg, 2.0, 0.5);
  const MagErrorModel model = fit.Model();
  EXPECT_TRUE(model.On());
  EXPECT_EQ(model.Brief().rfind("gauss-markov (white ", 0), 0u) << model.Brief();
}

TEST(MagErrorFit, TooFewSamplesDoNotFitAndBadSettingsThrow) {
  std::vector<double> t = {0.0, 0.2, 0.4}, e = {0.0, 0.01, 0.02};
  EXPECT_FALSE(FitMagErrorModel(t, e, MagErrorFitSettings()).ok());
  EXPECT_FALSE(FitMagErrorModel(t, e, MagErrorFitSettings()).Model().On());
  MagErrorFitSettings bad;
  bad.max_tau_s = bad.min_tau_s;
  EXPECT_THROW(FitMagErrorModel(t, e, bad), Error);
  EXPECT_THROW(FitMagErrorModel(t, {0.0}, MagErrorFitSettings()), Error);
  MagErrorModel model;
  model.sigma_rad = 0.1;
  model.tau_s = 0.0;
  EXPECT_THROW(CheckMagErrorModel(model), Error);
}

}  // namespace
}  // namespace nav::solvers
