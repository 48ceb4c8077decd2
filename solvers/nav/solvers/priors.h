// Gaussian priors on parameter blocks, for parameters the data may not determine.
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

}  // namespace nav::solvers
