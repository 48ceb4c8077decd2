// The joint smoother's per-keyframe blocks, a position p = [E, N] and a state x = [yaw, v, b_g,
// b_a] (two Ceres parameter blocks per keyframe instead of five), and adapters that wire the
// existing cost functors (joint_smoother_factors.h, yaw_smoother_factors.h, accel_bias_factors.h,
// priors.h) to the state blocks by forwarding pointers into them. The maths is the functors'.
#pragma once

#include <cmath>

#include <ceres/autodiff_cost_function.h>
#include <Eigen/Core>

#include "nav/solvers/accel_bias_factors.h"
#include "nav/solvers/joint_smoother_factors.h"
#include "nav/solvers/priors.h"
#include "nav/solvers/yaw_smoother_factors.h"

namespace nav::solvers {

// Offsets of the components in a state block x = [yaw, v, b_g, b_a]; the position p = [E, N] [m]
// is its own 2-double block (so that its marginal covariance is a 2x2 block of its own).
constexpr int kStateSize = 4;
constexpr int kStateYaw = 0;        // ENU yaw [rad]
constexpr int kStateSpeed = 1;      // forward speed [m/s]
constexpr int kStateGyroBias = 2;   // gyro z bias [rad/s]
constexpr int kStateAccelBias = 3;  // forward accelerometer bias [m/s^2]
using JointState = Eigen::Matrix<double, kStateSize, 1>;

// No manifold on the states: every factor on the yaw is 2 pi-periodic in it (NormalizeAngle of
// its differences, cos / sin), so the yaw may leave (-pi, pi] during the solve and is wrapped
// afterwards, and Ceres does not lift every Jacobian through a Plus Jacobian.

// Between consecutive keyframes i, j: the planar motion (PlanarMotionResidual, 2 rows), the gyro
// yaw increment with the gyro z scale-factor global s (GyroYawScaledResidual, 1 row) and the gyro
// and accelerometer bias random walks (BiasWalkResidual, 2 rows), all without loss:
// r = [r_motion; r_gyro; r_bg; r_ba], on (p_i, p_j, x_i, x_j, s).
struct IntervalOnStates {
  template <typename T>
  bool operator()(const T* pi, const T* pj, const T* xi, const T* xj, const T* scale, T* r) const {
    return motion(pi, pj, xi + kStateYaw, xj + kStateYaw, xi + kStateSpeed, xj + kStateSpeed, r) &&
           gyro(xi + kStateYaw, xj + kStateYaw, xi + kStateGyroBias, scale, r + 2) &&
           gyro_bias_walk(xi + kStateGyroBias, xj + kStateGyroBias, r + 3) &&
           accel_bias_walk(xi + kStateAccelBias, xj + kStateAccelBias, r + 4);
  }
  static ceres::CostFunction* Create(const IntervalOnStates& f) {
    return new ceres::AutoDiffCostFunction<IntervalOnStates, 5, 2, 2, kStateSize, kStateSize, 1>(
        new IntervalOnStates(f));
  }
  PlanarMotionResidual motion;
  GyroYawScaledResidual gyro;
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

// The heading-deviation curve of the magnetometer error model at a magnetic heading a [rad]:
//   D(a) = B sin(a) + C cos(a) + D2 sin(2a) + E cos(2a),  c = (B, C, D2, E) [rad]
// (A, the constant, is the heading offset h). A hard iron the calibration left is the first
// harmonic, a soft iron the second.
template <typename T>
T HeadingDeviation(const T* c, double heading_rad) {
  return c[0] * std::sin(heading_rad) + c[1] * std::cos(heading_rad) +
         c[2] * std::sin(2.0 * heading_rad) + c[3] * std::cos(2.0 * heading_rad);
}

// MagHeadingResidualTilted with the magnetometer error model's disturbance d_i [rad]
// (mag_error_factors.h) and the deviation curve c at the factor's magnetic heading: the heading
// offset h + d_i + D(psi_mag), on (x_i's yaw, offset, tilt, mount, gain, d_i, c).
struct MagTiltedDisturbedOnState {
  template <typename T>
  bool operator()(const T* x, const T* offset, const T* tilt, const T* mount, const T* gain,
                  const T* disturbance, const T* deviation, T* r) const {
    const T total[1] = {offset[0] + disturbance[0] + HeadingDeviation(deviation, f.mag_yaw_rad)};
    return f(x + kStateYaw, total, tilt, mount, gain, r);
  }
  static ceres::CostFunction* Create(const MagHeadingResidualTilted& f) {
    return new ceres::AutoDiffCostFunction<MagTiltedDisturbedOnState, 1, kStateSize, 1, 2, 2, 1, 1,
                                           4>(new MagTiltedDisturbedOnState{f});
  }
  MagHeadingResidualTilted f;
};

// MagHeadingResidualCalibrated with the disturbance d_i and the deviation curve as above (at
// heading_rad, the initial calibration's magnetic heading of the sample), on (x_i's yaw, offset,
// tilt, mount, gain, hard iron, shape, d_i, c).
struct MagCalibratedDisturbedOnState {
  template <typename T>
  bool operator()(const T* x, const T* offset, const T* tilt, const T* mount, const T* gain,
                  const T* hard_iron, const T* shape, const T* disturbance, const T* deviation,
                  T* r) const {
    const T total[1] = {offset[0] + disturbance[0] + HeadingDeviation(deviation, heading_rad)};
    return f(x + kStateYaw, total, tilt, mount, gain, hard_iron, shape, r);
  }
  static ceres::CostFunction* Create(const MagHeadingResidualCalibrated& f, double heading_rad) {
    return new ceres::AutoDiffCostFunction<MagCalibratedDisturbedOnState, 1, kStateSize, 1, 2, 2, 1,
                                           2, 2, 1, 4>(
        new MagCalibratedDisturbedOnState{f, heading_rad});
  }
  MagHeadingResidualCalibrated f;
  double heading_rad;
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
