// Joint planar smoother over a whole drive: position, yaw, forward speed and IMU biases at
// keyframes, with the magnetometer heading offset as a global unknown, in one Ceres batch.
//
// States at keyframes t_i (every `keyframe_stride` IMU samples): p_i = (E, N) [m] in a local
// ENU frame, yaw psi_i [rad] (AngleManifold), forward speed v_i [m/s], gyro z bias bg_i
// [rad/s], forward accelerometer bias ba_i [m/s^2]. Global: heading offset h [rad]
// (AngleManifold): psi = psi_mag + h.
// Factors (IMU samples between keyframes preintegrated: G_i = sum w dt, S_i = sum a dt):
//   motion        PlanarMotionResidual    q_p sqrt(T)   non-holonomic: the car moves along psi
//   gyro          GyroYawResidual         q_g sqrt(T)
//   accelerometer SpeedProcessResidual    q_a sqrt(T)
//   bias walks    GyroBiasWalkResidual / BiasRandomWalkResidual, q_bg sqrt(T), q_ba sqrt(T)
//   GPS           GpsPositionResidual     sigma_gps HDOP, Huber; interpolated at fix time -
//                                          latency; skipped inside outage windows
//   magnetometer  MagHeadingOffsetResidual q_m / sqrt(dt_mag), Cauchy
//   zero speed    ZeroSpeedResidual at stationary keyframes
//   priors        bg_0, ba_0 (weak); without GPS p_0 and h are held at their initial values.
// The normal equations are sparse and banded in time: sparse normal Cholesky (SuiteSparse)
// solves them in time linear in the drive's length.
// Not (yet) in the graph: the lever arm x_c, the accelerometer mounting pitch, the lateral
// accelerometer, a GPS time offset, the magnetometer calibration itself.
#pragma once

#include <string>
#include <vector>

#include <ceres/solver.h>
#include <Eigen/Core>

#include "nav/solvers/solver_settings.h"

namespace nav::solvers {

inline SolverSettings JointSolverSettings() {
  SolverSettings settings;
  settings.function_tolerance = 1e-6;
  return settings;
}

struct PlanarGpsFix {
  double time_s = 0.0;
  Eigen::Vector2d enu_m = Eigen::Vector2d::Zero();
  double hdop = 1.0;  // <= 0 or NaN: taken as 1
};

struct TimeWindow {
  double start_s = 0.0;
  double end_s = 0.0;
};

struct JointSmootherInput {
  std::vector<double> time_s;              // IMU sample times, increasing
  std::vector<double> gyro_z_radps;        // vehicle-frame yaw rate
  std::vector<double> forward_accel_mps2;  // vehicle-frame forward specific force
  std::vector<double> mag_yaw_enu_rad;     // calibrated magnetic yaw (CalibratedYawEnu), or NaN
  std::vector<bool> stationary;            // per IMU sample; empty: none known
  std::vector<PlanarGpsFix> gps;
};

enum class GpsMode { kAll, kOutages, kNone };

struct JointSmootherOptions {
  int keyframe_stride = 8;  // IMU samples per keyframe interval (40 Hz -> 5 Hz)
  double motion_noise_density_m_per_sqrt_s = 0.05;
  double gyro_noise_density_radps_per_sqrt_hz = 1e-3;
  double gyro_bias_walk_radps2_per_sqrt_hz = 1e-4;
  double accel_noise_density_mps2_per_sqrt_hz = 0.02;
  double accel_bias_walk_mps3_per_sqrt_hz = 1e-3;
  double gyro_bias_prior_sigma_radps = 0.05;
  double accel_bias_prior_sigma_mps2 = 0.5;
  double mag_heading_noise_density_rad_per_sqrt_hz = 0.006;
  double mag_sample_interval_s = 0.025;
  LossSettings mag_loss{"cauchy", 2.0};
  double heading_offset_initial_rad = 0.0;  // e.g. minus the declination
  double gps_sigma_m = 2.0;                 // per axis at HDOP 1
  double gps_latency_s = 0.0;               // a fix stamped t is the position at t - latency
  LossSettings gps_loss{"huber", 2.0};
  double zero_speed_sigma_mps = 0.01;
  GpsMode gps_mode = GpsMode::kAll;
  std::vector<TimeWindow> outages;  // kOutages: GPS withheld inside these (seconds, input clock)
  // Sparse normal Cholesky; a relative cost change of 1e-6 ends the solve (the last iterations
  // of a 1e-10 tolerance move positions by well under a millimetre and cost half the time).
  SolverSettings solver = JointSolverSettings();
};

struct JointSmootherResult {
  std::vector<double> keyframe_time_s;
  std::vector<Eigen::Vector2d> position_enu_m;
  std::vector<double> yaw_enu_rad;
  std::vector<double> speed_mps;
  std::vector<double> gyro_bias_radps;
  std::vector<double> accel_bias_mps2;
  double heading_offset_rad = 0.0;
  // Marginal 2x2 covariances of position [m^2] (E, N order) at the keyframes listed in
  // covariance_keyframes (indices into keyframe_time_s); empty when not computed.
  std::vector<std::size_t> covariance_keyframes;
  std::vector<Eigen::Matrix2d> position_covariance_m2;
  std::size_t gps_factors = 0;
  std::size_t mag_factors = 0;
  ceres::Solver::Summary summary;
  Eigen::Vector2d PositionAt(double time_s) const;  // linear interpolation, clamped
  double YawAt(double time_s) const;
};

JointSmootherResult SmoothDrive(const JointSmootherInput& input,
                                const JointSmootherOptions& options);

}  // namespace nav::solvers
