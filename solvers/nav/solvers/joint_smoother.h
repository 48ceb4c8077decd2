// Joint planar smoother over a whole drive: position, yaw, forward speed, IMU biases and the IMU
// case's tilt at keyframes, with the constants of the car and its sensors as global unknowns, in
// one Ceres batch (docs/solvers/joint-smoother.md, "Joint smoother", has every formula).
//
// States at keyframes t_i (every `keyframe_stride` IMU samples): p_i = (E, N) [m] in a local
// ENU frame, yaw psi_i [rad] (AngleManifold), forward speed v_i [m/s], gyro z bias bg_i
// [rad/s], forward accelerometer bias ba_i [m/s^2], case tilt (theta_i, phi_i) [rad] (pitch nose
// up, roll right side down: road grade/bank + mounting pitch/roll).
// Globals: heading offset h [rad] (AngleManifold): psi = psi_mag + h; accelerometer geometry
// (x_c [m] lever arm, mu [rad] mounting yaw, b_y [m/s^2] lateral bias); mounting tilt
// (pitch, roll) [rad]; gyro x/y bias [rad/s]; GPS time offset d [s]; magnetic tilt gain k; gyro
// z scale factor s [-]; with the magnetometer error model the deviation curve (B, C, D2, E) [rad].
// Factors (IMU samples between keyframes preintegrated):
//   motion        PlanarMotionResidual    q_p sqrt(T)   non-holonomic: the car moves along psi
//   gyro          GyroYawScaledResidual   q_g sqrt(T)   (G - b T) / (1 + s), s the gyro scale
//   forward accel ForwardAccelResidual    q_a sqrt(T)   gravity through pitch, -omega^2 x_c, mu
//   lateral accel JointLateralAccelResidual q_y sqrt(T)   omega v + omegadot x_c + g sin(roll)
//   tilt          TiltProcessResidual     q_t sqrt(T)   gyro x/y, small-angle kinematics
//   road tilt     RoadTiltResidual        sigma_road    tilt scatters about the mounting tilt
//   bias walks    BiasWalkResidual (priors.h), q_bg sqrt(T), q_ba sqrt(T)
//   GPS           GpsPositionResidual     sigma_gps HDOP, Huber; interpolated at fix time -
//                                          latency - d; skipped inside outage windows
//   GPS error     GpsBiasProcessResidual  sigma_b sqrt(1 - phi^2)  with gps.bias_sigma_m > 0 only:
//                                          a Gauss-Markov b_j per fix, the GPS factor on p + b_j
//                                          (its error-state term, sigma_gps the white part)
//   magnetometer  MagHeadingResidualTilted q_m / sqrt(dt_mag), Cauchy; with the tilt error
//                                          k (theta sin(alpha) - phi cos(alpha)), k estimated
//   mag error     with mag.error on (mag_error_model.h): a Gauss-Markov disturbance d_i per
//                 keyframe, MagDisturbanceProcessResidual sigma_d sqrt(1 - phi^2), phi =
//                 exp(-T / tau), the heading factor on h + d_i + D(psi_mag) (deviation curve
//                 globals, MagTiltedDisturbedOnState) with the model's white sigma
//   zero speed    ZeroSpeedResidual at stationary keyframes
//   priors        bg_0, ba_0, the geometry, the gyro x/y bias, d (weak); without GPS p_0, h and
//                 the geometry are held at their initial values.
// The normal equations are sparse and banded in time plus a few dense global columns: sparse
// normal Cholesky (SuiteSparse) solves them in time linear in the drive's length.
// Covariances (ceres::Covariance, SPARSE_QR): every global, and the 2x2 position at every
// `covariance.position_stride`-th keyframe.
// The magnetometer calibration is in the graph only with mag.estimate_calibration (no circles
// recording): MagHeadingResidualCalibrated then takes the raw horizontal field and the globals
// hard iron c (2, in units of the initial field magnitude) and soft-iron shape (a, l21) (symmetric
// W, det 1), started from a fit on the drive's own samples. Otherwise the input is an
// already-calibrated magnetic yaw.
#pragma once

#include <cmath>
#include <cstdint>
#include <limits>
#include <string>
#include <vector>

#include <ceres/solver.h>
#include <Eigen/Core>

#include "nav/solvers/mag_calibration.h"
#include "nav/solvers/mag_error_model.h"
#include "nav/solvers/observability.h"
#include "nav/solvers/solver_settings.h"

namespace nav::solvers {

inline SolverSettings JointSolverSettings() {
  SolverSettings settings;
  settings.function_tolerance = 1e-5;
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
  // Optional (empty: not available; the states and globals they inform are then held fixed):
  std::vector<double> lateral_accel_mps2;  // vehicle-frame lateral (left) specific force
  std::vector<double> gyro_x_radps;        // roll rate (forward axis)
  std::vector<double> gyro_y_radps;        // pitch rate (left axis; nose down positive)
  // Raw horizontal magnetometer (vehicle frame) per IMU sample [T], NaN where none; needed (and
  // used instead of mag_yaw_enu_rad) with JointSmootherOptions::mag.estimate_calibration.
  std::vector<Eigen::Vector2d> mag_xy_tesla = {};
};

enum class GpsMode { kAll, kOutages, kNone };

// The options, grouped by concern (docs/solvers/joint-smoother.md, "Options").

// IMU noise: the process densities of the factors between keyframes, the bias walks and the
// priors on the first keyframe's biases.
struct JointImuNoise {
  double motion_noise_density_m_per_sqrt_s = 0.05;
  double gyro_noise_density_radps_per_sqrt_hz = 1e-3;
  double gyro_bias_walk_radps2_per_sqrt_hz = 1e-4;
  // Both accelerometer densities: nav optimise sets them from the drive's data (WindowMeanDensity
  // in optimise_pipeline.h; docs/solvers/joint-smoother.md, "Noise densities against the data");
  // these fixed values are for direct use.
  double accel_noise_density_mps2_per_sqrt_hz = 0.02;
  double accel_bias_walk_mps3_per_sqrt_hz = 1e-3;
  double lateral_accel_noise_density_mps2_per_sqrt_hz = 0.03;
  double tilt_gyro_noise_density_radps_per_sqrt_hz = 5e-4;
  double gyro_bias_prior_sigma_radps = 0.05;
  double accel_bias_prior_sigma_mps2 = 0.5;
  // Means of those priors on the first keyframe's biases (e.g. learned on another drive).
  double gyro_bias_prior_mean_radps = 0.0;
  double accel_bias_prior_mean_mps2 = 0.0;
  double zero_speed_sigma_mps = 0.01;
  double gravity_mps2 = 9.80665;
};

// GPS model: the white noise, its loss, the latency and time offset, and the GPS error states.
struct JointGpsModel {
  double sigma_m = 2.0;    // per axis at HDOP 1
  double latency_s = 0.0;  // a fix stamped t is the position at t - latency
  LossSettings loss{"huber", 2.0};
  bool estimate_delay = true;  // GPS time offset d beyond latency_s, prior d ~ N(0, sigma^2)
  double delay_prior_sigma_s = 1.0;
  // GPS error states (docs/solvers/gps-error-model.md, "GPS error states"): with bias_sigma_m > 0
  // every fix j used gets a 2D error b_j [m] (E, N), a first-order Gauss-Markov process between
  // consecutive fixes (GpsBiasProcessResidual: stationary sigma bias_sigma_m per axis, correlation
  // time bias_tau_s > 0), prior b_0 ~ N(0, bias_sigma_m^2), and the GPS factor on p + b
  // (GpsPositionResidual with the error-state term) with sigma_m then the white part of the
  // error. 0: off (the fixes independent, sigma_m their whole error).
  double bias_sigma_m = 0.0;
  double bias_tau_s = 120.0;
};

// Magnetometer model: the heading factor's density and loss, its error model and deviation
// curve, the tilt gain, and the calibration unknowns of a drive without circles.
struct JointMagModel {
  double heading_noise_density_rad_per_sqrt_hz = 0.006;
  double sample_interval_s = 0.025;
  LossSettings loss{"cauchy", 2.0};
  // Magnetometer error model (mag_error_model.h; docs/solvers/mag-error-model.md): with
  // error.sigma_rad > 0 a Gauss-Markov heading disturbance d_i per keyframe (prior
  // d_0 ~ N(0, sigma_d^2), MagDisturbanceProcessResidual between keyframes), the magnetic heading
  // factor on h + d_i, and its sigma the model's white sigma (when given) instead of
  // q_m / sqrt(dt_mag). Off (0): the factors independent with sigma q_m / sqrt(dt_mag).
  MagErrorModel error = {};
  // With the error model on: the heading-deviation curve D(psi_mag) = B sin + C cos + D2 sin 2 +
  // E cos 2 of the magnetic heading (HeadingDeviation, joint_state_factors.h) as globals
  // c = (B, C, D2, E) [rad], prior N(initial, sigma^2) per coefficient, estimated with GPS only
  // (estimate_deviation), otherwise held at deviation_initial.
  bool estimate_deviation = true;
  Eigen::Vector4d deviation_initial = Eigen::Vector4d::Zero();
  double deviation_prior_sigma_rad = 0.1;
  // Magnetic tilt gain k = tan(inclination) of MagHeadingResidualTilted. Default: held at
  // tan(66 deg) = 2.25, Boston's inclination (the lab's data and the simulator's default); set
  // tan(I) of a world magnetic model elsewhere, 0 switches the tilt correction off. Estimating it
  // (prior k +- sigma) works with a good calibration on hilly roads but is not the default: with
  // a poor calibration k grows to turn the calibration's heading errors into tilt, in more
  // iterations (measured: docs/solvers/joint-smoother.md, the globals' table).
  bool estimate_tilt_gain = false;
  double tilt_gain_initial = 2.2460367739;  // tan(66 deg)
  double tilt_gain_prior_sigma = 0.5;
  // Magnetometer calibrated from the drive itself (no circles recording): the heading factors
  // take input.mag_xy_tesla through the calibration globals (MagHeadingResidualCalibrated),
  // started from calibration_initial (e.g. FitMagEllipse on the drive's own samples; its
  // field_tesla F0 > 0 scales the hard iron), with weak priors about it: hard iron sigma as a
  // fraction of F0, shape (a, l21) sigma dimensionless. mag_yaw_enu_rad is then not used.
  bool estimate_calibration = false;
  MagCalibration2d calibration_initial = {};
  double hard_iron_prior_sigma_fraction = 0.5;
  double soft_iron_prior_sigma = 0.5;
  // Observability tolerances of the calibration from the magnetic heading factors alone (at the
  // solved trajectory): hard iron as a fraction of F0 (1 %, the target), shape dimensionless.
  double hard_iron_tolerance_fraction = 0.01;
  double soft_iron_tolerance = 0.01;
};

// The car's and the sensors' constants: initial values and priors of the globals (the GPS
// latency and the tilt gain are in their models), and which of them are estimated.
struct JointGlobalPriors {
  double heading_offset_initial_rad = 0.0;  // e.g. minus the declination
  // Tilt and accelerometer geometry (need gyro x/y and the lateral accelerometer respectively).
  bool estimate_tilt = true;
  bool estimate_accel_geometry = true;              // x_c, mounting yaw, lateral accel bias
  double road_tilt_sigma_rad = 5.0 * M_PI / 180.0;  // road grade/bank per keyframe about 0
  double lever_arm_initial_m = 0.0;
  double lever_arm_prior_sigma_m = 1.0;
  double mount_yaw_initial_rad = 0.0;
  double mount_yaw_prior_sigma_rad = 0.1;
  double lateral_bias_initial_mps2 = 0.0;
  double lateral_bias_prior_sigma_mps2 = 0.5;
  Eigen::Vector2d mount_tilt_initial_rad = Eigen::Vector2d::Zero();        // pitch, roll
  Eigen::Vector2d tilt_gyro_bias_initial_radps = Eigen::Vector2d::Zero();  // gyro x, y
  double tilt_gyro_bias_prior_sigma_radps = 0.05;
  // Gyro z scale factor s (reading = (1 + s) true + bias), a global in every gyro factor
  // (GyroYawScaledResidual), prior s ~ N(gyro_scale_initial, gyro_scale_prior_sigma^2);
  // estimated with GPS only (without, the magnetometer's slow errors and the turns would trade),
  // otherwise held at gyro_scale_initial.
  bool estimate_gyro_scale = true;
  double gyro_scale_initial = 0.0;
  double gyro_scale_prior_sigma = 0.05;
};

// Covariances after the solve: every global, and the position at every stride-th keyframe
// (0: no positions). Off for repeated solves (outage metrics, sweeps). Each position block costs
// a pass over the whole factor (docs/benchmarks.md), hence one every 10 s, and at most
// position_max_blocks over the drive (the stride widens on long drives), so the cost stays
// linear in the drive's length.
struct JointCovarianceOptions {
  bool compute = true;
  int position_stride = 50;  // 10 s at 5 Hz keyframes
  int position_max_blocks = 200;
};

// The solve: which GPS is used, what is held, and the solver's settings.
struct JointSolveOptions {
  GpsMode gps_mode = GpsMode::kAll;
  std::vector<TimeWindow> outages;  // kOutages: GPS withheld inside these (seconds, input clock)
  // Sparse normal Cholesky; a relative cost change of 1e-5 ends the solve (the last iterations
  // of a smaller tolerance move positions by well under a millimetre and cost half the time).
  SolverSettings settings = JointSolverSettings();
  // Every global held at its initial value, none estimated. WithGlobalsHeld sets the initial
  // values and this from an earlier solve: GPS-free dead reckoning "with the constants it
  // learned" (a short GPS stretch cannot pin the GPS time offset or the heading offset:
  // docs/solvers/dead-reckoning.md, "GPS-free dead reckoning").
  bool hold_globals = false;
  // A reduced problem (needs a warm start): only the keyframes inside these windows (seconds,
  // input clock) are free, with their tilt, and the GPS error states; every other block (the
  // rest of the trajectory, the globals) is held at the warm start's values. Ceres drops the
  // factors between held blocks, so a solve costs what the windows hold. Empty: all free.
  std::vector<TimeWindow> free_windows;
  // false: no solve, the result is the initial guess (or the warm start) with its
  // factor_families, e.g. the factors evaluated at a simulator's truth given as the warm start.
  bool run = true;
  // After the solve, JointSmootherResult::log_evidence (for choosing the parameters of the GPS
  // error model and the gyro bias walk; costs a sparse LDL^T factorisation of J^T J).
  bool compute_log_evidence = false;
};

struct JointSmootherOptions {
  int keyframe_stride = 8;  // IMU samples per keyframe interval (40 Hz -> 5 Hz)
  JointImuNoise imu;
  JointGpsModel gps;
  JointMagModel mag;
  JointGlobalPriors globals;
  JointCovarianceOptions covariance;
  JointSolveOptions solve;
};

// One global unknown with its marginal standard deviation and 95 % interval (value +- 1.96
// sigma); sigma NaN when the covariance was not computed or the parameter was held fixed.
struct JointGlobalEstimate {
  std::string name;
  std::string unit;
  double value = 0.0;
  double sigma = 0.0;
  double ci95_low = 0.0;
  double ci95_high = 0.0;
  bool estimated = true;  // false: held at its initial value (no data for it)
};

// The globals of JointSmootherResult::globals, in their order (the calibration's four last).
enum class JointGlobal : std::uint8_t {
  kHeadingOffset,     // h [rad]: psi = psi_mag + h
  kLeverArm,          // x_c [m]
  kMountYaw,          // mu [rad]
  kLateralAccelBias,  // b_y [m/s^2]
  kMountPitch,        // [rad]
  kMountRoll,         // [rad]
  kGyroXBias,         // [rad/s]
  kGyroYBias,         // [rad/s]
  kGpsLatency,        // [s], the configured latency plus the estimated time offset d
  kMagTiltGain,       // k = tan(inclination) [-]
  kGyroZScale,        // s [-]
  kMagDeviationB,     // deviation curve coefficients [rad]
  kMagDeviationC,
  kMagDeviationD,
  kMagDeviationE,
  kMagHardIronX,  // [T], with mag.estimate_calibration only
  kMagHardIronY,
  kMagSoftIronA,  // [-]
  kMagSoftIronL21,
};

// The fixed globals (heading_offset .. mag_deviation_e) with their names and units, at 0, not
// estimated, sigma NaN.
std::vector<JointGlobalEstimate> JointGlobalTable();

// One factor family's whitened residuals at the solution: RMS of residual / sigma over its rows
// (robust losses not applied), about 1 when the family's sigma fits the data.
struct JointFactorFamily {
  std::string name;  // motion, gyro, gyro_bias_walk, accel_bias_walk, forward_accel, ...
  std::size_t rows = 0;
  double rms_whitened = std::numeric_limits<double>::quiet_NaN();
};

struct JointSmootherResult {
  std::vector<double> keyframe_time_s;
  std::vector<Eigen::Vector2d> position_enu_m;
  std::vector<double> yaw_enu_rad;
  std::vector<double> speed_mps;
  std::vector<double> gyro_bias_radps;
  std::vector<double> accel_bias_mps2;
  std::vector<double> pitch_rad;  // case tilt, see above
  std::vector<double> roll_rad;
  // Every global in JointGlobal's order (heading_offset, lever_arm_x_c, mount_yaw,
  // lateral_accel_bias, mount_pitch, mount_roll, gyro_x_bias, gyro_y_bias, gps_latency,
  // mag_tilt_gain, gyro_z_scale, mag_deviation_b, _c, _d, _e; then, with
  // mag.estimate_calibration only, mag_hard_iron_x, mag_hard_iron_y, mag_soft_iron_a,
  // mag_soft_iron_l21), with intervals: the one store of the globals' values (Global() reads
  // one). gps_latency is the options' gps.latency_s plus the estimated time offset.
  // Default-constructed: the fixed globals at 0, not estimated (JointGlobalTable).
  std::vector<JointGlobalEstimate> globals = JointGlobalTable();
  std::string covariance_message;  // empty when the covariances were computed (or not asked)
  // Marginal 2x2 covariances of position [m^2] (E, N order) at the keyframes listed in
  // covariance_keyframes (indices into keyframe_time_s); empty when not computed.
  std::vector<std::size_t> covariance_keyframes;
  std::vector<Eigen::Matrix2d> position_covariance_m2;
  std::size_t gps_factors = 0;
  std::size_t mag_factors = 0;
  ceres::Solver::Summary summary;
  // With mag.estimate_calibration: the calibration as estimated (F = the initial F0), appended to
  // `globals` as mag_hard_iron_x, mag_hard_iron_y [T], mag_soft_iron_a, mag_soft_iron_l21 [-];
  // and which of them (and the heading offset) the magnetic heading factors determine at the
  // solved trajectory (AnalyseObservability; tolerances in the options).
  MagCalibration2d mag_calibration = {};
  ObservabilityReport mag_observability = {};
  // Scatter of the magnetic heading residuals wrap(psi_i - psi_mag - h) at the solution: their
  // RMS about their median [rad] (the tilt term left out; NaN without magnetometer factors), how
  // far the calibrated magnetometer really is from the smoothed heading. An RMS, not a robust
  // scale: the slow excursions of a poor calibration are what matter once GPS is gone, and a
  // median absolute deviation ignores them (docs/results.md, "Findings").
  double mag_heading_scatter_rad = std::numeric_limits<double>::quiet_NaN();
  // Lag-one autocorrelation of those residuals (consecutive keyframes with a magnetometer
  // heading; NaN with fewer than 3): near 0 for white magnetometer noise, near 1 for the slow,
  // heading-dependent errors of a calibration that does not fit (OptimiseSettings::
  // mag_reweight_correlation).
  double mag_heading_lag1_correlation = std::numeric_limits<double>::quiet_NaN();
  // The magnetic heading residual wrap(psi_i - psi_mag_i - h) per keyframe [rad] at the solution
  // (disturbance and tilt term left out; NaN without a magnetometer heading): the series
  // FitMagErrorModel learns the magnetometer error model from.
  std::vector<double> mag_heading_residual_rad;
  // The magnetometer error model solved with (options.mag.error) and its disturbance d_i per
  // keyframe [rad] (empty when the model is off).
  MagErrorModel mag_error = {};
  std::vector<double> mag_disturbance_rad;
  // GPS error states (JointSmootherOptions::gps.bias_sigma_m > 0): b_j [m] (E, N) of each fix
  // used, at the fix's stamp (input clock), increasing; empty when off. gps_bias_tau_s: the
  // options' gps.bias_tau_s (GpsBiasAt's decay outside the states).
  std::vector<double> gps_bias_stamp_s;
  std::vector<Eigen::Vector2d> gps_bias_enu_m;
  double gps_bias_tau_s = 0.0;
  // With solve.compute_log_evidence: the Laplace approximation of the log evidence of the noise
  // model, ln p(data | model) up to a constant the searched parameters do not change,
  // -C(x*) - 1/2 ln det(J^T J) - sum ln sigma over the rows whose sigma a search changes (GPS, GPS
  // error states, gyro bias walk) (C the Ceres cost at the solution; with solve off, the minimum
  // of the Gauss-Newton model about the warm start; docs/solvers/gps-error-model.md, "GPS error
  // states"); NaN when not asked or J^T J is singular. Compare it only between solves of the same
  // input and keyframes.
  double log_evidence = std::numeric_limits<double>::quiet_NaN();
  // The IMU, magnetometer and zero-speed factor families with rows in the problem, in the order
  // motion, gyro, gyro_bias_walk, accel_bias_walk, forward_accel, lateral_accel, tilt, road_tilt,
  // magnetic_heading, zero_speed (docs/solvers/joint-smoother.md, "Noise densities against the
  // data"); the GPS factors' whitened residuals are GpsFixResidual / (sigma_gps HDOP).
  std::vector<JointFactorFamily> factor_families;
  // A global's value, estimate (throws nav::Error when the result has no such global: the
  // calibration's without mag.estimate_calibration), and the deviation curve (B, C, D2, E) [rad].
  double Global(JointGlobal global) const { return GlobalEstimate(global).value; }
  const JointGlobalEstimate& GlobalEstimate(JointGlobal global) const;
  JointGlobalEstimate& GlobalEstimate(JointGlobal global);
  Eigen::Vector4d MagDeviation() const;
  Eigen::Vector2d PositionAt(double time_s) const;  // linear interpolation, clamped
  // Where a GPS fix stamped `fix_stamp_s` puts the antenna: PositionAt(stamp - the gps_latency
  // global). Use it to compare with GPS fixes; PositionAt for truth at the same instant.
  Eigen::Vector2d PositionReportedAt(double fix_stamp_s) const;
  double YawAt(double time_s) const;
  // The GPS error at a fix stamp as the smoother predicts it: linear interpolation of
  // gps_bias_enu_m between states (across a gap too), and before the first / after the last
  // state that state's value decaying as the Gauss-Markov mean, b exp(-|dt| / tau); zero when
  // there are no error states.
  Eigen::Vector2d GpsBiasAt(double fix_stamp_s) const;
  // What the GPS would read at a fix stamp: PositionReportedAt(stamp) + GpsBiasAt(stamp) (the
  // position alone without error states). Compare GPS fixes with this.
  Eigen::Vector2d GpsReadingAt(double fix_stamp_s) const;
  // What the smoother leaves of a fix as its white error [m] (E, N): GpsReadingAt(stamp) - z
  // (the GPS factor's residual times its sigma, no robust loss).
  Eigen::Vector2d GpsFixResidual(const PlanarGpsFix& fix) const;
};

JointSmootherResult SmoothDrive(const JointSmootherInput& input,
                                const JointSmootherOptions& options);

// The same problem warm-started from `start`, an earlier solve of the same input and keyframes
// (e.g. the all-GPS solve, when re-solving with GPS withheld in outages): every state and global
// that the problem estimates begins at its value in `start` instead of the initial guess (held
// ones keep their options' values). The problem is the same, so is its minimum where it has one;
// the solve takes fewer iterations. Throws nav::Error if `start` has other keyframes.
JointSmootherResult SmoothDrive(const JointSmootherInput& input,
                                const JointSmootherOptions& options,
                                const JointSmootherResult& start);
// The options with every global of `learned` as its initial value and held there (GPS time
// offset and gyro scale included: gps.latency_s = the learned gps_latency, not re-estimated), and
// the magnetometer: with learned.mag_error on, that error model (its learned weight); otherwise
// the magnetic heading noise density raised to learned.mag_heading_scatter_rad where that is
// larger (sigma = q / sqrt(dt_mag), so q = scatter sqrt(dt_mag)): without GPS nothing else tells
// a poorly calibrated magnetometer's slow heading errors from turns.
JointSmootherOptions WithGlobalsHeld(JointSmootherOptions options,
                                     const JointSmootherResult& learned);

}  // namespace nav::solvers
