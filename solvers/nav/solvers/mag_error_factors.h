// Factors of the magnetometer heading error model (mag_error_model.h;
// docs/solvers/mag-error-model.md): the Gauss-Markov disturbance d_i [rad] per keyframe and the
// magnetic heading factor that carries it.
#pragma once

#include <cmath>

#include <ceres/autodiff_cost_function.h>

#include "nav/solvers/angle.h"
#include "nav/solvers/joint_smoother_factors.h"

namespace nav::solvers {

// First-order Gauss-Markov process between consecutive disturbance states dt apart:
//   d_{i+1} = phi d_i + n,  phi = exp(-dt / tau),  n ~ N(0, q),  q = sigma_d^2 (1 - phi^2)
// (the exact discretisation of dd/dt = -d / tau + w with stationary sigma_d), so
//   r = (d_{i+1} - phi d_i) / sqrt(q)   dimensionless; d [rad], sigma_d [rad], tau, dt [s].
// sqrt(q) is GpsBiasProcessResidual::Sigma's (1 - phi^2 = -expm1(-2 dt / tau)).
struct MagDisturbanceProcessResidual {
  template <typename T>
  bool operator()(const T* d0, const T* d1, T* residual) const {
    residual[0] = (d1[0] - T(phi) * d0[0]) / T(sigma_rad);
    return true;
  }
  static double Sigma(double dt_s, double sigma_d_rad, double tau_s) {
    return GpsBiasProcessResidual::Sigma(dt_s, sigma_d_rad, tau_s);
  }
  // dt > 0, sigma_d > 0, tau > 0 (the caller checks).
  static ceres::CostFunction* Create(double dt_s, double sigma_d_rad, double tau_s) {
    return new ceres::AutoDiffCostFunction<MagDisturbanceProcessResidual, 1, 1, 1>(
        new MagDisturbanceProcessResidual{std::exp(-dt_s / tau_s),
                                          Sigma(dt_s, sigma_d_rad, tau_s)});
  }
  double phi;
  double sigma_rad;  // sqrt(q)
};

// The yaw smoother's magnetic heading with its disturbance:
//   r = wrap(psi - (psi_mag + offset) - d) / sigma_w   dimensionless; angles [rad].
struct MagHeadingDisturbedResidual {
  template <typename T>
  bool operator()(const T* yaw, const T* disturbance, T* residual) const {
    residual[0] =
        NormalizeAngle(yaw[0] - T(mag_yaw_rad + offset_rad) - disturbance[0]) / T(sigma_rad);
    return true;
  }
  static ceres::CostFunction* Create(double mag_yaw_rad, double offset_rad, double sigma_rad) {
    return new ceres::AutoDiffCostFunction<MagHeadingDisturbedResidual, 1, 1, 1>(
        new MagHeadingDisturbedResidual{mag_yaw_rad, offset_rad, sigma_rad});
  }
  double mag_yaw_rad;
  double offset_rad;
  double sigma_rad;
};

}  // namespace nav::solvers
