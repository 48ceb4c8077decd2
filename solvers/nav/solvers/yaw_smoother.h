// Yaw and gyro bias over a drive from the gyro and a calibrated magnetometer (Ceres batch).
//
// States at keyframes t_i (every `keyframe_stride` IMU samples): yaw psi_i [rad] (ENU, on the
// AngleManifold) and gyro z bias b_i [rad/s].
// Factors:
//   gyro       wrap(psi_{i+1} - psi_i - (G_i - b_i T_i)) / sigma_g,  G_i = sum w_k dt_k [rad],
//              T_i = t_{i+1} - t_i, sigma_g = q_g sqrt(T_i), q_g the gyro angle random walk
//              density [rad/s/sqrt(Hz)] (white rate noise integrated over T_i).
//   bias walk  (b_{i+1} - b_i) / (q_b sqrt(T_i)), q_b [rad/s^2/sqrt(Hz)].
//   bias prior b_0 / sigma_b0 (weak).
//   magnetic   wrap(psi_i - (psi_mag_i + offset)) / sigma_m at keyframes with a magnetometer
//              heading, sigma_m = q_m / sqrt(dt_mag) from the heading noise density q_m
//              [rad/sqrt(Hz)] and the magnetometer sample interval; robust loss (Cauchy by
//              default: magnetic disturbances near bridges, trucks and rails are large).
//              `offset` = declination + mounting yaw, given (GPS would be needed to learn it).
// Magnetometer error model (options.mag_error on, mag_error_model.h): a Gauss-Markov disturbance
// d_i per keyframe, the magnetic factor wrap(psi_i - (psi_mag_i + offset) - d_i) / sigma_w
// (MagHeadingDisturbedResidual), d_0 / sigma_d and (d_{i+1} - phi d_i) / sqrt(q), phi =
// exp(-T_i / tau), q = sigma_d^2 (1 - phi^2) (MagDisturbanceProcessResidual).
// Gyro z scale factor (estimate_gyro_scale): a global s in every gyro factor,
// wrap(psi_{i+1} - psi_i - (G_i - b_i T_i) / (1 + s)) / sigma_g (GyroYawScaledResidual), prior
// s ~ N(gyro_scale_initial, sigma_s^2); otherwise held at gyro_scale_initial.
// All angle differences are wrapped (NormalizeAngle), so a drive through +-pi is seamless.
#pragma once

#include <string>
#include <vector>

#include <ceres/solver.h>

#include "nav/solvers/mag_error_model.h"
#include "nav/solvers/solver_settings.h"

namespace nav::solvers {

struct YawSmootherInput {
  std::vector<double> time_s;        // IMU sample times, increasing
  std::vector<double> gyro_z_radps;  // vehicle-frame yaw rate (z up, left turn positive)
  // Magnetic yaw per IMU sample (ENU, from CalibratedYawEnu), NaN where there is none.
  std::vector<double> mag_yaw_enu_rad;
};

struct YawSmootherOptions {
  int keyframe_stride = 4;
  double gyro_noise_density_radps_per_sqrt_hz = 1e-3;  // includes vibration
  double gyro_bias_walk_radps2_per_sqrt_hz = 1e-4;
  double gyro_bias_prior_sigma_radps = 0.05;
  double mag_heading_noise_density_rad_per_sqrt_hz = 0.006;  // ~2 deg per 40 Hz sample
  double mag_sample_interval_s = 0.025;
  double heading_offset_rad = 0.0;  // declination + mounting yaw: yaw = mag yaw + offset
  LossSettings mag_loss{"cauchy", 2.0};
  SolverSettings solver;         // sparse normal Cholesky
  MagErrorModel mag_error = {};  // off: independent magnetic factors of the density's sigma
  bool estimate_gyro_scale = false;
  double gyro_scale_initial = 0.0;  // s: reading = (1 + s) true + bias [-]
  double gyro_scale_prior_sigma = 0.05;
};

// Without any magnetometer heading the first yaw is held at 0 (yaw is then relative).
struct YawSmootherResult {
  std::vector<double> keyframe_time_s;
  std::vector<double> yaw_enu_rad;      // per keyframe, in [-pi, pi)
  std::vector<double> gyro_bias_radps;  // per keyframe
  std::size_t mag_factors = 0;
  double gyro_scale = 0.0;                       // s as estimated (or held)
  std::vector<double> mag_disturbance_rad;       // d_i per keyframe (empty: model off)
  std::vector<double> mag_heading_residual_rad;  // wrap(psi_i - psi_mag_i - offset), NaN: none
  ceres::Solver::Summary summary;
  // Yaw at any time: linear interpolation of the wrapped difference between the neighbouring
  // keyframes (clamped at the ends).
  double YawAt(double time_s) const;
};

YawSmootherResult SmoothYaw(const YawSmootherInput& input, const YawSmootherOptions& options);

}  // namespace nav::solvers
