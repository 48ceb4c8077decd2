// Lever arm x_c: the residual against hand values, its Jacobian against numeric differences, and
// recovery of a known x_c where the report's mean of ratios is badly off.
#include "nav/solvers/lever_arm.h"

#include <cmath>
#include <iostream>
#include <memory>
#include <random>

#include <gtest/gtest.h>

#include "nav/core/error.h"
#include "solvers/jacobian_check.h"

namespace nav::solvers {
namespace {

constexpr double kTrueXc = 0.35;
constexpr double kTrueBy = 0.08;

// A 10-minute drive at 40 Hz: speed 8-14 m/s, yaw rate a mix of slow and quick turns; the
// lateral accelerometer sees omega v + omegadot x_c + b_y + noise (sigma 0.03 m/s^2), plus a
// pot hole every 30 s (a 0.25 s kick of 3 m/s^2); the gyro has 0.002 rad/s of noise.
std::vector<LeverArmSample> MakeDrive(unsigned seed, bool steady_turn = false) {
  std::mt19937 rng(seed);
  std::normal_distribution<double> accel_noise(0.0, 0.03), gyro_noise(0.0, 0.002);
  std::vector<double> t, omega, speed, lateral;
  for (int k = 0; k < 24000; ++k) {
    const double time = 0.025 * k;
    const double v = 11.0 + 3.0 * std::sin(0.05 * time);
    double w = 0.25 * std::sin(0.3 * time) + 0.1 * std::sin(1.1 * time);
    double wdot = 0.075 * std::cos(0.3 * time) + 0.11 * std::cos(1.1 * time);
    if (steady_turn) w = 0.2, wdot = 0.0;
    double y = w * v + wdot * kTrueXc + kTrueBy + accel_noise(rng);
    if (k % 1200 < 10) y += 3.0;
    t.push_back(time);
    // A noise-free gyro in the steady turn: omegadot is exactly zero (with noise, its scatter
    // alone would give x_c a nominal, meaningless precision; see docs/solvers/lever-arm.md).
    omega.push_back(steady_turn ? w : w + gyro_noise(rng));
    speed.push_back(v);
    lateral.push_back(y);
  }
  return LeverArmSamplesFromSeries(t, omega, speed, lateral, 8);
}

TEST(LateralAccelResidual, MatchesHandValueAndNumericJacobian) {
  const LeverArmSample s{0.2, 0.5, 10.0, 2.4, 1.5, 2.0, 0.1, -0.5, 0.05};
  // r = (2.4 - 0.1 - 2.0 - 0.5 * 0.3 - 1.5 * (-0.02) - 0.1 * 0.9 - (-0.5) * 0.02
  //      - 0.05 * (-1)) / 0.05 = 3.0
  // (omega Xdot = 2.0, road-tilt regressors 0.1, -0.5, 0.05 with gains 0.9, 0.02, -1)
  double x_c = 0.3, b_y = 0.1, kappa = -0.02, grade = -1.0, r = 0.0;
  const double tilt[2] = {0.9, 0.02};
  LateralAccelResidual{s, 0.05}(&x_c, &b_y, &kappa, tilt, &grade, &r);
  EXPECT_NEAR(r, 3.0, 1e-12);
  std::unique_ptr<ceres::CostFunction> cost(LateralAccelResidual::Create(s, 0.05));
  testing::ExpectJacobiansMatchNumeric(*cost, {{0.3}, {0.1}, {-0.02}, {0.9, 0.02}, {-1.0}});
}

TEST(LeverArmSamplesFromSeries, CentralDifferenceWindowMeansAndSizeChecks) {
  const auto samples = LeverArmSamplesFromSeries({0.0, 0.1, 0.2, 0.3}, {0.0, 0.1, 0.4, 0.9},
                                                 {5, 5, 5, 5}, {0, 1, 2, 4}, 1);
  ASSERT_EQ(samples.size(), 2u);
  EXPECT_NEAR(samples[0].yaw_accel_radps2, (0.4 - 0.0) / 0.2, 1e-12);
  EXPECT_NEAR(samples[1].yaw_accel_radps2, (0.9 - 0.1) / 0.2, 1e-12);
  // Trapezoid means over the same windows: lateral ((0 + 1) / 2 + (1 + 2) / 2) 0.1 / 0.2 = 1.0 and
  // ((1 + 2) / 2 + (2 + 4) / 2) 0.1 / 0.2 = 2.25; omega v (0, 0.5, 2, 4.5): 0.75 and 2.25.
  EXPECT_NEAR(samples[0].lateral_accel_mps2, 1.0, 1e-12);
  EXPECT_NEAR(samples[1].lateral_accel_mps2, 2.25, 1e-12);
  EXPECT_NEAR(samples[0].yaw_rate_speed_mps2, 0.75, 1e-12);
  EXPECT_NEAR(samples[1].yaw_rate_speed_mps2, 2.25, 1e-12);
  EXPECT_EQ(samples[0].forward_accel_mps2, 0.0);
  EXPECT_EQ(samples[1].yaw_rate_radps, 0.4);
  EXPECT_EQ(samples[1].forward_speed_mps, 5.0);
  EXPECT_THROW(LeverArmSamplesFromSeries({0.0, 0.1}, {0.0}, {1, 1}, {0, 0}, 1), Error);
  EXPECT_THROW(LeverArmSamplesFromSeries({0.0, 0.0, 0.0}, {0, 0, 0}, {1, 1, 1}, {0, 0, 0}, 1),
               Error);
}

TEST(EstimateLeverArm, RecoversXcWhereMeanOfRatioFails) {
  // GIVEN a drive with a lateral bias, gyro noise and pot holes
  const auto samples = MakeDrive(1);
  // WHEN estimating x_c by robust least squares and by the report's mean of ratios
  const LeverArmOptions options;
  const LeverArmResult result = EstimateLeverArm(samples, options);
  const double ratio = LeverArmMeanOfRatio(samples, 1e-3);
  std::cout << "[ metric ] x_c " << result.x_c_m << " m (95 % [" << result.x_c_ci95_low_m << ", "
            << result.x_c_ci95_high_m << "]), b_y " << result.b_y_mps2 << ", mean of ratio "
            << ratio << " m\n";
  // THEN x_c is within 2 cm with a 95 % interval containing the truth; the ratio is far off
  EXPECT_NEAR(result.x_c_m, kTrueXc, 0.02);
  EXPECT_NEAR(result.b_y_mps2, kTrueBy, 0.01);
  ASSERT_TRUE(result.covariance.has_value()) << result.covariance_message;
  EXPECT_LT(result.x_c_ci95_low_m, kTrueXc);
  EXPECT_GT(result.x_c_ci95_high_m, kTrueXc);
  EXPECT_LT(result.x_c_ci95_high_m - result.x_c_ci95_low_m, 0.04);
  EXPECT_GT(std::abs(ratio - kTrueXc), 0.02) << "the mean of ratio should be fragile here";
  EXPECT_GT(std::abs(ratio - kTrueXc), 5.0 * std::abs(result.x_c_m - kTrueXc));
  EXPECT_TRUE(result.observability.AllObservable()) << result.observability.message;
}

TEST(EstimateLeverArm, SteadyTurningReportsXcUnobservable) {
  LeverArmOptions options;
  const LeverArmResult result = EstimateLeverArm(MakeDrive(2, true), options);
  ASSERT_EQ(result.observability.unobservable.size(), 1u) << result.observability.message;
  EXPECT_EQ(result.observability.unobservable[0], "x_c");
  EXPECT_FALSE(result.covariance.has_value());
  EXPECT_NE(result.covariance_message.find("x_c"), std::string::npos);
}

TEST(EstimateLeverArm, RejectsNonPositiveNoiseAndTooFewSamples) {
  LeverArmOptions options;
  options.accel_noise_density_mps2_per_sqrt_hz = -1.0;
  EXPECT_THROW(EstimateLeverArm(MakeDrive(3), options), Error);
  const LeverArmOptions defaults;
  EXPECT_THROW(EstimateLeverArm({}, defaults), Error);
}

// Residuals correlated over seconds (a first-order Gauss-Markov error of 0.05 m/s^2 with a 5 s
// time constant, like a speed error times the yaw rate) and a case yawed by 1.5 deg (the lateral
// axis reads -sin(1.5 deg) of the forward specific force): kappa is recovered, x_c stays within
// 3 cm, and the Newey-West interval is several times wider than the i.i.d. one and contains the
// truth in most of 20 seeds (the i.i.d. one would in far fewer).
TEST(EstimateLeverArm, SandwichIntervalIsHonestUnderCorrelatedErrors) {
  const double kappa_true = -std::sin(1.5 * M_PI / 180.0);
  int covered = 0, covered_naive = 0;
  for (unsigned seed = 0; seed < 20; ++seed) {
    std::mt19937 rng(100 + seed);
    std::normal_distribution<double> white(0.0, 1.0);
    std::vector<double> t, omega, speed, lateral, forward;
    double colored = 0.0;
    const double rho = std::exp(-0.025 / 5.0);
    for (int k = 0; k < 24000; ++k) {
      const double time = 0.025 * k;
      const double v = 11.0 + 3.0 * std::sin(0.05 * time);
      const double w = 0.25 * std::sin(0.3 * time) + 0.1 * std::sin(1.1 * time);
      const double wdot = 0.075 * std::cos(0.3 * time) + 0.11 * std::cos(1.1 * time);
      const double x = 0.8 * std::sin(0.4 * time) + 0.3 * std::sin(0.9 * time + 1.0);
      colored = rho * colored + 0.05 * std::sqrt(1.0 - rho * rho) * white(rng);
      t.push_back(time);
      omega.push_back(w);
      speed.push_back(v);
      forward.push_back(x);
      lateral.push_back(w * v + wdot * kTrueXc + kTrueBy + kappa_true * x + colored +
                        0.01 * white(rng));
    }
    const auto samples = LeverArmSamplesFromSeries(t, omega, speed, lateral, forward, 8);
    const LeverArmResult result = EstimateLeverArm(samples, LeverArmOptions());
    ASSERT_TRUE(result.covariance.has_value()) << result.covariance_message;
    // Within 3 of its sandwich sigmas, which are a few centimetres (the coloured error's).
    const double x_c_sigma = std::sqrt((*result.covariance)(0, 0));
    EXPECT_LT(x_c_sigma, 0.035);
    EXPECT_NEAR(result.x_c_m, kTrueXc, 3.0 * x_c_sigma);
    EXPECT_LT(result.kappa_sigma, 0.01);
    EXPECT_NEAR(result.kappa, kappa_true, 3.0 * result.kappa_sigma);
    EXPECT_GT(result.x_c_sigma_inflation, 3.0);
    // The loss' scale from the residuals (the coloured error's 0.05 m/s^2), not the datasheet's
    // 0.009 m/s^2 (noise_sigma_passes 0).
    EXPECT_NEAR(result.noise_sigma_mps2, 0.05, 0.01);
    if (seed == 0) {
      LeverArmOptions datasheet;
      datasheet.noise_sigma_passes = 0;
      EXPECT_DOUBLE_EQ(EstimateLeverArm(samples, datasheet).noise_sigma_mps2,
                       SampleSigma(datasheet.accel_noise_density_mps2_per_sqrt_hz,
                                   datasheet.sample_interval_s, "density"));
    }
    const double half = 1.96 * x_c_sigma;
    const double half_naive = half / result.x_c_sigma_inflation;
    covered += std::abs(result.x_c_m - kTrueXc) <= half;
    covered_naive += std::abs(result.x_c_m - kTrueXc) <= half_naive;
  }
  std::cout << "[ metric ] 95 % interval covers x_c in " << covered
            << " of 20 (i.i.d.: " << covered_naive << ")\n";
  EXPECT_GE(covered, 16);
  EXPECT_LT(covered_naive, covered);
}

// Errors in variables: a speed error dv enters x_c through omega dv; LeverArmSpeedSensitivity's
// S gives dx_c = S^T dv. Three minutes of the turning drive with an exact lateral accelerometer
// and gyro, the speed off by a Gauss-Markov error (sigma 0.1 m/s, 10 s), no robust loss: S^T dv
// against refits (finite difference, Huber on) and S^T Sigma_v S against the scatter of x_c over
// 200 draws of dv.
struct TurningSeries {
  std::vector<double> t, omega, speed, lateral;
};

TurningSeries MakeTurningSeries() {
  TurningSeries s;
  for (int k = 0; k < 7200; ++k) {
    const double time = 0.025 * k;
    const double v = 11.0 + 3.0 * std::sin(0.05 * time);
    const double w = 0.25 * std::sin(0.3 * time) + 0.1 * std::sin(1.1 * time);
    const double wdot = 0.075 * std::cos(0.3 * time) + 0.11 * std::cos(1.1 * time);
    s.t.push_back(time);
    s.omega.push_back(w);
    s.speed.push_back(v);
    s.lateral.push_back(w * v + wdot * kTrueXc + kTrueBy);
  }
  return s;
}

LeverArmResult FitWithSpeed(const TurningSeries& s, const std::vector<double>& speed,
                            const LeverArmOptions& options) {
  return EstimateLeverArm(LeverArmSamplesFromSeries(s.t, s.omega, speed, s.lateral, 8), options);
}

TEST(LeverArmSpeedSensitivity, MatchesRefitsAndMonteCarlo) {
  const TurningSeries s = MakeTurningSeries();
  const double sigma_v = 0.1, rho = std::exp(-0.025 / 10.0);
  std::mt19937 rng(7);
  std::normal_distribution<double> white(0.0, 1.0);
  const auto draw = [&]() {  // v + a Gauss-Markov error
    std::vector<double> v = s.speed;
    double e = sigma_v * white(rng);
    for (double& x : v) {
      x += e;
      e = rho * e + sigma_v * std::sqrt(1.0 - rho * rho) * white(rng);
    }
    return v;
  };
  // Finite difference with the default Huber loss: a 1 mm/s-scale error.
  const LeverArmOptions huber;
  const LeverArmResult base = FitWithSpeed(s, s.speed, huber);
  const Eigen::MatrixXd sensitivity = LeverArmSpeedSensitivity(s.t, s.omega, 8, base);
  ASSERT_EQ(sensitivity.rows(), 7200);
  std::vector<double> small = draw();
  double predicted = 0.0;
  for (std::size_t k = 0; k < small.size(); ++k) {
    small[k] = s.speed[k] + 0.01 * (small[k] - s.speed[k]);
    predicted += sensitivity(static_cast<Eigen::Index>(k), 0) * (small[k] - s.speed[k]);
  }
  const double refit = FitWithSpeed(s, small, huber).x_c_m - base.x_c_m;
  std::cout << "[ metric ] x_c change: refit " << refit << " m, S^T dv " << predicted << " m\n";
  EXPECT_NEAR(refit, predicted, 0.02 * std::abs(predicted) + 1e-7);
  // S^T Sigma_v S for Sigma_v(k, l) = sigma^2 rho^|k - l|: with a_k = rho a_{k-1} + S_k,
  // sum_kl S_k S_l rho^|k-l| = 2 sum_k S_k a_k - sum_k S_k^2.
  LeverArmOptions plain;
  plain.loss = {"none", 1.0};
  const Eigen::VectorXd g =
      LeverArmSpeedSensitivity(s.t, s.omega, 8, FitWithSpeed(s, s.speed, plain)).col(0);
  double a = 0.0, cross = 0.0;
  for (Eigen::Index k = 0; k < g.size(); ++k) a = rho * a + g(k), cross += g(k) * a;
  const double propagated = sigma_v * std::sqrt(2.0 * cross - g.squaredNorm());
  double sum_sq = 0.0;
  const int runs = 200;
  for (int run = 0; run < runs; ++run) {
    const double e = FitWithSpeed(s, draw(), plain).x_c_m - kTrueXc;
    sum_sq += e * e;
  }
  const double scatter = std::sqrt(sum_sq / runs);
  std::cout << "[ metric ] x_c from speed errors: propagated sigma " << propagated
            << " m, Monte Carlo " << scatter << " m\n";
  EXPECT_NEAR(propagated, scatter, 0.15 * scatter);
  EXPECT_GT(propagated, 1e-3);  // not negligible: 0.1 m/s over turns of 0.25 rad/s
  EXPECT_THROW(LeverArmSpeedSensitivity({0.0, 1.0}, {0.0, 1.0}, 8, base), Error);
}

// AddSpeedCovariance widens the interval by the propagated variance and keeps it centred.
TEST(AddSpeedCovariance, WidensTheIntervalByThePropagatedVariance) {
  const TurningSeries s = MakeTurningSeries();
  std::vector<double> v = s.speed;
  for (std::size_t k = 0; k < v.size(); ++k) v[k] += 0.05 * std::sin(0.3 * s.t[k]);
  LeverArmResult fit = FitWithSpeed(s, v, LeverArmOptions());
  ASSERT_TRUE(fit.covariance.has_value()) << fit.covariance_message;
  const double sandwich = (*fit.covariance)(0, 0);
  Eigen::Matrix2d speed;
  speed << 4e-6, 1e-7, 1e-7, 1e-6;
  AddSpeedCovariance(speed, &fit);
  EXPECT_NEAR((*fit.covariance)(0, 0), sandwich + 4e-6, 1e-15);
  EXPECT_NEAR(fit.x_c_ci95_high_m - fit.x_c_m, 1.96 * std::sqrt(sandwich + 4e-6), 1e-12);
  EXPECT_NEAR(fit.x_c_m - fit.x_c_ci95_low_m, 1.96 * std::sqrt(sandwich + 4e-6), 1e-12);
  EXPECT_NEAR(fit.x_c_sandwich_sigma_m, std::sqrt(sandwich), 1e-12);
  EXPECT_NE(fit.covariance_message.find("propagated"), std::string::npos);
}

}  // namespace
}  // namespace nav::solvers
