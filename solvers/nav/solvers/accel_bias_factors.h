// Cost functors of the forward-speed / accelerometer-bias problem (accel_bias.h has the model).
#pragma once

#include <ceres/autodiff_cost_function.h>

namespace nav::solvers {

// r = (v1 - v0 - (S - b T)) / sigma   [dimensionless]
//   v0, v1 speeds at the interval's ends [m/s]; b bias [m/s^2];
//   S = sum a_k dt_k [m/s]; T = interval length [s]; sigma = q_a sqrt(T) [m/s].
struct SpeedProcessResidual {
  template <typename T>
  bool operator()(const T* v0, const T* v1, const T* bias, T* residual) const {
    residual[0] = (v1[0] - v0[0] - (T(accel_sum_mps) - bias[0] * T(interval_s))) / T(sigma_mps);
    return true;
  }
  static ceres::CostFunction* Create(double accel_sum_mps, double interval_s, double sigma_mps) {
    return new ceres::AutoDiffCostFunction<SpeedProcessResidual, 1, 1, 1, 1>(
        new SpeedProcessResidual{accel_sum_mps, interval_s, sigma_mps});
  }
  double accel_sum_mps;
  double interval_s;
  double sigma_mps;
};

// r = ((1 - w) v0 + w v1 - s) / sigma: GPS speed s [m/s] at a fraction w in [0, 1] of the
// keyframe interval, sigma [m/s].
struct GpsSpeedResidual {
  template <typename T>
  bool operator()(const T* v0, const T* v1, T* residual) const {
    residual[0] = ((T(1.0 - weight) * v0[0] + T(weight) * v1[0]) - T(speed_mps)) / T(sigma_mps);
    return true;
  }
  static ceres::CostFunction* Create(double weight, double speed_mps, double sigma_mps) {
    return new ceres::AutoDiffCostFunction<GpsSpeedResidual, 1, 1, 1>(
        new GpsSpeedResidual{weight, speed_mps, sigma_mps});
  }
  double weight;
  double speed_mps;
  double sigma_mps;
};

// r = v / sigma (zero speed at a stop), sigma [m/s].
struct ZeroSpeedResidual {
  template <typename T>
  bool operator()(const T* v, T* residual) const {
    residual[0] = v[0] / T(sigma_mps);
    return true;
  }
  static ceres::CostFunction* Create(double sigma_mps) {
    return new ceres::AutoDiffCostFunction<ZeroSpeedResidual, 1, 1>(
        new ZeroSpeedResidual{sigma_mps});
  }
  double sigma_mps;
};

// r = max(0, -v) / sigma: soft non-negativity of the forward speed (C1 in v once squared).
struct NonNegativeSpeedResidual {
  template <typename T>
  bool operator()(const T* v, T* residual) const {
    residual[0] = v[0] < T(0.0) ? -v[0] / T(sigma_mps) : T(0.0);
    return true;
  }
  static ceres::CostFunction* Create(double sigma_mps) {
    return new ceres::AutoDiffCostFunction<NonNegativeSpeedResidual, 1, 1>(
        new NonNegativeSpeedResidual{sigma_mps});
  }
  double sigma_mps;
};

// r = (b1 - b0) / sigma, sigma = q_b sqrt(dt) [m/s^2]: bias random walk between intervals.
struct BiasRandomWalkResidual {
  template <typename T>
  bool operator()(const T* b0, const T* b1, T* residual) const {
    residual[0] = (b1[0] - b0[0]) / T(sigma_mps2);
    return true;
  }
  static ceres::CostFunction* Create(double sigma_mps2) {
    return new ceres::AutoDiffCostFunction<BiasRandomWalkResidual, 1, 1, 1>(
        new BiasRandomWalkResidual{sigma_mps2});
  }
  double sigma_mps2;
};

}  // namespace nav::solvers
