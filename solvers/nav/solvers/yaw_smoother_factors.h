// Cost functors of the yaw smoother (yaw_smoother.h has the model).
#pragma once

#include <ceres/autodiff_cost_function.h>

#include "nav/solvers/angle.h"

namespace nav::solvers {

// r = wrap(psi1 - psi0 - (G - b T)) / sigma   [dimensionless]
//   psi0, psi1 yaw [rad]; b gyro bias [rad/s]; G = sum w dt [rad]; T [s]; sigma [rad].
struct GyroYawResidual {
  template <typename T>
  bool operator()(const T* yaw0, const T* yaw1, const T* bias, T* residual) const {
    residual[0] = NormalizeAngle(yaw1[0] - yaw0[0] - (T(rate_sum_rad) - bias[0] * T(interval_s))) /
                  T(sigma_rad);
    return true;
  }
  static ceres::CostFunction* Create(double rate_sum_rad, double interval_s, double sigma_rad) {
    return new ceres::AutoDiffCostFunction<GyroYawResidual, 1, 1, 1, 1>(
        new GyroYawResidual{rate_sum_rad, interval_s, sigma_rad});
  }
  double rate_sum_rad;
  double interval_s;
  double sigma_rad;
};

// The gyro yaw increment with a gyro z scale-factor error s (reading = (1 + s) true + bias):
//   r = wrap(psi_1 - psi_0 - (G - b T) / (1 + s)) / sigma   dimensionless; G [rad], b [rad/s],
//   T [s], s [-], sigma [rad].
struct GyroYawScaledResidual {
  template <typename T>
  bool operator()(const T* yaw0, const T* yaw1, const T* bias, const T* scale, T* residual) const {
    residual[0] =
        NormalizeAngle(yaw1[0] - yaw0[0] -
                       (T(rate_sum_rad) - bias[0] * T(interval_s)) / (T(1.0) + scale[0])) /
        T(sigma_rad);
    return true;
  }
  static ceres::CostFunction* Create(double rate_sum_rad, double interval_s, double sigma_rad) {
    return new ceres::AutoDiffCostFunction<GyroYawScaledResidual, 1, 1, 1, 1, 1>(
        new GyroYawScaledResidual{rate_sum_rad, interval_s, sigma_rad});
  }
  double rate_sum_rad;
  double interval_s;
  double sigma_rad;
};

// r = wrap(psi - (psi_mag + offset)) / sigma   [dimensionless]; angles [rad], sigma [rad].
struct MagHeadingResidual {
  template <typename T>
  bool operator()(const T* yaw, T* residual) const {
    residual[0] = NormalizeAngle(yaw[0] - T(mag_yaw_rad + offset_rad)) / T(sigma_rad);
    return true;
  }
  static ceres::CostFunction* Create(double mag_yaw_rad, double offset_rad, double sigma_rad) {
    return new ceres::AutoDiffCostFunction<MagHeadingResidual, 1, 1>(
        new MagHeadingResidual{mag_yaw_rad, offset_rad, sigma_rad});
  }
  double mag_yaw_rad;
  double offset_rad;
  double sigma_rad;
};

}  // namespace nav::solvers
