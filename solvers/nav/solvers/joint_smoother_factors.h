// Cost functors of the joint planar smoother (joint_smoother.h has the model).
#pragma once

#include <cmath>

#include <ceres/autodiff_cost_function.h>
#include <Eigen/Core>

#include "nav/solvers/angle.h"

namespace nav::solvers {

// Non-holonomic planar motion between keyframes (the car moves along its heading):
//   psi_m = psi0 + wrap(psi1 - psi0) / 2,   vbar = (v0 + v1) / 2
//   r = (p1 - p0 - T vbar (cos psi_m, sin psi_m)) / sigma      [2, dimensionless]
// p [m] ENU, psi [rad] ENU yaw, v [m/s] forward speed, T [s], sigma [m] = q_p sqrt(T) with q_p
// the model-error density [m/sqrt(s)] (side slip, midpoint integration, lever arm).
struct PlanarMotionResidual {
  template <typename T>
  bool operator()(const T* p0, const T* p1, const T* yaw0, const T* yaw1, const T* v0, const T* v1,
                  T* residual) const {
    using std::cos;
    using std::sin;
    const T yaw_mid = yaw0[0] + NormalizeAngle(yaw1[0] - yaw0[0]) / T(2.0);
    const T distance = T(interval_s) * (v0[0] + v1[0]) / T(2.0);
    residual[0] = (p1[0] - p0[0] - distance * cos(yaw_mid)) / T(sigma_m);
    residual[1] = (p1[1] - p0[1] - distance * sin(yaw_mid)) / T(sigma_m);
    return true;
  }
  static ceres::CostFunction* Create(double interval_s, double sigma_m) {
    return new ceres::AutoDiffCostFunction<PlanarMotionResidual, 2, 2, 2, 1, 1, 1, 1>(
        new PlanarMotionResidual{interval_s, sigma_m});
  }
  double interval_s;
  double sigma_m;
};

// GPS position at a fraction w of a keyframe interval:
//   r = ((1 - w) p0 + w p1 - z) / (sigma HDOP)      [2, dimensionless]; z, p [m] ENU.
struct GpsPositionResidual {
  template <typename T>
  bool operator()(const T* p0, const T* p1, T* residual) const {
    for (int i = 0; i < 2; ++i) {
      residual[i] = (T(1.0 - weight) * p0[i] + T(weight) * p1[i] - T(fix_enu_m(i))) / T(sigma_m);
    }
    return true;
  }
  static ceres::CostFunction* Create(double weight, const Eigen::Vector2d& fix_enu_m,
                                     double sigma_m) {
    return new ceres::AutoDiffCostFunction<GpsPositionResidual, 2, 2, 2>(
        new GpsPositionResidual{weight, fix_enu_m, sigma_m});
  }
  double weight;
  Eigen::Vector2d fix_enu_m;
  double sigma_m;
};

// Magnetic heading with an estimated offset (declination + mounting yaw):
//   r = wrap(psi - (psi_mag + offset)) / sigma     [dimensionless]; angles [rad].
struct MagHeadingOffsetResidual {
  template <typename T>
  bool operator()(const T* yaw, const T* offset, T* residual) const {
    residual[0] = NormalizeAngle(yaw[0] - T(mag_yaw_rad) - offset[0]) / T(sigma_rad);
    return true;
  }
  static ceres::CostFunction* Create(double mag_yaw_rad, double sigma_rad) {
    return new ceres::AutoDiffCostFunction<MagHeadingOffsetResidual, 1, 1, 1>(
        new MagHeadingOffsetResidual{mag_yaw_rad, sigma_rad});
  }
  double mag_yaw_rad;
  double sigma_rad;
};

}  // namespace nav::solvers
