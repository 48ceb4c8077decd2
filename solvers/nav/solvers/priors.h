// Gaussian priors on parameter blocks, for parameters the data may not determine, and the random
// walk between consecutive values of a slowly varying one.
#pragma once

#include <ceres/autodiff_cost_function.h>

#include <Eigen/Core>

namespace nav::solvers {

// Residual r_i = (x_i - mean_i) / sigma_i, dimensionless; sigma_i in x's unit, > 0 (the caller
// checks with RequirePositive).
template <int kSize>
struct GaussianPriorResidual {
  template <typename T>
  bool operator()(const T* x, T* residual) const {
    for (int i = 0; i < kSize; ++i) residual[i] = (x[i] - T(mean(i))) / T(sigma(i));
    return true;
  }

  static ceres::CostFunction* Create(const Eigen::Matrix<double, kSize, 1>& mean,
                                     const Eigen::Matrix<double, kSize, 1>& sigma) {
    return new ceres::AutoDiffCostFunction<GaussianPriorResidual, kSize, kSize>(
        new GaussianPriorResidual{mean, sigma});
  }

  Eigen::Matrix<double, kSize, 1> mean;
  Eigen::Matrix<double, kSize, 1> sigma;
};

// Random walk of a scalar bias between consecutive states: r = (b1 - b0) / sigma, dimensionless;
// sigma = q sqrt(T) in b's unit (q the walk's density, T the interval: RandomWalkSigma), e.g.
// [rad/s] for a gyro bias, [m/s^2] for an accelerometer bias.
struct BiasWalkResidual {
  template <typename T>
  bool operator()(const T* b0, const T* b1, T* residual) const {
    residual[0] = (b1[0] - b0[0]) / T(sigma);
    return true;
  }
  static ceres::CostFunction* Create(double sigma) {
    return new ceres::AutoDiffCostFunction<BiasWalkResidual, 1, 1, 1>(new BiasWalkResidual{sigma});
  }
  double sigma;
};

}  // namespace nav::solvers
