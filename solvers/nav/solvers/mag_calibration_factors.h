// Cost functors of the magnetometer calibration (mag_calibration.h has the model).
#pragma once

#include <cmath>
#include <utility>
#include <vector>

#include <ceres/autodiff_cost_function.h>
#include <ceres/cost_function.h>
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

// d r~ / d r of RobustifyResidual (robust_residual.h), for analytic Jacobians:
//   none 1; huber 1 inside the scale k, k / |r~| outside;
//   cauchy f + (x / (1 + x) - log(1 + x)) / (x f), f = sqrt(log(1 + x) / x), x = r^2 / k^2
//   (1 - 3 x / 4 for tiny x).
inline double RobustifySlope(double r, RobustKind kind, double scale) {
  switch (kind) {
    case RobustKind::kNone:
      return 1.0;
    case RobustKind::kHuber: {
      const double magnitude = std::abs(r);
      return magnitude <= scale ? 1.0 : scale / std::sqrt(2.0 * scale * magnitude - scale * scale);
    }
    case RobustKind::kCauchy: {
      const double x = r * r / (scale * scale);
      if (x < 1e-8) return 1.0 - 0.75 * x;
      const double f = std::sqrt(std::log1p(x) / x);
      return f + (x / (1.0 + x) - std::log1p(x)) / (x * f);
    }
  }
  return 1.0;
}

// The same residuals as MagDistanceResidual with hand-derived Jacobians (the solver's cost: about
// ten times cheaper than automatic differentiation with 9 dual components per sample). With
// e = m - c, u = W e, q = W u, n_u = |u|, n_q = |q|, d = (n_u - F) n_u / n_q:
//   dd/dF = -n_u / n_q
//   dd/dc = -alpha q - beta W^2 q,               alpha = (2 n_u - F) / (n_u n_q),
//                                                beta = -(n_u - F) n_u / n_q^3
//   dd/dW = G = alpha u e^T + beta (q u^T + (W q) e^T)   (delta d = sum G_ij delta W_ij)
//   dd/dL = (G + G^T) L = H   (W = L L^T)
//   shape: 2D a: H00 L00 - H11 L11, l21: H10;
//          3D a1: H00 L00 - H22 L22, a2: H11 L11 - H22 L22, l21: H10, l31: H20, l32: H21
// then the chain rule through the robustifier: dr~/dd = RobustifySlope(d / sigma) / sigma.
template <int kDim>
class MagDistanceCost : public ceres::CostFunction {
 public:
  using Vector = Eigen::Matrix<double, kDim, 1>;
  using Matrix = Eigen::Matrix<double, kDim, kDim>;

  MagDistanceCost(std::vector<double> samples, double sigma_tesla, RobustKind loss,
                  double loss_scale)
      : samples_(std::move(samples)), sigma_(sigma_tesla), loss_(loss), loss_scale_(loss_scale) {
    set_num_residuals(static_cast<int>(samples_.size() / kDim));
    *mutable_parameter_block_sizes() = {kDim, kMagShapeSize<kDim>, 1};
  }

  bool Evaluate(double const* const* parameters, double* residuals,
                double** jacobians) const override {
    const Eigen::Map<const Vector> c(parameters[0]);
    const double* shape = parameters[1];
    const double field = parameters[2][0];
    const Matrix lower = LowerFromShape(shape);
    const Matrix w = lower * lower.transpose();
    const int count = num_residuals();
    const bool need = jacobians != nullptr;
    for (int i = 0; i < count; ++i) {
      const Vector e = Eigen::Map<const Vector>(&samples_[kDim * i]) - c;
      const Vector u = w * e;
      const Vector q = w * u;
      const double n_u = u.norm(), n_q = q.norm();
      const double d = (n_u - field) * n_u / n_q;
      const double r = d / sigma_;
      residuals[i] = RobustifyResidual(r, loss_, loss_scale_);
      if (!need) continue;
      const double slope = RobustifySlope(r, loss_, loss_scale_) / sigma_;
      const double alpha = (2.0 * n_u - field) / (n_u * n_q);
      const double beta = -(n_u - field) * n_u / (n_q * n_q * n_q);
      const Vector wq = w * q;
      if (jacobians[0] != nullptr) {
        Eigen::Map<Vector>(jacobians[0] + kDim * i) = slope * (-alpha * q - beta * (w * wq));
      }
      if (jacobians[1] != nullptr) {
        const Matrix g =
            alpha * u * e.transpose() + beta * (q * u.transpose() + wq * e.transpose());
        const Matrix h = (g + g.transpose()) * lower;
        double* row = jacobians[1] + kMagShapeSize<kDim> * i;
        if constexpr (kDim == 2) {
          row[0] = slope * (h(0, 0) * lower(0, 0) - h(1, 1) * lower(1, 1));
          row[1] = slope * h(1, 0);
        } else {
          row[0] = slope * (h(0, 0) * lower(0, 0) - h(2, 2) * lower(2, 2));
          row[1] = slope * (h(1, 1) * lower(1, 1) - h(2, 2) * lower(2, 2));
          row[2] = slope * h(1, 0);
          row[3] = slope * h(2, 0);
          row[4] = slope * h(2, 1);
        }
      }
      if (jacobians[2] != nullptr) jacobians[2][i] = slope * (-n_u / n_q);
    }
    return true;
  }

  // `samples` holds kDim values per sample; sigma_tesla > 0 (checked by the caller).
  static ceres::CostFunction* Create(std::vector<double> samples, double sigma_tesla,
                                     RobustKind loss, double loss_scale) {
    return new MagDistanceCost(std::move(samples), sigma_tesla, loss, loss_scale);
  }

 private:
  static Matrix LowerFromShape(const double* shape) {
    Matrix lower = Matrix::Zero();
    if constexpr (kDim == 2) {
      lower(0, 0) = std::exp(shape[0]);
      lower(1, 1) = std::exp(-shape[0]);
      lower(1, 0) = shape[1];
    } else {
      lower(0, 0) = std::exp(shape[0]);
      lower(1, 1) = std::exp(shape[1]);
      lower(2, 2) = std::exp(-shape[0] - shape[1]);
      lower(1, 0) = shape[2];
      lower(2, 0) = shape[3];
      lower(2, 1) = shape[4];
    }
    return lower;
  }

  std::vector<double> samples_;
  double sigma_;
  RobustKind loss_;
  double loss_scale_;
};

}  // namespace nav::solvers
