// Cost functors of the magnetometer calibration (mag_calibration.h has the model).
#pragma once

#include <cmath>
#include <utility>
#include <vector>

#include <ceres/autodiff_cost_function.h>
#include <Eigen/Core>

#include "nav/solvers/robust_residual.h"

namespace nav::solvers {

// Number of soft-iron shape parameters: 2D (a, l21); 3D (a1, a2, l21, l31, l32).
template <int kDim>
constexpr int kMagShapeSize = kDim == 2 ? 2 : 5;

// W = L L^T from the shape parameters (det W = 1, W SPD for every parameter value).
template <typename T, int kDim>
Eigen::Matrix<T, kDim, kDim> SoftIronFromShape(const T* shape) {
  using std::exp;
  Eigen::Matrix<T, kDim, kDim> lower = Eigen::Matrix<T, kDim, kDim>::Zero();
  if constexpr (kDim == 2) {
    lower(0, 0) = exp(shape[0]);
    lower(1, 1) = exp(-shape[0]);
    lower(1, 0) = shape[1];
  } else {
    lower(0, 0) = exp(shape[0]);
    lower(1, 1) = exp(shape[1]);
    lower(2, 2) = exp(-shape[0] - shape[1]);
    lower(1, 0) = shape[2];
    lower(2, 0) = shape[3];
    lower(2, 1) = shape[4];
  }
  return lower * lower.transpose();
}

// Geometric distance of magnetometer samples to the calibrated circle/sphere, one residual per
// sample, many samples per block (speed: W is formed once per block).
//   u   = W (m - c)                       calibrated field [T]
//   d   = (|u| - F) |u| / |W u|            first-order distance of m to the curve [T]
//   r   = robustify(d / sigma)             dimensionless, sigma = per-sample noise [T]
// Parameter blocks: centre c (kDim) [T], shape (kMagShapeSize) [-], field F (1) [T].
template <int kDim>
struct MagDistanceResidual {
  template <typename T>
  bool operator()(const T* centre, const T* shape, const T* field, T* residual) const {
    using std::sqrt;
    const Eigen::Matrix<T, kDim, kDim> soft_iron = SoftIronFromShape<T, kDim>(shape);
    const Eigen::Map<const Eigen::Matrix<T, kDim, 1>> c(centre);
    const int count = static_cast<int>(samples.size() / kDim);
    for (int i = 0; i < count; ++i) {
      const Eigen::Matrix<T, kDim, 1> m =
          Eigen::Map<const Eigen::Matrix<double, kDim, 1>>(&samples[kDim * i]).template cast<T>();
      const Eigen::Matrix<T, kDim, 1> u = soft_iron * (m - c);
      const T u_norm = sqrt(u.squaredNorm());
      const T gradient_norm = sqrt((soft_iron * u).squaredNorm());
      const T distance = (u_norm - field[0]) * u_norm / gradient_norm;
      residual[i] = RobustifyResidual(distance / T(sigma_tesla), loss, loss_scale);
    }
    return true;
  }

  // `samples` holds kDim values per sample; sigma_tesla > 0 (checked by the caller).
  static ceres::CostFunction* Create(std::vector<double> samples, double sigma_tesla,
                                     RobustKind loss, double loss_scale) {
    const int count = static_cast<int>(samples.size() / kDim);
    return new ceres::AutoDiffCostFunction<MagDistanceResidual, ceres::DYNAMIC, kDim,
                                           kMagShapeSize<kDim>, 1>(
        new MagDistanceResidual{std::move(samples), sigma_tesla, loss, loss_scale}, count);
  }

  std::vector<double> samples;
  double sigma_tesla;
  RobustKind loss;
  double loss_scale;
};

}  // namespace nav::solvers
