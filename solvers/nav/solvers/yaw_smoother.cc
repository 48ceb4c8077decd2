#include "nav/solvers/yaw_smoother.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <memory>

#include <ceres/problem.h>

#include "nav/core/error.h"
#include "nav/core/frames.h"
#include "nav/solvers/initial_yaw.h"
#include "nav/solvers/mag_error_factors.h"
#include "nav/solvers/priors.h"
#include "nav/solvers/yaw_smoother_factors.h"

namespace nav::solvers {
namespace {

void CheckInput(const YawSmootherInput& input, const YawSmootherOptions& options) {
  const std::size_t n = input.time_s.size();
  if (n < 2) throw Error("yaw smoother needs at least 2 IMU samples");
  if (input.gyro_z_radps.size() != n || input.mag_yaw_enu_rad.size() != n) {
    throw Error("yaw smoother: time, gyro and magnetic yaw series differ in length (" +
                std::to_string(n) + ", " + std::to_string(input.gyro_z_radps.size()) + ", " +
                std::to_string(input.mag_yaw_enu_rad.size()) + ")");
  }
  for (std::size_t k = 1; k < n; ++k) {
    if (!(input.time_s[k] > input.time_s[k - 1])) {
      throw Error("yaw smoother: IMU times must increase (sample " + std::to_string(k) + ")");
    }
  }
  if (options.keyframe_stride < 1) throw Error("keyframe stride must be at least 1");
  RequirePositive(options.gyro_noise_density_radps_per_sqrt_hz, "gyro noise density");
  RequirePositive(options.gyro_bias_walk_radps2_per_sqrt_hz, "gyro bias random walk density");
  RequirePositive(options.gyro_bias_prior_sigma_radps, "gyro bias prior sigma");
  RequirePositive(options.gyro_scale_prior_sigma, "gyro scale prior sigma");
  CheckMagErrorModel(options.mag_error);
}

}  // namespace

YawSmootherResult SmoothYaw(const YawSmootherInput& input, const YawSmootherOptions& options) {
  CheckInput(input, options);
  const double mag_sigma =
      MagFactorSigma(options.mag_error, options.mag_heading_noise_density_rad_per_sqrt_hz,
                     options.mag_sample_interval_s);
  const std::size_t n = input.time_s.size();
  std::vector<std::size_t> keyframes;
  for (std::size_t k = 0; k < n; k += static_cast<std::size_t>(options.keyframe_stride)) {
    keyframes.push_back(k);
  }
  if (keyframes.back() != n - 1) keyframes.push_back(n - 1);

  YawSmootherResult result;
  for (std::size_t index : keyframes) result.keyframe_time_s.push_back(input.time_s[index]);
  const std::size_t count = keyframes.size();
  result.yaw_enu_rad.assign(count, 0.0);
  result.gyro_bias_radps.assign(count, 0.0);

  // Preintegration G_i = sum w_k dt_k over each interval T_i, and the initial guess: a
  // complementary filter of the gyro and the magnetic yaw (InitialYawGuess: an absolute reference
  // a few degrees off, so no gyro-drift-sized error puts a state on the wrong 2 pi branch, nor a
  // magnetic disturbance burst a 2 pi winding into the guess).
  std::vector<double> rate_sum(count - 1, 0.0), interval(count - 1, 0.0), mag_at(count);
  for (std::size_t i = 0; i + 1 < count; ++i) {
    for (std::size_t k = keyframes[i]; k < keyframes[i + 1]; ++k) {
      rate_sum[i] += input.gyro_z_radps[k] * (input.time_s[k + 1] - input.time_s[k]);
    }
    interval[i] = result.keyframe_time_s[i + 1] - result.keyframe_time_s[i];
  }
  for (std::size_t i = 0; i < count; ++i) mag_at[i] = input.mag_yaw_enu_rad[keyframes[i]];
  result.yaw_enu_rad = InitialYawGuess(mag_at, rate_sum, interval, options.heading_offset_rad);

  ceres::Problem problem;
  const std::unique_ptr<ceres::LossFunction> mag_loss(MakeLoss(options.mag_loss));
  result.gyro_scale = options.gyro_scale_initial;
  for (std::size_t i = 0; i + 1 < count; ++i) {
    problem.AddResidualBlock(
        GyroYawScaledResidual::Create(rate_sum[i], interval[i],
                                      RandomWalkSigma(options.gyro_noise_density_radps_per_sqrt_hz,
                                                      interval[i], "gyro noise")),
        nullptr, &result.yaw_enu_rad[i], &result.yaw_enu_rad[i + 1], &result.gyro_bias_radps[i],
        &result.gyro_scale);
    problem.AddResidualBlock(
        BiasWalkResidual::Create(RandomWalkSigma(options.gyro_bias_walk_radps2_per_sqrt_hz,
                                                 interval[i], "gyro bias walk")),
        nullptr, &result.gyro_bias_radps[i], &result.gyro_bias_radps[i + 1]);
  }
  if (options.mag_error.On()) result.mag_disturbance_rad.assign(count, 0.0);
  for (std::size_t i = 0; i < count; ++i) {
    if (options.mag_error.On()) {
      AddMagDisturbanceFactor(problem, result.keyframe_time_s, options.mag_error, i,
                              &result.mag_disturbance_rad);
    }
    const double mag_yaw = input.mag_yaw_enu_rad[keyframes[i]];
    if (!std::isfinite(mag_yaw)) continue;
    ceres::LossFunction* loss =
        mag_loss ? new ceres::ScaledLoss(mag_loss.get(), 1.0, ceres::DO_NOT_TAKE_OWNERSHIP)
                 : nullptr;
    if (options.mag_error.On()) {
      problem.AddResidualBlock(
          MagHeadingDisturbedResidual::Create(mag_yaw, options.heading_offset_rad, mag_sigma), loss,
          &result.yaw_enu_rad[i], &result.mag_disturbance_rad[i]);
    } else {
      problem.AddResidualBlock(
          MagHeadingResidual::Create(mag_yaw, options.heading_offset_rad, mag_sigma), loss,
          &result.yaw_enu_rad[i]);
    }
    ++result.mag_factors;
  }
  if (options.estimate_gyro_scale && result.mag_factors > 0) {
    problem.AddResidualBlock(GaussianPriorResidual<1>::Create(
                                 Eigen::Matrix<double, 1, 1>(options.gyro_scale_initial),
                                 Eigen::Matrix<double, 1, 1>(options.gyro_scale_prior_sigma)),
                             nullptr, &result.gyro_scale);
  } else if (problem.HasParameterBlock(&result.gyro_scale)) {
    problem.SetParameterBlockConstant(&result.gyro_scale);
  }
  problem.AddResidualBlock(GaussianPriorResidual<1>::Create(
                               Eigen::Matrix<double, 1, 1>(0.0),
                               Eigen::Matrix<double, 1, 1>(options.gyro_bias_prior_sigma_radps)),
                           nullptr, &result.gyro_bias_radps[0]);
  for (std::size_t i = 0; i < count; ++i) {
    problem.SetManifold(&result.yaw_enu_rad[i], AngleManifold::Create());
  }
  if (result.mag_factors == 0) {
    // Without a heading reference the yaw is known up to a constant: hold the first one.
    problem.SetParameterBlockConstant(&result.yaw_enu_rad[0]);
  }
  ceres::Solve(MakeSolverOptions(options.solver), &problem, &result.summary);
  if (!result.summary.IsSolutionUsable()) {
    throw Error("yaw smoother failed: " + result.summary.message);
  }
  result.mag_heading_residual_rad.assign(count, std::numeric_limits<double>::quiet_NaN());
  for (std::size_t i = 0; i < count; ++i) {
    const double mag_yaw = input.mag_yaw_enu_rad[keyframes[i]];
    if (std::isfinite(mag_yaw)) {
      result.mag_heading_residual_rad[i] =
          NormalizeAngle(result.yaw_enu_rad[i] - mag_yaw - options.heading_offset_rad);
    }
  }
  return result;
}

double YawSmootherResult::YawAt(double time_s) const {
  if (keyframe_time_s.empty()) return std::numeric_limits<double>::quiet_NaN();
  const auto it = std::upper_bound(keyframe_time_s.begin(), keyframe_time_s.end(), time_s);
  if (it == keyframe_time_s.begin()) return yaw_enu_rad.front();
  if (it == keyframe_time_s.end()) return yaw_enu_rad.back();
  const std::size_t i = static_cast<std::size_t>(it - keyframe_time_s.begin()) - 1;
  const double w = (time_s - keyframe_time_s[i]) / (keyframe_time_s[i + 1] - keyframe_time_s[i]);
  return NormalizeAngle(yaw_enu_rad[i] + w * NormalizeAngle(yaw_enu_rad[i + 1] - yaw_enu_rad[i]));
}

}  // namespace nav::solvers
