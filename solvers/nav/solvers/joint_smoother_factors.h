// Cost functors of the joint planar smoother (joint_smoother.h has the model).
#pragma once

#include <cmath>

#include <ceres/autodiff_cost_function.h>
#include <Eigen/Core>

#include "nav/solvers/angle.h"
#include "nav/solvers/mag_calibration_factors.h"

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

// GPS position at a fraction w of a keyframe interval [t0, t0 + T], the trajectory linear
// between keyframes, with two terms switched by its construction (Terms):
//   r = ((1 - w) p0 + w p1 [- d (p1 - p0) / T] - z [+ b]) / (sigma HDOP)     [2, dimensionless]
// z, p [m] ENU; w at the fix's stamp minus the configured latency. time_offset: the GPS time
// offset d [s] beyond that latency (a parameter block), the fix being the position at t - d.
// error_state: the GPS error state b = (b_E, b_N) [m] of this fix (a parameter block;
// JointGpsModel::bias_sigma_m > 0), the receiver's slowly varying error, so that only the white
// rest is the factor's noise: sigma [m] per axis at HDOP 1 is then that white part. Parameter
// blocks: p0 (2), p1 (2), then d (1) with time_offset, then b (2) with error_state. Weighted by
// 1 / (sigma HDOP) (the caller passes sigma HDOP), with the GPS loss (Huber) at the call site.
struct GpsPositionResidual {
  struct Terms {
    bool time_offset = false;
    bool error_state = false;
  };
  template <typename T>
  bool operator()(const T* p0, const T* p1, T* residual) const {
    return Evaluate<T>(p0, p1, nullptr, nullptr, residual);
  }
  template <typename T>
  bool operator()(const T* p0, const T* p1, const T* delay_or_bias, T* residual) const {
    return terms.time_offset ? Evaluate<T>(p0, p1, delay_or_bias, nullptr, residual)
                             : Evaluate<T>(p0, p1, nullptr, delay_or_bias, residual);
  }
  template <typename T>
  bool operator()(const T* p0, const T* p1, const T* delay, const T* bias, T* residual) const {
    return Evaluate<T>(p0, p1, delay, bias, residual);
  }
  // delay, bias: nullptr without their term.
  template <typename T>
  bool Evaluate(const T* p0, const T* p1, const T* delay, const T* bias, T* residual) const {
    for (int i = 0; i < 2; ++i) {
      T at = T(1.0 - weight) * p0[i] + T(weight) * p1[i];
      if (delay != nullptr) at = at - delay[0] * (p1[i] - p0[i]) / T(interval_s);
      residual[i] = (at - T(fix_enu_m(i))) / T(sigma_m);
      if (bias != nullptr) residual[i] += bias[i] / T(sigma_m);
    }
    return true;
  }
  static ceres::CostFunction* Create(Terms terms, double weight, double interval_s,
                                     const Eigen::Vector2d& fix_enu_m, double sigma_m) {
    auto* f = new GpsPositionResidual{terms, weight, interval_s, fix_enu_m, sigma_m};
    if (terms.time_offset && terms.error_state) {
      return new ceres::AutoDiffCostFunction<GpsPositionResidual, 2, 2, 2, 1, 2>(f);
    }
    if (terms.time_offset)
      return new ceres::AutoDiffCostFunction<GpsPositionResidual, 2, 2, 2, 1>(f);
    if (terms.error_state)
      return new ceres::AutoDiffCostFunction<GpsPositionResidual, 2, 2, 2, 2>(f);
    return new ceres::AutoDiffCostFunction<GpsPositionResidual, 2, 2, 2>(f);
  }
  Terms terms;
  double weight;
  double interval_s;  // T [s]
  Eigen::Vector2d fix_enu_m;
  double sigma_m;  // sigma HDOP
};

// Magnetic heading with an estimated offset (declination + mounting yaw) and the tilt error of a
// 2D calibration: a case pitched by theta and rolled by phi adds the vertical field
// m_up = -H tan(I) to the horizontal axes (m_x += theta m_up, m_y += phi m_up), which turns
// psi_mag = atan2(m_x, m_y) by -k (theta sin(alpha) - phi cos(alpha)), alpha = pi/2 - psi_mag the
// field's angle in the case and k = tan(I) (estimated, the "magnetic tilt gain"). The circles
// were driven on level ground with the same mounting tilt m, whose leak the calibration's centre
// absorbed, so only the road's part (theta, phi) - m turns the heading:
//   r = wrap(psi - (psi_mag + offset) - k ((theta - m_theta) sin(alpha) - (phi - m_phi)
//   cos(alpha)))
//       / sigma
// dimensionless; angles [rad], sigma [rad].
struct MagHeadingResidualTilted {
  template <typename T>
  bool operator()(const T* yaw, const T* offset, const T* tilt, const T* mount, const T* gain,
                  T* residual) const {
    const double alpha = M_PI / 2.0 - mag_yaw_rad;
    const T tilt_error =
        gain[0] * ((tilt[0] - mount[0]) * std::sin(alpha) - (tilt[1] - mount[1]) * std::cos(alpha));
    residual[0] = NormalizeAngle(yaw[0] - T(mag_yaw_rad) - offset[0] - tilt_error) / T(sigma_rad);
    return true;
  }
  static ceres::CostFunction* Create(double mag_yaw_rad, double sigma_rad) {
    return new ceres::AutoDiffCostFunction<MagHeadingResidualTilted, 1, 1, 1, 2, 2, 1>(
        new MagHeadingResidualTilted{mag_yaw_rad, sigma_rad});
  }
  double mag_yaw_rad;
  double sigma_rad;
};

// Magnetic heading from the raw horizontal magnetometer through a calibration estimated with the
// drive (no circles recording; JointSmootherOptions::mag.estimate_calibration):
//   u = W(s) (m / F0 - c),   psi_mag = atan2(u_x, u_y)   (nav::MagneticYawEnu)
//   r = wrap(psi - (psi_mag + offset) - k ((theta - m_theta) sin(alpha) - (phi - m_phi)
//   cos(alpha))) / sigma,   alpha = pi / 2 - psi_mag
// the tilt term as MagHeadingResidualTilted's, with alpha from the calibrated field. m [T] raw
// horizontal sample (vehicle frame), F0 [T] the initial guess' field magnitude: c is the hard
// iron in units of F0 (dimensionless, well scaled; heading does not depend on the field's
// magnitude, so F is not a parameter), W(s) = L L^T the symmetric soft iron with det W = 1 and
// shape s = (a, l21) (SoftIronFromShape). A rotation of W would be the heading offset, hence a
// symmetric W; its scale does not change the heading, hence det W = 1. Dimensionless; sigma
// [rad].
struct MagHeadingResidualCalibrated {
  template <typename T>
  bool operator()(const T* yaw, const T* offset, const T* tilt, const T* mount, const T* gain,
                  const T* hard_iron, const T* shape, T* residual) const {
    using std::atan2;
    using std::cos;
    using std::sin;
    const Eigen::Matrix<T, 2, 2> soft_iron = SoftIronFromShape<T, 2>(shape);
    const Eigen::Matrix<T, 2, 1> u =
        soft_iron * (mag_over_field.cast<T>() - Eigen::Matrix<T, 2, 1>(hard_iron[0], hard_iron[1]));
    const T mag_yaw = atan2(u(0), u(1));
    const T alpha = T(M_PI / 2.0) - mag_yaw;
    const T tilt_error =
        gain[0] * ((tilt[0] - mount[0]) * sin(alpha) - (tilt[1] - mount[1]) * cos(alpha));
    residual[0] = NormalizeAngle(yaw[0] - mag_yaw - offset[0] - tilt_error) / T(sigma_rad);
    return true;
  }
  // mag_over_field = m / F0 (dimensionless).
  static ceres::CostFunction* Create(const Eigen::Vector2d& mag_over_field, double sigma_rad) {
    return new ceres::AutoDiffCostFunction<MagHeadingResidualCalibrated, 1, 1, 1, 2, 2, 1, 2, 2>(
        new MagHeadingResidualCalibrated{mag_over_field, sigma_rad});
  }
  Eigen::Vector2d mag_over_field;
  double sigma_rad;
};

// Globals of the accelerometer geometry, one parameter block: g = (x_c [m] lever arm along the
// vehicle's x axis, mu [rad] mounting yaw of the accelerometer's axes against the direction of
// motion, b_y [m/s^2] lateral accelerometer bias).
// Tilt state per keyframe: (theta, phi) [rad], pitch (nose up) and roll (right side down) of the
// IMU case against the horizontal: road grade + mounting pitch / road bank + mounting roll.

// Forward accelerometer with gravity leakage, lever arm and mounting yaw between keyframes:
//   a_x = dv/dt + g sin(theta) - omega^2 x_c + mu omega v + b_a          (specific force)
//   r = (v1 - v0 - (S_x - b_a T - g sin(thetabar) T + x_c W2 - mu (G / T - b_g) vbar T)) / sigma
// S_x = sum a_x dt [m/s], G = sum omega_z dt [rad], W2 = sum omega_z^2 dt [rad^2/s] (raw gyro),
// thetabar = (theta0 + theta1) / 2, vbar = (v0 + v1) / 2, T [s]; sigma = q_a sqrt(T) [m/s].
struct ForwardAccelResidual {
  template <typename T>
  bool operator()(const T* v0, const T* v1, const T* accel_bias, const T* gyro_bias, const T* tilt0,
                  const T* tilt1, const T* geometry, T* residual) const {
    using std::sin;
    const T pitch = (tilt0[0] + tilt1[0]) / T(2.0);
    const T vbar = (v0[0] + v1[0]) / T(2.0);
    const T omega = T(rate_sum_rad / interval_s) - gyro_bias[0];
    const T predicted = T(accel_sum_mps) - accel_bias[0] * T(interval_s) -
                        T(gravity_mps2 * interval_s) * sin(pitch) +
                        geometry[0] * T(rate_square_sum) -
                        geometry[1] * omega * vbar * T(interval_s);
    residual[0] = (v1[0] - v0[0] - predicted) / T(sigma_mps);
    return true;
  }
  static ceres::CostFunction* Create(double accel_sum_mps, double rate_sum_rad,
                                     double rate_square_sum, double interval_s, double gravity_mps2,
                                     double sigma_mps) {
    return new ceres::AutoDiffCostFunction<ForwardAccelResidual, 1, 1, 1, 1, 1, 2, 2, 3>(
        new ForwardAccelResidual{accel_sum_mps, rate_sum_rad, rate_square_sum, interval_s,
                                 gravity_mps2, sigma_mps});
  }
  double accel_sum_mps;
  double rate_sum_rad;
  double rate_square_sum;
  double interval_s;
  double gravity_mps2;
  double sigma_mps;
};

// Lateral accelerometer (the lab report's y_obs = omega Xdot + omegadot x_c, with bias, roll and
// mounting yaw):
//   a_y = omega v + omegadot x_c + g sin(phi) - mu dv/dt + b_y
//   r = (S_y - ((G / T - b_g) vbar T + x_c dW + g sin(phibar) T - mu (v1 - v0) + b_y T)) / sigma
// S_y = sum a_y dt [m/s], dW = omega(t1) - omega(t0) [rad/s] (the integral of omegadot, from the
// gyro smoothed about each keyframe), phibar = (phi0 + phi1) / 2; sigma = q_y sqrt(T) [m/s].
struct JointLateralAccelResidual {
  template <typename T>
  bool operator()(const T* v0, const T* v1, const T* gyro_bias, const T* tilt0, const T* tilt1,
                  const T* geometry, T* residual) const {
    using std::sin;
    const T roll = (tilt0[1] + tilt1[1]) / T(2.0);
    const T vbar = (v0[0] + v1[0]) / T(2.0);
    const T omega = T(rate_sum_rad / interval_s) - gyro_bias[0];
    const T predicted = omega * vbar * T(interval_s) + geometry[0] * T(rate_change_radps) +
                        T(gravity_mps2 * interval_s) * sin(roll) - geometry[1] * (v1[0] - v0[0]) +
                        geometry[2] * T(interval_s);
    residual[0] = (T(accel_sum_mps) - predicted) / T(sigma_mps);
    return true;
  }
  static ceres::CostFunction* Create(double accel_sum_mps, double rate_sum_rad,
                                     double rate_change_radps, double interval_s,
                                     double gravity_mps2, double sigma_mps) {
    return new ceres::AutoDiffCostFunction<JointLateralAccelResidual, 1, 1, 1, 1, 2, 2, 3>(
        new JointLateralAccelResidual{accel_sum_mps, rate_sum_rad, rate_change_radps, interval_s,
                                      gravity_mps2, sigma_mps});
  }
  double accel_sum_mps;
  double rate_sum_rad;
  double rate_change_radps;
  double interval_s;
  double gravity_mps2;
  double sigma_mps;
};

// Tilt kinematics between keyframes from the gyro's x and y axes (small angles; FLU body rates
// omega = (phidot - psidot sin(-theta), -thetadot + psidot phi, ...)):
//   theta1 - theta0 = -(X_y - b_y T) + phibar G,   phi1 - phi0 = (X_x - b_x T) - thetabar G
//   r = (theta1 - theta0 - ..., phi1 - phi0 - ...) / sigma      [2, dimensionless]
// X_x, X_y = sum omega_{x,y} dt [rad], G = sum omega_z dt [rad], b = (b_x, b_y) global gyro bias
// [rad/s]; sigma = q_t sqrt(T) [rad], q_t [rad/s/sqrt(Hz)].
struct TiltProcessResidual {
  template <typename T>
  bool operator()(const T* tilt0, const T* tilt1, const T* bias, T* residual) const {
    const T pitch = (tilt0[0] + tilt1[0]) / T(2.0);
    const T roll = (tilt0[1] + tilt1[1]) / T(2.0);
    const T yaw_change = T(yaw_sum_rad);
    residual[0] = (tilt1[0] - tilt0[0] + (T(pitch_rate_sum_rad) - bias[1] * T(interval_s)) -
                   roll * yaw_change) /
                  T(sigma_rad);
    residual[1] = (tilt1[1] - tilt0[1] - (T(roll_rate_sum_rad) - bias[0] * T(interval_s)) +
                   pitch * yaw_change) /
                  T(sigma_rad);
    return true;
  }
  static ceres::CostFunction* Create(double roll_rate_sum_rad, double pitch_rate_sum_rad,
                                     double yaw_sum_rad, double interval_s, double sigma_rad) {
    return new ceres::AutoDiffCostFunction<TiltProcessResidual, 2, 2, 2, 2>(new TiltProcessResidual{
        roll_rate_sum_rad, pitch_rate_sum_rad, yaw_sum_rad, interval_s, sigma_rad});
  }
  double roll_rate_sum_rad;
  double pitch_rate_sum_rad;
  double yaw_sum_rad;
  double interval_s;
  double sigma_rad;
};

// The road is level on average: the case tilt scatters about the mounting tilt m = (pitch, roll):
//   r = (tilt - m) / sigma_road     [2, dimensionless]; sigma_road [rad] per keyframe.
struct RoadTiltResidual {
  template <typename T>
  bool operator()(const T* tilt, const T* mount, T* residual) const {
    residual[0] = (tilt[0] - mount[0]) / T(sigma_rad);
    residual[1] = (tilt[1] - mount[1]) / T(sigma_rad);
    return true;
  }
  static ceres::CostFunction* Create(double sigma_rad) {
    return new ceres::AutoDiffCostFunction<RoadTiltResidual, 2, 2, 2>(
        new RoadTiltResidual{sigma_rad});
  }
  double sigma_rad;
};

// First-order Gauss-Markov GPS error between consecutive fixes dt [s] apart, per axis:
//   b1 = phi b0 + n,   phi = exp(-dt / tau),   n ~ N(0, sigma_b^2 (1 - phi^2))
//   r = (b1 - phi b0) / (sigma_b sqrt(1 - phi^2))      [2, dimensionless]
// sigma_b [m] the error's stationary sigma per axis, tau [s] its correlation time. With the prior
// b_0 ~ N(0, sigma_b^2) every b_j has the stationary N(0, sigma_b^2); over a gap (an outage) dt
// is long, phi small and the factor weak.
struct GpsBiasProcessResidual {
  template <typename T>
  bool operator()(const T* b0, const T* b1, T* residual) const {
    for (int i = 0; i < 2; ++i) residual[i] = (b1[i] - T(phi) * b0[i]) / T(sigma_m);
    return true;
  }
  // The factor's sigma per axis, sigma_b sqrt(1 - phi^2) [m].
  static double Sigma(double dt_s, double sigma_b_m, double tau_s) {
    return sigma_b_m * std::sqrt(-std::expm1(-2.0 * dt_s / tau_s));
  }
  // dt > 0, sigma_b > 0, tau > 0 (the caller checks).
  static ceres::CostFunction* Create(double dt_s, double sigma_b_m, double tau_s) {
    return new ceres::AutoDiffCostFunction<GpsBiasProcessResidual, 2, 2, 2>(
        new GpsBiasProcessResidual{std::exp(-dt_s / tau_s), Sigma(dt_s, sigma_b_m, tau_s)});
  }
  double phi;
  double sigma_m;  // sigma_b sqrt(1 - phi^2), 1 - phi^2 = -expm1(-2 dt / tau) (exact for small dt)
};

}  // namespace nav::solvers
