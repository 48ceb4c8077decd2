// Lever arm x_c of the IMU ahead of the vehicle's centre of rotation, by robust least squares.
//
// The lateral specific force at a point x_c ahead of the rotation centre of a car that does not
// slip sideways (lab report, section "x_c Estimation"), read by a slightly yawed case on a tilted
// road:
//   y_obs = omega * Xdot + omegadot * x_c + b_y + kappa x_obs + g sin(road roll) + noise
//   y_obs    lateral accelerometer [m/s^2] (vehicle frame, y left)
//   omega    yaw rate [rad/s]; omegadot its derivative [rad/s^2]
//   Xdot     forward speed [m/s] (e.g. from the accelerometer-bias problem)
//   b_y      lateral accelerometer bias [m/s^2], estimated with x_c
//   kappa    -sin(mounting yaw), x_obs the forward accelerometer
//   road roll: from the high-passed roll-gyro integral with estimated gains (AddRoadTiltRegressors)
// Every term is its mean over the window of the omegadot central difference (which is exactly
// omegadot's window mean), so the equation holds for the filtered quantities. Residual per
// sample whitened by a per-sample sigma and robustified (Huber by default) against pot holes and
// kerbs; sigma is the datasheet's density / sqrt(dt) raised to the residuals' robust scatter
// (the car's vibration; EstimateLeverArm). The covariance is a Newey-West
// sandwich (the residuals are correlated over tens of seconds), so the 95 % interval
// x_c +- 1.96 sigma reflects the actual scatter, not the datasheet noise; the speed's own
// posterior covariance can be added to it (errors in variables: LeverArmSpeedSensitivity,
// AddSpeedCovariance). x_c is unobservable when omegadot never varies (steady turning), and the
// report says so. docs/solvers/lever-arm.md.
#pragma once

#include <limits>
#include <optional>
#include <string>
#include <vector>

#include <ceres/autodiff_cost_function.h>
#include <ceres/solver.h>
#include <Eigen/Core>

#include "nav/solvers/observability.h"
#include "nav/solvers/solver_settings.h"

namespace nav::solvers {

struct LeverArmSample {
  double yaw_rate_radps = 0.0;       // omega
  double yaw_accel_radps2 = 0.0;     // omegadot
  double forward_speed_mps = 0.0;    // Xdot
  double lateral_accel_mps2 = 0.0;   // y_obs
  double forward_accel_mps2 = 0.0;   // x_obs (mounting-yaw coupling; 0: term unused)
  double yaw_rate_speed_mps2 = 0.0;  // omega Xdot (the centripetal term)
  // Road-tilt regressors (AddRoadTiltRegressors; 0: terms unused): g times the high-passed
  // integrals of the case x and z gyros [m/s^2] (road bank, and the case's pitch reading yaw rate
  // as roll rate).
  double roll_gravity_mps2 = 0.0;
  double heading_gravity_mps2 = 0.0;
  // High-passed integral of gyro_z times the road's forward gravity p = g sin(grade) [rad m/s^2]:
  // the roll gyro reads yaw rate times the grade.
  double grade_turn_mps2 = 0.0;
};

// Samples from time series at one rate: omegadot by a central difference over +-half_window
// samples, omegadot[k] = (omega[k+h] - omega[k-h]) / (t[k+h] - t[k-h]) (h >= 1; a wider window
// trades noise for bandwidth), and y_obs, x_obs and omega Xdot as their trapezoid means over
// [t[k-h], t[k+h]] (NaN when a non-finite sample is inside); yaw_rate_radps and
// forward_speed_mps are the centre sample's. The first and last h samples are left out. Throws
// nav::Error on mismatched sizes or decreasing times (or an empty window).
std::vector<LeverArmSample> LeverArmSamplesFromSeries(const std::vector<double>& time_s,
                                                      const std::vector<double>& yaw_rate_radps,
                                                      const std::vector<double>& forward_speed_mps,
                                                      const std::vector<double>& lateral_accel_mps2,
                                                      int half_window);
// The same with the forward accelerometer x_obs for the mounting-yaw term.
std::vector<LeverArmSample> LeverArmSamplesFromSeries(const std::vector<double>& time_s,
                                                      const std::vector<double>& yaw_rate_radps,
                                                      const std::vector<double>& forward_speed_mps,
                                                      const std::vector<double>& lateral_accel_mps2,
                                                      const std::vector<double>& forward_accel_mps2,
                                                      int half_window);

// Fills the road-tilt regressors of samples made by LeverArmSamplesFromSeries with the same
// series and half window: with Phi(t) = int gyro_x dt and Psi(t) = int gyro_z dt (trapezoid),
// each minus its centred mean over +-highpass_half_s (which removes a constant gyro bias' ramp and
// the slow part the constant b_y takes), roll_gravity = g Phi_hp and heading_gravity = g Psi_hp,
// averaged over each sample's window. Throws nav::Error on mismatched sizes.
void AddRoadTiltRegressors(const std::vector<double>& time_s,
                           const std::vector<double>& gyro_x_radps,
                           const std::vector<double>& gyro_z_radps, int half_window,
                           double highpass_half_s, double gravity_mps2,
                           std::vector<LeverArmSample>* samples);
// The same with the road's forward gravity p per IMU sample [m/s^2] (NaN: 0) for grade_turn, the
// high-passed integral of gyro_z p.
void AddRoadTiltRegressors(const std::vector<double>& time_s,
                           const std::vector<double>& gyro_x_radps,
                           const std::vector<double>& gyro_z_radps,
                           const std::vector<double>& road_gravity_mps2, int half_window,
                           double highpass_half_s, double gravity_mps2,
                           std::vector<LeverArmSample>* samples);

// r = (y_obs - b_y - omega Xdot - omegadot x_c - kappa x_obs - t_0 R_phi - t_1 R_psi - t_2 R_p)
//     / sigma   [dimensionless], R_phi / R_psi / R_p the road-tilt regressors (roll_gravity,
// heading_gravity, grade_turn). Parameter blocks: x_c (1) [m], b_y (1) [m/s^2], kappa (1) [-],
// t_0..1 (2) [-], t_2 (1) [-]; sigma [m/s^2] > 0.
struct LateralAccelResidual {
  template <typename T>
  bool operator()(const T* x_c, const T* b_y, const T* kappa, const T* tilt, const T* grade,
                  T* residual) const {
    residual[0] =
        (T(sample.lateral_accel_mps2) - b_y[0] - T(sample.yaw_rate_speed_mps2) -
         T(sample.yaw_accel_radps2) * x_c[0] - T(sample.forward_accel_mps2) * kappa[0] -
         T(sample.roll_gravity_mps2) * tilt[0] - T(sample.heading_gravity_mps2) * tilt[1] -
         T(sample.grade_turn_mps2) * grade[0]) /
        T(sigma_mps2);
    return true;
  }
  static ceres::CostFunction* Create(const LeverArmSample& sample, double sigma_mps2) {
    return new ceres::AutoDiffCostFunction<LateralAccelResidual, 1, 1, 1, 1, 2, 1>(
        new LateralAccelResidual{sample, sigma_mps2});
  }
  LeverArmSample sample;
  double sigma_mps2;
};

struct LeverArmOptions {
  // Lateral accelerometer white-noise density [m/s^2/sqrt(Hz)] (VN-100: 0.14 mg/sqrt(Hz)) and
  // the sample interval [s].
  double accel_noise_density_mps2_per_sqrt_hz = 1.4e-3;
  double sample_interval_s = 0.025;
  LossSettings loss{"huber", 3.0};
  // Refits with sigma = max(datasheet sigma, 1.4826 median |residual|) until it changes by less
  // than 10 %, at most this many (0: the datasheet sigma only).
  int noise_sigma_passes = 3;
  // Samples slower than this are left out (at rest the equation carries no x_c information and
  // the speed estimate is least reliable).
  double min_speed_mps = 1.0;
  double initial_x_c_m = 0.0;
  double initial_b_y_mps2 = 0.0;
  // Mounting-yaw coupling kappa estimated (held at 0 when off or when every x_obs is 0).
  bool estimate_mount_yaw = true;
  // Road-tilt gains t estimated (held at 0 when off or when every regressor is 0).
  bool estimate_road_tilt = true;
  // Newey-West bandwidth of the sandwich covariance [s] (> 0): the residuals' correlation time
  // (speed errors of problem 3 last tens of seconds).
  double hac_bandwidth_s = 20.0;
  // Observability tolerances: x_c [m], b_y [m/s^2], kappa [-], road tilt gains [-].
  double x_c_tolerance_m = 0.05;
  double b_y_tolerance_mps2 = 0.05;
  double kappa_tolerance = 0.02;
  double road_tilt_tolerance = 0.5;  // t [-]
  SolverSettings solver = DenseSolverSettings();
};

struct LeverArmResult {
  double x_c_m = 0.0;
  double b_y_mps2 = 0.0;
  double kappa = 0.0;  // -sin(mounting yaw); 0 when not estimated
  // Road-tilt gains (t_0 about 1: the roll angle's gravity; t_1 about sin(case pitch)); 0 when
  // not estimated.
  Eigen::Vector2d road_tilt = Eigen::Vector2d::Zero();
  double grade_turn = 0.0;  // t_2 (about -t_0); 0 when not estimated
  // Sandwich (Newey-West) covariance of (x_c, b_y); empty when rank deficient.
  std::optional<Eigen::Matrix2d> covariance;
  double kappa_sigma = std::numeric_limits<double>::quiet_NaN();
  Eigen::Vector2d road_tilt_sigma =
      Eigen::Vector2d::Constant(std::numeric_limits<double>::quiet_NaN());
  // sigma(x_c) of the sandwich over the naive i.i.d. sigma (sqrt of variance factor times the
  // Gauss-Newton covariance): how much the residuals' correlation widens the interval.
  double x_c_sigma_inflation = std::numeric_limits<double>::quiet_NaN();
  std::string covariance_message;
  double x_c_ci95_low_m = 0.0;  // x_c -+ 1.96 sigma (NaN without a covariance)
  double x_c_ci95_high_m = 0.0;
  double variance_factor = 1.0;
  // The per-sample sigma the fit weighted with [m/s^2] (the loss' scale), and 1.4826 median
  // |residual| of its unweighted residuals [m/s^2].
  double noise_sigma_mps2 = std::numeric_limits<double>::quiet_NaN();
  double residual_robust_sigma_mps2 = std::numeric_limits<double>::quiet_NaN();
  // d(x_c, b_y) / d(omega Xdot)_i of the fit, one per input sample (0 for samples left out), for
  // the speed's errors-in-variables covariance (LeverArmSpeedSensitivity); empty without a
  // covariance.
  std::vector<Eigen::Vector2d> centripetal_influence;
  // The speed's propagated covariance of (x_c, b_y) (AddSpeedCovariance; zero until added) and
  // sigma(x_c) of the sandwich alone.
  Eigen::Matrix2d speed_covariance = Eigen::Matrix2d::Zero();
  double x_c_sandwich_sigma_m = std::numeric_limits<double>::quiet_NaN();
  std::size_t samples_used = 0;
  ObservabilityReport observability;
  ceres::Solver::Summary summary;
};

LeverArmResult EstimateLeverArm(const std::vector<LeverArmSample>& samples,
                                const LeverArmOptions& options);

// Errors in variables: the fit treats the speed Xdot as known, but it is an estimate with a
// posterior covariance Sigma_v (the speed problem's). A speed error dv_k at the series sample k
// moves the centripetal window means c_i = mean(omega Xdot) by dc_i = sum_k D_ik dv_k, D_ik =
// omega_k's trapezoid weight in window i (dt_{k-1} [k > a] + dt_k [k < b]) / (2 (t_b - t_a)), and
// the estimate by d(x_c, b_y) = sum_i u_i dc_i with u_i = centripetal_influence (the linearised
// M-estimator: u_i = psi'(r_i) [B^-1 j_i]_{x_c, b_y} / sigma). Returns the N x 2 sensitivity
// S(k, :) = sum_i u_i D_ik of (x_c, b_y) to the speed series given to LeverArmSamplesFromSeries
// (same time_s, yaw rate and half window); then Cov_v(x_c, b_y) = S^T Sigma_v S. Throws nav::Error
// on mismatched sizes or a fit without influences.
Eigen::MatrixXd LeverArmSpeedSensitivity(const std::vector<double>& time_s,
                                         const std::vector<double>& yaw_rate_radps, int half_window,
                                         const LeverArmResult& fit);

// Adds the speed's propagated covariance (S^T Sigma_v S above) to the fit's sandwich covariance
// (independent error sources: the lateral accelerometer and gyro against the speed problem's
// forward accelerometer and GPS) and widens the 95 % interval to x_c -+ 1.96 sqrt(C_00). No-op
// without a covariance.
void AddSpeedCovariance(const Eigen::Matrix2d& speed_covariance, LeverArmResult* fit);

// What the fitted model leaves of one sample's lateral acceleration [m/s^2], unweighted:
//   y_obs - b_y - kappa x_obs - omega Xdot - omegadot x_c
// (the road-tilt terms stay in: the caller reads the road's lateral gravity from it).
double LateralAccelLeft(const LeverArmResult& fit, const LeverArmSample& sample);

// The report's closed form, for comparison: mean over samples of
//   x_c = (y_obs - omega Xdot) / omegadot
// (samples with |omegadot| below min_abs_yaw_accel left out; fragile where omegadot ~ 0).
double LeverArmMeanOfRatio(const std::vector<LeverArmSample>& samples, double min_abs_yaw_accel);

}  // namespace nav::solvers
