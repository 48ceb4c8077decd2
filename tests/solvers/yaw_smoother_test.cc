// Yaw smoother: angle handling, functors against hand values and numeric derivatives, and a
// drive where gyro and magnetometer together beat each alone.
#include "nav/solvers/yaw_smoother.h"
#include "nav/solvers/priors.h"

#include <cmath>
#include <iostream>
#include <memory>
#include <random>

#include <gtest/gtest.h>

#include "nav/core/error.h"
#include "nav/core/frames.h"
#include "nav/solvers/angle.h"
#include "nav/solvers/yaw_smoother_factors.h"
#include "solvers/jacobian_check.h"

namespace nav::solvers {
namespace {

constexpr double kDeg = M_PI / 180.0;

struct Truth {
  YawSmootherInput input;
  std::vector<double> yaw_rad;
  std::vector<double> bias_radps;
};

// Ten minutes at 40 Hz: turns of up to 0.5 rad/s (the yaw passes +-pi many times); gyro bias
// 0.02 rad/s drifting by 0.005 rad/s over the drive; gyro noise 0.005 rad/s per sample;
// magnetic yaw with 2 deg noise and six 5 s disturbances of 25 deg.
Truth MakeDrive(unsigned seed) {
  std::mt19937 rng(seed);
  std::normal_distribution<double> gyro_noise(0.0, 0.005), mag_noise(0.0, 2.0 * kDeg);
  Truth truth;
  double yaw = 0.3;
  for (int k = 0; k < 24000; ++k) {
    const double t = 0.025 * k;
    const double rate = 0.5 * std::sin(0.07 * t) * std::sin(0.011 * t + 0.4);
    const double bias = 0.02 + 0.005 * t / 600.0;
    truth.input.time_s.push_back(t);
    truth.input.gyro_z_radps.push_back(rate + bias + gyro_noise(rng));
    double mag = yaw + mag_noise(rng);
    if (k % 4000 > 3000 && k % 4000 < 3200) mag += 25.0 * kDeg;
    truth.input.mag_yaw_enu_rad.push_back(WrapAngle(mag));
    truth.yaw_rad.push_back(yaw);
    truth.bias_radps.push_back(bias);
    yaw = WrapAngle(yaw + rate * 0.025);
  }
  return truth;
}

double YawRmseDeg(const Truth& truth, const YawSmootherResult& result) {
  double sum = 0.0;
  for (std::size_t k = 0; k < truth.yaw_rad.size(); ++k) {
    const double e = WrapAngle(result.YawAt(truth.input.time_s[k]) - truth.yaw_rad[k]);
    sum += e * e;
  }
  return std::sqrt(sum / truth.yaw_rad.size()) / kDeg;
}

TEST(NormalizeAngle, WrapsAndKeepsDerivative) {
  EXPECT_NEAR(NormalizeAngle(3.0 * M_PI / 2.0), -M_PI / 2.0, 1e-12);
  EXPECT_NEAR(NormalizeAngle(-3.0 * M_PI / 2.0), M_PI / 2.0, 1e-12);
  EXPECT_NEAR(NormalizeAngle(0.3), 0.3, 1e-15);
  const ceres::Jet<double, 1> x(7.0, 0);
  const auto wrapped = NormalizeAngle(x);
  EXPECT_NEAR(wrapped.a, 7.0 - 2.0 * M_PI, 1e-12);
  EXPECT_EQ(wrapped.v[0], 1.0);
}

TEST(AngleManifold, PlusAndMinusWrap) {
  std::unique_ptr<ceres::Manifold> manifold(AngleManifold::Create());
  const double x = 3.0, delta = 0.5;
  double y = 0.0, back = 0.0;
  manifold->Plus(&x, &delta, &y);
  EXPECT_NEAR(y, 3.5 - 2.0 * M_PI, 1e-12);
  manifold->Minus(&y, &x, &back);
  EXPECT_NEAR(back, 0.5, 1e-12);
}

TEST(YawFactors, MatchHandValuesAndNumericJacobians) {
  // Across +-pi: psi0 = 3.1, psi1 = -3.1 is a step of 2 pi - 6.2; with G = 0.1 and b T = 0.0168
  // the residual is (0.0831853 - 0.0832) / 0.01.
  double yaw0 = 3.1, yaw1 = -3.1, bias = 0.0042, r = 0.0;
  GyroYawResidual{0.1, 4.0, 0.01}(&yaw0, &yaw1, &bias, &r);
  EXPECT_NEAR(r, (2.0 * M_PI - 6.2 - (0.1 - 0.0168)) / 0.01, 1e-9);
  MagHeadingResidual{-3.0, 0.2, 0.05}(&yaw0, &r);  // wrap(3.1 - (-2.8)) / 0.05
  EXPECT_NEAR(r, (5.9 - 2.0 * M_PI) / 0.05, 1e-9);
  std::unique_ptr<ceres::CostFunction> gyro(GyroYawResidual::Create(0.1, 4.0, 0.01));
  testing::ExpectJacobiansMatchNumeric(*gyro, {{3.1}, {-3.1}, {0.0042}});
  std::unique_ptr<ceres::CostFunction> mag(MagHeadingResidual::Create(-3.0, 0.2, 0.05));
  testing::ExpectJacobiansMatchNumeric(*mag, {{3.1}});
  std::unique_ptr<ceres::CostFunction> walk(BiasWalkResidual::Create(1e-3));
  testing::ExpectJacobiansMatchNumeric(*walk, {{0.01}, {0.011}});
}

TEST(SmoothYaw, BeatsGyroAloneAndMagnetometerAlone) {
  const Truth truth = MakeDrive(1);
  const YawSmootherOptions options;
  const YawSmootherResult result = SmoothYaw(truth.input, options);
  const double rmse = YawRmseDeg(truth, result);
  // Baselines: the raw gyro integrated from the first magnetic yaw; the magnetic yaw itself.
  double gyro_sum = 0.0, mag_sum = 0.0, yaw = truth.input.mag_yaw_enu_rad[0];
  double bias_sum = 0.0;
  for (std::size_t k = 0; k < truth.yaw_rad.size(); ++k) {
    const double e_gyro = WrapAngle(yaw - truth.yaw_rad[k]);
    const double e_mag = WrapAngle(truth.input.mag_yaw_enu_rad[k] - truth.yaw_rad[k]);
    gyro_sum += e_gyro * e_gyro;
    mag_sum += e_mag * e_mag;
    yaw += truth.input.gyro_z_radps[k] * 0.025;
  }
  for (std::size_t i = 0; i < result.keyframe_time_s.size(); ++i) {
    const auto k = static_cast<std::size_t>(std::lround(result.keyframe_time_s[i] / 0.025));
    const double e = result.gyro_bias_radps[i] - truth.bias_radps[k];
    bias_sum += e * e;
  }
  const double n = static_cast<double>(truth.yaw_rad.size());
  const double gyro_rmse = std::sqrt(gyro_sum / n) / kDeg;
  const double mag_rmse = std::sqrt(mag_sum / n) / kDeg;
  const double bias_rmse = std::sqrt(bias_sum / result.keyframe_time_s.size());
  std::cout << "[ metric ] yaw RMSE " << rmse << " deg (gyro alone " << gyro_rmse
            << ", magnetometer alone " << mag_rmse << "), gyro bias RMSE " << bias_rmse
            << " rad/s\n";
  EXPECT_LT(rmse, 0.5);
  EXPECT_LT(rmse, 0.2 * mag_rmse);
  EXPECT_LT(rmse, 0.05 * gyro_rmse);
  EXPECT_LT(bias_rmse, 1e-3);
  EXPECT_EQ(result.mag_factors, result.keyframe_time_s.size());
}

TEST(SmoothYaw, RejectsBadInput) {
  Truth truth = MakeDrive(2);
  YawSmootherOptions options;
  options.mag_heading_noise_density_rad_per_sqrt_hz = 0.0;
  EXPECT_THROW(SmoothYaw(truth.input, options), Error);
  options = YawSmootherOptions{};
  truth.input.gyro_z_radps.pop_back();
  EXPECT_THROW(SmoothYaw(truth.input, options), Error);
}

}  // namespace
}  // namespace nav::solvers
