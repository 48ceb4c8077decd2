// Cost functors of the forward-speed / accelerometer-bias problem (accel_bias.h has the model).
#pragma once

#include <cmath>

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

// Road-pitch variant of the process (accel_bias.h, "road pitch"): the forward accelerometer also
// reads gravity along the road, p = g sin(theta) [m/s^2], a state at each keyframe, the
// centripetal acceleration of its lever arm, -omega^2 x_c, and, through the case's mounting yaw
// m = sin(mounting yaw) [-], a share of the lateral (centripetal) acceleration omega v:
// r = (v1 - v0 - (S + x_c W - m vbar Z - (b + (p0 + p1) / 2) T)) / sigma   [dimensionless]
//   W = sum omega_z^2 dt [rad^2/s]; Z = sum omega_z dt [rad]; vbar = (v0 + v1) / 2; x_c [m]
//   (trapezoid in p and v)
struct SpeedPitchProcessResidual {
  template <typename T>
  bool operator()(const T* v0, const T* v1, const T* bias, const T* p0, const T* p1, const T* lever,
                  const T* mount_yaw, T* residual) const {
    const T vbar = T(0.5) * (v0[0] + v1[0]);
    residual[0] = (v1[0] - v0[0] -
                   (T(accel_sum_mps) + lever[0] * T(yaw_rate_squared_sum) -
                    mount_yaw[0] * vbar * T(yaw_sum_rad) -
                    (bias[0] + T(0.5) * (p0[0] + p1[0])) * T(interval_s))) /
                  T(sigma_mps);
    return true;
  }
  static ceres::CostFunction* Create(double accel_sum_mps, double yaw_rate_squared_sum,
                                     double yaw_sum_rad, double interval_s, double sigma_mps) {
    return new ceres::AutoDiffCostFunction<SpeedPitchProcessResidual, 1, 1, 1, 1, 1, 1, 1, 1>(
        new SpeedPitchProcessResidual{accel_sum_mps, yaw_rate_squared_sum, yaw_sum_rad, interval_s,
                                      sigma_mps});
  }
  double accel_sum_mps;
  double yaw_rate_squared_sum;
  double yaw_sum_rad;
  double interval_s;
  double sigma_mps;
};

// Road-pitch gravity p = g sin(theta) driven by the pitch-axis gyro: with the Euler rate
// theta_dot = -omega_y + psi_dot sin(phi) (y left, theta nose up, phi the case roll: mounting
// roll plus the mean road bank),
//   r = (p1 - p0 + g (Y - b_g T) - g mu Z) / sigma   [dimensionless]
//   Y = sum omega_y dt [rad], Z = sum omega_z dt [rad] over the interval, T its length [s];
//   b_g pitch-gyro bias [rad/s] (per bias segment), mu = sin(phi) [-] (one per drive);
//   sigma = g q_g sqrt(T) (+) q_p sqrt(T) [m/s^2]: gyro noise density q_g [rad/s/sqrt(Hz)] and a
//   random-walk allowance q_p [m/s^2/sqrt(s)] for what the model leaves out.
struct PitchProcessResidual {
  template <typename T>
  bool operator()(const T* p0, const T* p1, const T* gyro_bias, const T* mu, T* residual) const {
    residual[0] =
        (p1[0] - p0[0] + T(gravity_mps2) * (T(pitch_sum_rad) - gyro_bias[0] * T(interval_s)) -
         T(gravity_mps2) * mu[0] * T(yaw_sum_rad)) /
        T(sigma_mps2);
    return true;
  }
  static ceres::CostFunction* Create(double pitch_sum_rad, double yaw_sum_rad, double interval_s,
                                     double gravity_mps2, double sigma_mps2) {
    return new ceres::AutoDiffCostFunction<PitchProcessResidual, 1, 1, 1, 1, 1>(
        new PitchProcessResidual{pitch_sum_rad, yaw_sum_rad, interval_s, gravity_mps2, sigma_mps2});
  }
  double pitch_sum_rad;
  double yaw_sum_rad;
  double interval_s;
  double gravity_mps2;
  double sigma_mps2;
};

// Road-pitch gravity with the case roll taken from the lateral accelerometer instead of one
// constant: the case y axis reads f_y = omega v + omegadot x_c + g sin(phi) (+ bias), so the
// roll term g psi_dot sin(phi) of theta_dot integrates to A - vbar W - x_c H, and
//   r = (p1 - p0 + g (Y - b_g T) - k (A - vbar W - x_c H) - g mu Z) / sigma   [dimensionless]
//   A = sum omega_z f_y dt [m/s^2]; W = sum omega_z^2 dt [rad^2/s]; H = (omega_1^2 - omega_0^2) / 2
//   [rad^2/s^2] (sum omega omegadot dt, the keyframes' yaw rates); vbar = (v0 + v1) / 2 [m/s];
//   x_c [m]; mu [-] now absorbs what stays constant (the lateral bias b_y / g); Y, Z, T, b_g and
//   sigma as in PitchProcessResidual. The roll term is scaled by a gain k [-] (one per drive,
//   prior N(1, sigma_k^2)): a case whose y axis is not the car's lateral axis (a mounting the
//   model does not know, body roll the case reads otherwise) turns it down. A banked road (the roll
//   follows the bank, 0.5 deg amplitude on the default drive) otherwise tilts p by g omega dphi T:
//   0.08 m/s^2 in a 5 s turn at 0.3 rad/s with dphi = 0.5 deg.
struct PitchBankProcessResidual {
  template <typename T>
  bool operator()(const T* p0, const T* p1, const T* gyro_bias, const T* mu, const T* v0,
                  const T* v1, const T* lever, const T* gain, T* residual) const {
    const T vbar = T(0.5) * (v0[0] + v1[0]);
    const T roll_term = gain[0] * (T(yaw_lateral_sum_mps2) - vbar * T(yaw_rate_squared_sum) -
                                   lever[0] * T(yaw_rate_change));
    residual[0] =
        (p1[0] - p0[0] + T(gravity_mps2) * (T(pitch_sum_rad) - gyro_bias[0] * T(interval_s)) -
         roll_term - T(gravity_mps2) * mu[0] * T(yaw_sum_rad)) /
        T(sigma_mps2);
    return true;
  }
  static ceres::CostFunction* Create(double pitch_sum_rad, double yaw_sum_rad,
                                     double yaw_lateral_sum_mps2, double yaw_rate_squared_sum,
                                     double yaw_rate_change, double interval_s, double gravity_mps2,
                                     double sigma_mps2) {
    return new ceres::AutoDiffCostFunction<PitchBankProcessResidual, 1, 1, 1, 1, 1, 1, 1, 1, 1>(
        new PitchBankProcessResidual{pitch_sum_rad, yaw_sum_rad, yaw_lateral_sum_mps2,
                                     yaw_rate_squared_sum, yaw_rate_change, interval_s,
                                     gravity_mps2, sigma_mps2});
  }
  double pitch_sum_rad;
  double yaw_sum_rad;
  double yaw_lateral_sum_mps2;
  double yaw_rate_squared_sum;
  double yaw_rate_change;
  double interval_s;
  double gravity_mps2;
  double sigma_mps2;
};

// r = (Y - b_g T) / sigma: the pitch gyro reads its bias at a stop; Y = sum omega_y dt [rad],
// sigma = q_g sqrt(T) [rad].
struct GyroStillResidual {
  template <typename T>
  bool operator()(const T* gyro_bias, T* residual) const {
    residual[0] = (T(pitch_sum_rad) - gyro_bias[0] * T(interval_s)) / T(sigma_rad);
    return true;
  }
  static ceres::CostFunction* Create(double pitch_sum_rad, double interval_s, double sigma_rad) {
    return new ceres::AutoDiffCostFunction<GyroStillResidual, 1, 1>(
        new GyroStillResidual{pitch_sum_rad, interval_s, sigma_rad});
  }
  double pitch_sum_rad;
  double interval_s;
  double sigma_rad;
};

// The speed a GPS speed fix compares with: the signed forward speed, or its magnitude when the
// fix is unsigned (|dp| / dt between fixes cannot tell reversing from driving forward).
template <typename T>
T GpsComparableSpeed(const T& v, bool unsigned_speed) {
  using std::abs;
  return unsigned_speed ? abs(v) : v;
}

// GPS speed with its latency tau [s] (the fix describes the car tau earlier):
// r = (u((1 - w) v0 + w v1 - tau (v1 - v0) / T) - s) / sigma, v(t - tau) ~ v(t) - tau dv/dt with
// dv/dt the interval's mean acceleration; T [s] the keyframe interval; u(v) = |v| for an unsigned
// fix, v otherwise.
struct GpsSpeedLatencyResidual {
  template <typename T>
  bool operator()(const T* v0, const T* v1, const T* tau, T* residual) const {
    const T v =
        T(1.0 - weight) * v0[0] + T(weight) * v1[0] - tau[0] * (v1[0] - v0[0]) / T(interval_s);
    residual[0] = (GpsComparableSpeed(v, unsigned_speed) - T(speed_mps)) / T(sigma_mps);
    return true;
  }
  static ceres::CostFunction* Create(double weight, double interval_s, double speed_mps,
                                     double sigma_mps, bool unsigned_speed = false) {
    return new ceres::AutoDiffCostFunction<GpsSpeedLatencyResidual, 1, 1, 1, 1>(
        new GpsSpeedLatencyResidual{weight, interval_s, speed_mps, sigma_mps, unsigned_speed});
  }
  double weight;
  double interval_s;
  double speed_mps;
  double sigma_mps;
  bool unsigned_speed = false;
};

// r = (u((1 - w) v0 + w v1) - s) / sigma: GPS speed s [m/s] at a fraction w in [0, 1] of the
// keyframe interval, sigma [m/s]; u as above.
struct GpsSpeedResidual {
  template <typename T>
  bool operator()(const T* v0, const T* v1, T* residual) const {
    const T v = T(1.0 - weight) * v0[0] + T(weight) * v1[0];
    residual[0] = (GpsComparableSpeed(v, unsigned_speed) - T(speed_mps)) / T(sigma_mps);
    return true;
  }
  static ceres::CostFunction* Create(double weight, double speed_mps, double sigma_mps,
                                     bool unsigned_speed = false) {
    return new ceres::AutoDiffCostFunction<GpsSpeedResidual, 1, 1, 1>(
        new GpsSpeedResidual{weight, speed_mps, sigma_mps, unsigned_speed});
  }
  double weight;
  double speed_mps;
  double sigma_mps;
  bool unsigned_speed = false;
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

}  // namespace nav::solvers
