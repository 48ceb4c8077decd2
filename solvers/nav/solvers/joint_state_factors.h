// The joint smoother's per-keyframe state block x = [E, N, yaw, v, b_g, b_a] (one Ceres
// parameter block per keyframe instead of five), its manifold, and adapters that wire the
// existing cost functors (joint_smoother_factors.h, yaw_smoother_factors.h, accel_bias_factors.h,
// priors.h) to the state blocks by forwarding pointers into them. The maths is the functors'.
#pragma once

#include <array>
#include <vector>

#include <ceres/autodiff_cost_function.h>
#include <ceres/manifold.h>
#include <Eigen/Core>

#include "nav/solvers/accel_bias_factors.h"
#include "nav/solvers/joint_smoother_factors.h"
#include "nav/solvers/priors.h"
#include "nav/solvers/yaw_smoother_factors.h"

namespace nav::solvers {

// Offsets of the components in a state block.
constexpr int kStateSize = 6;
constexpr int kStatePosition = 0;   // E, N [m]
constexpr int kStateYaw = 2;        // ENU yaw [rad]
constexpr int kStateSpeed = 3;      // forward speed [m/s]
constexpr int kStateGyroBias = 4;   // gyro z bias [rad/s]
constexpr int kStateAccelBias = 5;  // forward accelerometer bias [m/s^2]
using JointState = Eigen::Matrix<double, kStateSize, 1>;

// Euclidean on the state with the yaw wrapped to (-pi, pi] in Plus and Minus (as AngleManifold),
// and the coordinates marked held left out of the tangent space (held at their value):
//   Plus(x, d)_c = x_c + d_{t(c)} for free c (yaw wrapped), x_c for held c; PlusJacobian is the
//   6 x k selection matrix of the k free coordinates, MinusJacobian its transpose.
class JointStateManifold final : public ceres::Manifold {
 public:
  explicit JointStateManifold(const std::array<bool, kStateSize>& held = {});
  int AmbientSize() const override { return kStateSize; }
  int TangentSize() const override { return static_cast<int>(free_.size()); }
  bool Plus(const double* x, const double* delta, double* x_plus_delta) const override;
  bool PlusJacobian(const double* x, double* jacobian) const override;
  bool RightMultiplyByPlusJacobian(const double* x, int num_rows, const double* ambient_matrix,
                                   double* tangent_matrix) const override;
  bool Minus(const double* y, const double* x, double* y_minus_x) const override;
  bool MinusJacobian(const double* x, double* jacobian) const override;

 private:
  std::vector<int> free_;  // the free coordinates, in order
};

// Between consecutive states i, j: the planar motion (PlanarMotionResidual, 2 rows), the gyro yaw
// increment (GyroYawResidual, 1 row) and the gyro and accelerometer bias random walks
// (BiasWalkResidual, 2 rows), all without loss: r = [r_motion; r_gyro; r_bg; r_ba].
struct IntervalOnStates {
  template <typename T>
  bool operator()(const T* xi, const T* xj, T* r) const {
    return motion(xi + kStatePosition, xj + kStatePosition, xi + kStateYaw, xj + kStateYaw,
                  xi + kStateSpeed, xj + kStateSpeed, r) &&
           gyro(xi + kStateYaw, xj + kStateYaw, xi + kStateGyroBias, r + 2) &&
           gyro_bias_walk(xi + kStateGyroBias, xj + kStateGyroBias, r + 3) &&
           accel_bias_walk(xi + kStateAccelBias, xj + kStateAccelBias, r + 4);
  }
  static ceres::CostFunction* Create(const IntervalOnStates& f) {
    return new ceres::AutoDiffCostFunction<IntervalOnStates, 5, kStateSize, kStateSize>(
        new IntervalOnStates(f));
  }
  PlanarMotionResidual motion;
  GyroYawResidual gyro;
  BiasWalkResidual gyro_bias_walk;
  BiasWalkResidual accel_bias_walk;
};

// ForwardAccelResidual on (x_i, x_j, tilt_i, tilt_j, geometry).
struct ForwardAccelOnStates {
  template <typename T>
  bool operator()(const T* xi, const T* xj, const T* tilt0, const T* tilt1, const T* geometry,
                  T* r) const {
    return f(xi + kStateSpeed, xj + kStateSpeed, xi + kStateAccelBias, xi + kStateGyroBias, tilt0,
             tilt1, geometry, r);
  }
  static ceres::CostFunction* Create(const ForwardAccelResidual& f) {
    return new ceres::AutoDiffCostFunction<ForwardAccelOnStates, 1, kStateSize, kStateSize, 2, 2,
                                           3>(new ForwardAccelOnStates{f});
  }
  ForwardAccelResidual f;
};

// Both accelerometer axes on (x_i, x_j, tilt_i, tilt_j, geometry) in one block (the same
// parameters): r = [r_forward; r_lateral], the lateral JointLateralAccelResidual on the speeds and
// x_i's gyro bias.
struct AccelerometersOnStates {
  template <typename T>
  bool operator()(const T* xi, const T* xj, const T* tilt0, const T* tilt1, const T* geometry,
                  T* r) const {
    return forward(xi, xj, tilt0, tilt1, geometry, r) &&
           lateral(xi + kStateSpeed, xj + kStateSpeed, xi + kStateGyroBias, tilt0, tilt1, geometry,
                   r + 1);
  }
  static ceres::CostFunction* Create(const ForwardAccelResidual& forward,
                                     const JointLateralAccelResidual& lateral) {
    return new ceres::AutoDiffCostFunction<AccelerometersOnStates, 2, kStateSize, kStateSize, 2, 2,
                                           3>(new AccelerometersOnStates{{forward}, {lateral}});
  }
  ForwardAccelOnStates forward;
  JointLateralAccelResidual lateral;
};

// GpsPositionResidual on the positions of (x_i, x_j).
struct GpsOnStates {
  template <typename T>
  bool operator()(const T* xi, const T* xj, T* r) const {
    return f(xi + kStatePosition, xj + kStatePosition, r);
  }
  static ceres::CostFunction* Create(const GpsPositionResidual& f) {
    return new ceres::AutoDiffCostFunction<GpsOnStates, 2, kStateSize, kStateSize>(
        new GpsOnStates{f});
  }
  GpsPositionResidual f;
};

// GpsPositionDelayResidual on the positions of (x_i, x_j) and the delay.
struct GpsDelayOnStates {
  template <typename T>
  bool operator()(const T* xi, const T* xj, const T* delay, T* r) const {
    return f(xi + kStatePosition, xj + kStatePosition, delay, r);
  }
  static ceres::CostFunction* Create(const GpsPositionDelayResidual& f) {
    return new ceres::AutoDiffCostFunction<GpsDelayOnStates, 2, kStateSize, kStateSize, 1>(
        new GpsDelayOnStates{f});
  }
  GpsPositionDelayResidual f;
};

// MagHeadingResidualTilted on (x_i's yaw, offset, tilt, mount, gain).
struct MagTiltedOnState {
  template <typename T>
  bool operator()(const T* x, const T* offset, const T* tilt, const T* mount, const T* gain,
                  T* r) const {
    return f(x + kStateYaw, offset, tilt, mount, gain, r);
  }
  static ceres::CostFunction* Create(const MagHeadingResidualTilted& f) {
    return new ceres::AutoDiffCostFunction<MagTiltedOnState, 1, kStateSize, 1, 2, 2, 1>(
        new MagTiltedOnState{f});
  }
  MagHeadingResidualTilted f;
};

// MagHeadingResidualCalibrated on (x_i's yaw, offset, tilt, mount, gain, hard iron, shape).
struct MagCalibratedOnState {
  template <typename T>
  bool operator()(const T* x, const T* offset, const T* tilt, const T* mount, const T* gain,
                  const T* hard_iron, const T* shape, T* r) const {
    return f(x + kStateYaw, offset, tilt, mount, gain, hard_iron, shape, r);
  }
  static ceres::CostFunction* Create(const MagHeadingResidualCalibrated& f) {
    return new ceres::AutoDiffCostFunction<MagCalibratedOnState, 1, kStateSize, 1, 2, 2, 1, 2, 2>(
        new MagCalibratedOnState{f});
  }
  MagHeadingResidualCalibrated f;
};

// ZeroSpeedResidual on x_i's speed.
struct ZeroSpeedOnState {
  template <typename T>
  bool operator()(const T* x, T* r) const {
    return f(x + kStateSpeed, r);
  }
  static ceres::CostFunction* Create(const ZeroSpeedResidual& f) {
    return new ceres::AutoDiffCostFunction<ZeroSpeedOnState, 1, kStateSize>(
        new ZeroSpeedOnState{f});
  }
  ZeroSpeedResidual f;
};

// Gaussian priors (GaussianPriorResidual<1>) on x_0's gyro and accelerometer biases:
//   r = [(b_g - mean_g) / sigma_g; (b_a - mean_a) / sigma_a].
struct BiasPriorsOnState {
  template <typename T>
  bool operator()(const T* x, T* r) const {
    return gyro(x + kStateGyroBias, r) && accel(x + kStateAccelBias, r + 1);
  }
  static ceres::CostFunction* Create(const BiasPriorsOnState& f) {
    return new ceres::AutoDiffCostFunction<BiasPriorsOnState, 2, kStateSize>(
        new BiasPriorsOnState(f));
  }
  GaussianPriorResidual<1> gyro;
  GaussianPriorResidual<1> accel;
};

}  // namespace nav::solvers
