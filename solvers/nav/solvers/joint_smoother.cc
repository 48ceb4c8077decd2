#include "nav/solvers/joint_smoother.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <memory>

#include <ceres/problem.h>

#include "nav/core/error.h"
#include "nav/solvers/accel_bias_factors.h"
#include "nav/solvers/angle.h"
#include "nav/solvers/joint_smoother_factors.h"
#include "nav/solvers/priors.h"
#include "nav/solvers/yaw_smoother_factors.h"

namespace nav::solvers {
namespace {

void CheckInput(const JointSmootherInput& input, const JointSmootherOptions& options) {
  const std::size_t n = input.time_s.size();
  if (n < 2) throw Error("joint smoother needs at least 2 IMU samples");
  if (input.gyro_z_radps.size() != n || input.forward_accel_mps2.size() != n ||
      input.mag_yaw_enu_rad.size() != n ||
      (!input.stationary.empty() && input.stationary.size() != n)) {
    throw Error("joint smoother: the IMU series differ in length");
  }
  for (std::size_t k = 1; k < n; ++k) {
    if (!(input.time_s[k] > input.time_s[k - 1])) {
      throw Error("joint smoother: IMU times must increase (sample " + std::to_string(k) + ")");
    }
  }
  if (options.keyframe_stride < 1) throw Error("keyframe stride must be at least 1");
  RequirePositive(options.motion_noise_density_m_per_sqrt_s, "motion model noise density");
  RequirePositive(options.gyro_bias_prior_sigma_radps, "gyro bias prior sigma");
  RequirePositive(options.accel_bias_prior_sigma_mps2, "accel bias prior sigma");
  RequirePositive(options.gps_sigma_m, "GPS sigma");
  RequirePositive(options.zero_speed_sigma_mps, "zero-speed sigma");
}

bool InOutage(double time_s, const JointSmootherOptions& options) {
  if (options.gps_mode != GpsMode::kOutages) return false;
  return std::any_of(options.outages.begin(), options.outages.end(),
                     [&](const TimeWindow& w) { return time_s >= w.start_s && time_s <= w.end_s; });
}

// Index i of the keyframe interval [t_i, t_{i+1}) holding t, or npos outside.
std::size_t IntervalOf(const std::vector<double>& times, double t) {
  const auto it = std::upper_bound(times.begin(), times.end(), t);
  if (it == times.begin() || it == times.end()) return std::string::npos;
  return static_cast<std::size_t>(it - times.begin()) - 1;
}

}  // namespace

JointSmootherResult SmoothDrive(const JointSmootherInput& input,
                                const JointSmootherOptions& options) {
  CheckInput(input, options);
  const double mag_sigma =
      SampleSigma(options.mag_heading_noise_density_rad_per_sqrt_hz, options.mag_sample_interval_s,
                  "magnetic heading noise density");
  const std::size_t n = input.time_s.size();
  std::vector<std::size_t> keyframes;
  for (std::size_t k = 0; k < n; k += static_cast<std::size_t>(options.keyframe_stride)) {
    keyframes.push_back(k);
  }
  if (keyframes.back() != n - 1) keyframes.push_back(n - 1);
  const std::size_t count = keyframes.size();

  JointSmootherResult result;
  for (std::size_t index : keyframes) result.keyframe_time_s.push_back(input.time_s[index]);
  result.position_enu_m.assign(count, Eigen::Vector2d::Zero());
  result.yaw_enu_rad.assign(count, 0.0);
  result.speed_mps.assign(count, 0.0);
  result.gyro_bias_radps.assign(count, 0.0);
  result.accel_bias_mps2.assign(count, 0.0);
  result.heading_offset_rad = NormalizeAngle(options.heading_offset_initial_rad);

  // GPS fixes used (mode, outages), at their true times.
  std::vector<PlanarGpsFix> used;
  if (options.gps_mode != GpsMode::kNone) {
    for (PlanarGpsFix fix : input.gps) {
      fix.time_s -= options.gps_latency_s;
      if (!fix.enu_m.allFinite() || InOutage(fix.time_s, options)) continue;
      if (!(fix.hdop > 0.0) || !std::isfinite(fix.hdop)) fix.hdop = 1.0;
      used.push_back(fix);
    }
  }
  std::sort(used.begin(), used.end(),
            [](const PlanarGpsFix& a, const PlanarGpsFix& b) { return a.time_s < b.time_s; });

  // Preintegration per interval: G_i = sum w dt, S_i = sum a dt.
  std::vector<double> rate_sum(count, 0.0), accel_sum(count, 0.0), interval(count, 0.0);
  for (std::size_t i = 0; i + 1 < count; ++i) {
    for (std::size_t k = keyframes[i]; k < keyframes[i + 1]; ++k) {
      const double dt = input.time_s[k + 1] - input.time_s[k];
      rate_sum[i] += input.gyro_z_radps[k] * dt;
      accel_sum[i] += input.forward_accel_mps2[k] * dt;
    }
    interval[i] = result.keyframe_time_s[i + 1] - result.keyframe_time_s[i];
  }

  // Initial guess: yaw from the magnetometer (else the gyro), speed from consecutive GPS fixes
  // (else the accelerometer, clamped at zero), position from GPS where it is close in time,
  // dead-reckoned elsewhere.
  std::vector<double> gps_times;
  for (const auto& fix : used) gps_times.push_back(fix.time_s);
  auto stationary_at = [&](std::size_t i) {
    return !input.stationary.empty() && input.stationary[keyframes[i]];
  };
  for (std::size_t i = 0; i < count; ++i) {
    const double t = result.keyframe_time_s[i];
    const double mag = input.mag_yaw_enu_rad[keyframes[i]];
    if (std::isfinite(mag)) {
      result.yaw_enu_rad[i] = NormalizeAngle(mag + result.heading_offset_rad);
    } else if (i > 0) {
      result.yaw_enu_rad[i] = NormalizeAngle(result.yaw_enu_rad[i - 1] + rate_sum[i - 1]);
    }
    const std::size_t g = IntervalOf(gps_times, t);
    const bool gps_near = g != std::string::npos && gps_times[g + 1] - gps_times[g] < 3.0;
    if (gps_near) {
      const double w = (t - gps_times[g]) / (gps_times[g + 1] - gps_times[g]);
      result.position_enu_m[i] = (1.0 - w) * used[g].enu_m + w * used[g + 1].enu_m;
      result.speed_mps[i] =
          (used[g + 1].enu_m - used[g].enu_m).norm() / (gps_times[g + 1] - gps_times[g]);
    } else if (i > 0) {
      result.speed_mps[i] = std::max(result.speed_mps[i - 1] + accel_sum[i - 1], 0.0);
      const double yaw = result.yaw_enu_rad[i - 1];
      result.position_enu_m[i] =
          result.position_enu_m[i - 1] +
          interval[i - 1] * result.speed_mps[i - 1] * Eigen::Vector2d(std::cos(yaw), std::sin(yaw));
    } else if (!used.empty()) {
      result.position_enu_m[0] = used.front().enu_m;
    }
    if (stationary_at(i)) result.speed_mps[i] = 0.0;
  }

  ceres::Problem problem;
  const std::unique_ptr<ceres::LossFunction> mag_loss(MakeLoss(options.mag_loss));
  const std::unique_ptr<ceres::LossFunction> gps_loss(MakeLoss(options.gps_loss));
  auto shared = [](ceres::LossFunction* loss) -> ceres::LossFunction* {
    return loss ? new ceres::ScaledLoss(loss, 1.0, ceres::DO_NOT_TAKE_OWNERSHIP) : nullptr;
  };
  for (std::size_t i = 0; i + 1 < count; ++i) {
    const double t = interval[i];
    problem.AddResidualBlock(
        PlanarMotionResidual::Create(
            t, RandomWalkSigma(options.motion_noise_density_m_per_sqrt_s, t, "motion noise")),
        nullptr, result.position_enu_m[i].data(), result.position_enu_m[i + 1].data(),
        &result.yaw_enu_rad[i], &result.yaw_enu_rad[i + 1], &result.speed_mps[i],
        &result.speed_mps[i + 1]);
    problem.AddResidualBlock(
        GyroYawResidual::Create(
            rate_sum[i], t,
            RandomWalkSigma(options.gyro_noise_density_radps_per_sqrt_hz, t, "gyro noise")),
        nullptr, &result.yaw_enu_rad[i], &result.yaw_enu_rad[i + 1], &result.gyro_bias_radps[i]);
    problem.AddResidualBlock(
        SpeedProcessResidual::Create(
            accel_sum[i], t,
            RandomWalkSigma(options.accel_noise_density_mps2_per_sqrt_hz, t, "accel noise")),
        nullptr, &result.speed_mps[i], &result.speed_mps[i + 1], &result.accel_bias_mps2[i]);
    problem.AddResidualBlock(GyroBiasWalkResidual::Create(RandomWalkSigma(
                                 options.gyro_bias_walk_radps2_per_sqrt_hz, t, "gyro bias walk")),
                             nullptr, &result.gyro_bias_radps[i], &result.gyro_bias_radps[i + 1]);
    problem.AddResidualBlock(BiasRandomWalkResidual::Create(RandomWalkSigma(
                                 options.accel_bias_walk_mps3_per_sqrt_hz, t, "accel bias walk")),
                             nullptr, &result.accel_bias_mps2[i], &result.accel_bias_mps2[i + 1]);
  }
  for (std::size_t i = 0; i < count; ++i) {
    const double mag = input.mag_yaw_enu_rad[keyframes[i]];
    if (std::isfinite(mag)) {
      problem.AddResidualBlock(MagHeadingOffsetResidual::Create(mag, mag_sigma),
                               shared(mag_loss.get()), &result.yaw_enu_rad[i],
                               &result.heading_offset_rad);
      ++result.mag_factors;
    }
    if (stationary_at(i)) {
      problem.AddResidualBlock(ZeroSpeedResidual::Create(options.zero_speed_sigma_mps), nullptr,
                               &result.speed_mps[i]);
    }
  }
  for (const auto& fix : used) {
    const std::size_t i = IntervalOf(result.keyframe_time_s, fix.time_s);
    if (i == std::string::npos) continue;
    const double w = (fix.time_s - result.keyframe_time_s[i]) / interval[i];
    problem.AddResidualBlock(
        GpsPositionResidual::Create(w, fix.enu_m, options.gps_sigma_m * fix.hdop),
        shared(gps_loss.get()), result.position_enu_m[i].data(),
        result.position_enu_m[i + 1].data());
    ++result.gps_factors;
  }
  problem.AddResidualBlock(GaussianPriorResidual<1>::Create(
                               Eigen::Matrix<double, 1, 1>(0.0),
                               Eigen::Matrix<double, 1, 1>(options.gyro_bias_prior_sigma_radps)),
                           nullptr, &result.gyro_bias_radps[0]);
  problem.AddResidualBlock(GaussianPriorResidual<1>::Create(
                               Eigen::Matrix<double, 1, 1>(0.0),
                               Eigen::Matrix<double, 1, 1>(options.accel_bias_prior_sigma_mps2)),
                           nullptr, &result.accel_bias_mps2[0]);
  for (std::size_t i = 0; i < count; ++i) {
    problem.SetManifold(&result.yaw_enu_rad[i], AngleManifold::Create());
  }
  if (result.mag_factors > 0) {
    problem.SetManifold(&result.heading_offset_rad, AngleManifold::Create());
  }
  if (result.gps_factors == 0) {
    // Without GPS the position origin and the heading offset are not observable: hold them.
    problem.SetParameterBlockConstant(result.position_enu_m[0].data());
    if (result.mag_factors > 0) problem.SetParameterBlockConstant(&result.heading_offset_rad);
  }
  if (result.mag_factors == 0 && result.gps_factors == 0) {
    problem.SetParameterBlockConstant(&result.yaw_enu_rad[0]);
  }
  ceres::Solve(MakeSolverOptions(options.solver), &problem, &result.summary);
  if (!result.summary.IsSolutionUsable()) {
    throw Error("joint smoother failed: " + result.summary.message);
  }
  return result;
}

Eigen::Vector2d JointSmootherResult::PositionAt(double time_s) const {
  if (keyframe_time_s.empty())
    return Eigen::Vector2d::Constant(std::numeric_limits<double>::quiet_NaN());
  const std::size_t i = IntervalOf(keyframe_time_s, time_s);
  if (i == std::string::npos) {
    return time_s < keyframe_time_s.front() ? position_enu_m.front() : position_enu_m.back();
  }
  const double w = (time_s - keyframe_time_s[i]) / (keyframe_time_s[i + 1] - keyframe_time_s[i]);
  return (1.0 - w) * position_enu_m[i] + w * position_enu_m[i + 1];
}

double JointSmootherResult::YawAt(double time_s) const {
  if (keyframe_time_s.empty()) return std::numeric_limits<double>::quiet_NaN();
  const std::size_t i = IntervalOf(keyframe_time_s, time_s);
  if (i == std::string::npos) {
    return time_s < keyframe_time_s.front() ? yaw_enu_rad.front() : yaw_enu_rad.back();
  }
  const double w = (time_s - keyframe_time_s[i]) / (keyframe_time_s[i + 1] - keyframe_time_s[i]);
  return NormalizeAngle(yaw_enu_rad[i] + w * NormalizeAngle(yaw_enu_rad[i + 1] - yaw_enu_rad[i]));
}

}  // namespace nav::solvers
