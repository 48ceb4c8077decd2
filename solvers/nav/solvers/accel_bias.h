// Forward speed and accelerometer bias over a drive, by batch least squares (Ceres).
//
// States: forward speed v_i [m/s] at keyframes t_i (every `keyframe_stride` IMU samples, plus a
// keyframe at every bias-segment boundary), and accelerometer biases b_j [m/s^2].
// Factors (each whitened by the sigma given next to it):
//   process      v_{i+1} - v_i - (S_i - b_seg(i) T_i) = 0,   S_i = sum_k a_k dt_k over the IMU
//                samples of the interval (the forward accelerometer as the process),
//                T_i = t_{i+1} - t_i;  sigma = q_a sqrt(T_i) with q_a the accelerometer noise
//                density [m/s^2/sqrt(Hz)] (white noise integrated over T_i).
//   zero speed   v_i = 0 at keyframes inside detected stationary windows; sigma_zv [m/s].
//   GPS speed    (1 - w) v_i + w v_{i+1} - s_gps = 0 at each fix (linear interpolation at the
//                fix time), sigma_gps [m/s], robust loss (GPS speed spikes).
//   bias         segments: one b_j per segment, split at detected stops (kStops) or every
//                `segment_length_s` (kFixed), with a weak prior b_j ~ N(0, sigma_b0^2);
//                random walk (kRandomWalk): one b_j per keyframe interval and
//                b_{j+1} - b_j = 0 with sigma = q_b sqrt(dt), q_b [m/s^3/sqrt(Hz)].
//   non-negative optional soft constraint max(0, -v_i) / sigma_neg (the car does not reverse).
// Road pitch (when the pitch- and yaw-axis gyro series are given and `road_pitch` is on): on a
// hilly road the forward accelerometer also reads p = g sin(theta), which changes far faster
// than any chip bias (a 1 deg grade is 0.17 m/s^2). A state p_i per keyframe enters the process
// as v_{i+1} - v_i - (S_i + x_c W_i - m vbar_i Z_i - (b + (p_i + p_{i+1}) / 2) T_i)
// (W_i = sum omega_z^2 dt: the lever arm's centripetal -omega^2 x_c, 0.3 m/s^2 in a 5 m turn at
// 5 m/s; x_c one unknown per drive, prior N(0, 1 m^2); Z_i = sum omega_z dt, vbar_i the mean speed:
// a case yawed by m = sin(mounting yaw) reads m omega v of the centripetal acceleration, 0.08 m/s^2
// at 1.5 deg in a 0.3 rad/s turn at 10 m/s; one unknown per drive, prior N(0, sigma_m^2)) and
// follows the pitch gyro:
//   pitch        p_{i+1} - p_i + g (Y_i - b_g T_i) - g mu Z_i = 0,  sigma = g q_g sqrt(T) (+)
//                q_p sqrt(T)   (Y, Z integrated gyro y and z; b_g the pitch-gyro bias of the
//                segment, mu = sin(case roll): a turn seen by a rolled case tilts the y axis)
//   still gyro   Y_i - b_g T_i = 0 in stationary intervals, sigma = q_g sqrt(T_i)
//   priors       p_0 ~ N(0, sigma_p0^2) (a constant p trades with b), mu ~ N(0, sigma_mu^2)
// GPS latency (estimate_gps_latency): the GPS speed factor becomes
//   (1 - w) v_i + w v_{i+1} - tau (v_{i+1} - v_i) / T_i - s_gps, tau ~ N(0, sigma_tau^2) [s],
// because a fix describes the car tau earlier than its stamp (a 0.1 s latency at 1.5 m/s^2
// is a 0.15 m/s speed error).
// Case roll from the lateral accelerometer (roll_from_lateral_accel, with
// PitchGyroInput::lateral_accel_mps2): the roll of the pitch factor follows the road bank; the
// case y axis reads f_y = omega v + omegadot x_c + g sin(phi), so g mu Z_i becomes
// k (A_i - vbar_i W_i - x_c H_i) + g mu Z_i (A_i = sum omega_z f_y dt, H_i = (omega_{i+1}^2 -
// omega_i^2) / 2; mu then absorbs the lateral bias b_y / g; k a gain per drive, prior
// N(1, roll_gain_prior_sigma^2)): PitchBankProcessResidual.
// GPS-speed sigma (estimate_gps_speed_sigma): solved once with gps_speed_sigma_mps, then again
// with 1.4826 median |GPS-speed residual| (differenced 1 Hz fixes scatter by 0.7-0.9 m/s).
// A bias segment with neither a stop nor GPS speed in it is determined only by its prior or as a
// combination with its neighbours; the result lists segments whose posterior sigma (from
// ceres::Covariance) exceeds bias_tolerance_mps2 as unobservable.
#pragma once

#include <limits>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include <ceres/solver.h>
#include <Eigen/Core>
#include <Eigen/SparseCholesky>

#include "nav/solvers/solver_settings.h"

namespace nav::solvers {

enum class BiasModel { kStops, kFixed, kRandomWalk };
BiasModel ParseBiasModel(const std::string& name);  // "stops" | "fixed" | "random-walk"

struct SpeedFix {
  double time_s = 0.0;
  double speed_mps = 0.0;
};

// GPS speed between consecutive fixes, |p_i - p_{i-1}| / (t_i - t_{i-1}) at the midpoint time,
// for spans shorter than max_span_s [s]. A fix farther than outlier_distance_m [m] from the line
// between its neighbours (interpolated at its time; when those span less than max_span_s), and
// farther than they are from theirs, is a multipath outlier: it gives no speeds,
// the span between its neighbours does. (A median of 3 of the speeds does not remove it: one
// outlier fix makes two neighbouring spikes.) A genuine fix deviates by its noise (sqrt(1.5)
// sigma_white) plus a t^2 / 2 of acceleration: about 1 m at 2 m/s^2 over 1 s spans.
// `outlier_fixes`, when given, receives the count of fixes dropped.
std::vector<SpeedFix> SpeedsFromFixes(const std::vector<double>& time_s,
                                      const std::vector<Eigen::Vector2d>& enu_m, double max_span_s,
                                      double outlier_distance_m,
                                      std::size_t* outlier_fixes = nullptr);

struct AccelBiasInput {
  std::vector<double> time_s;              // IMU sample times, increasing
  std::vector<double> forward_accel_mps2;  // forward specific force (gravity removed)
  std::vector<bool> stationary;            // per IMU sample; empty: none known
  std::vector<SpeedFix> gps_speed;         // optional
};

// Optional gyro series for the road-pitch state, one per IMU sample: y (pitch axis) and z
// [rad/s], vehicle (case) frame.
struct PitchGyroInput {
  std::vector<double> pitch_rate_radps;
  std::vector<double> yaw_rate_radps;
  // Optional (empty: not used): the lateral (case y, left) specific force [m/s^2], one per IMU
  // sample, for the case roll of the pitch process (roll_from_lateral_accel).
  std::vector<double> lateral_accel_mps2;
};

struct AccelBiasOptions {
  BiasModel bias_model = BiasModel::kStops;
  int keyframe_stride = 4;         // IMU samples per keyframe interval (40 Hz -> 10 Hz)
  double segment_length_s = 60.0;  // kFixed
  double accel_noise_density_mps2_per_sqrt_hz = 0.02;  // includes vibration, not just the chip
  double bias_random_walk_mps3_per_sqrt_hz = 1e-3;     // kRandomWalk
  double bias_prior_sigma_mps2 = 0.5;
  double bias_tolerance_mps2 = 0.05;  // posterior sigma above this: segment unobservable
  double zero_speed_sigma_mps = 0.01;
  // GPS speed from differenced 1 Hz fixes scatters by ~0.7 m/s (0.4 m of white error per axis
  // at HDOP 1.2), so 0.2 is tight; a looser sigma moves the lever-arm fit downstream (measured:
  // docs/results.md, "Findings"; docs/solvers/speed-and-accel-bias.md).
  double gps_speed_sigma_mps = 0.2;
  // Re-estimate that sigma from the data: solve once with gps_speed_sigma_mps, take 1.4826 times
  // the median absolute GPS-speed residual (robust to outlier fixes) as the sigma, no lower than
  // gps_speed_sigma_floor_mps, and solve again (the whitened residuals then have unit scale).
  bool estimate_gps_speed_sigma = true;
  double gps_speed_sigma_floor_mps = 0.05;
  // The GPS speeds are magnitudes (|dp| / dt): compared with |v|, so a reversing car keeps v < 0
  // (the accelerometer, starting from a stop, sets the sign).
  bool gps_speed_unsigned = true;
  LossSettings gps_loss{"huber", 3.0};
  // Off by default: cars reverse (parking), and a forced v >= 0 there bends the biases and the
  // drive's globals (mu, x_c), which show as speed errors in every later turn (docs/results.md,
  // "Findings").
  bool non_negative_speed = false;
  double non_negative_sigma_mps = 0.05;
  // Road pitch (used when the gyro series are given).
  bool road_pitch = true;
  double gravity_mps2 = 9.80665;
  double gyro_noise_density_radps_per_sqrt_hz = 3e-4;  // vibration included (VN-100: 6.1e-5)
  double pitch_random_walk_mps2_per_sqrt_s = 2e-3;
  double pitch_prior_sigma_mps2 = 0.05;     // p_0
  double roll_coupling_prior_sigma = 0.05;  // mu
  double lever_prior_sigma_m = 1.0;         // x_c of the centripetal term, N(0, sigma^2)
  double mount_yaw_prior_sigma = 0.05;      // m = sin(mounting yaw) [-], N(0, sigma^2)
  // The case roll of the pitch process from the lateral accelerometer, per interval, instead of
  // the one constant mu (PitchBankProcessResidual; used when lateral_accel_mps2 is given).
  bool roll_from_lateral_accel = true;
  double roll_gain_prior_sigma = 0.5;  // k of that roll term [-], N(1, sigma^2)
  // GPS latency tau [s], estimated with a prior N(0, sigma^2).
  bool estimate_gps_latency = true;
  double gps_latency_prior_sigma_s = 0.5;
  // Posterior sigma of every bias from ceres::Covariance (SPARSE_QR). Costs about 2 s for the
  // 6000 keyframe biases of a 10-minute random-walk problem; off: sigmas NaN, none flagged.
  bool compute_covariance = true;
  SolverSettings solver;  // sparse normal Cholesky
  // Keep the speed states' posterior (AccelBiasResult::speed_posterior, for SpeedCovarianceAlong):
  // one Jacobian evaluation and one sparse LDL^T factorisation of J^T J after the solve.
  bool keep_speed_posterior = false;
  // Prior means of x_c [m] and m [-] (with lever_prior_sigma_m, mount_yaw_prior_sigma): e.g. the
  // lateral lever-arm fit's x_c and -kappa, which the lateral accelerometer determines far better
  // than this problem does (docs/solvers/lever-arm.md).
  double lever_prior_mean_m = 0.0;
  double mount_yaw_prior_mean = 0.0;
};

struct BiasSegment {
  double start_s = 0.0;
  double end_s = 0.0;
  double bias_mps2 = 0.0;
  double sigma_mps2 = 0.0;  // posterior, NaN when the covariance failed
  bool observable = true;   // false: the prior alone determines it
};

// The Gauss-Newton posterior of a solved speed problem, Sigma = H^-1 with H = J^T J the whitened
// Jacobian's information over every parameter at the solution (robust losses applied as the
// solver applies them), kept as its sparse LDL^T factor (AMD ordering: the speed states are a
// chain, the few globals add dense rows). Columns 0..speed_count-1 are the keyframe speeds.
// Var(g^T v) = g^T Sigma_vv g = G^T H^-1 G (G = g padded with zeros for the other states) by one
// sparse solve z = H^-1 G, never forming H^-1.
struct SpeedPosterior {
  Eigen::SimplicialLDLT<Eigen::SparseMatrix<double>> information;
  Eigen::Index speed_count = 0;
  // G^T Sigma_vv G for the columns of g (rows: keyframe speeds) [(m/s)^2 times g's units].
  Eigen::MatrixXd Covariance(const Eigen::MatrixXd& g) const;
};

struct AccelBiasResult {
  std::vector<double> keyframe_time_s;
  std::vector<double> speed_mps;    // per keyframe
  std::vector<BiasSegment> biases;  // per bias parameter, in time order
  std::vector<std::size_t> unobservable_segments;
  std::string message;
  // Road pitch (empty / NaN when not modelled): p per keyframe [m/s^2], the pitch-gyro bias per
  // bias segment [rad/s], mu [-]; the GPS latency [s] (NaN when not estimated).
  std::vector<double> road_gravity_mps2;
  std::vector<double> pitch_gyro_bias_radps;
  double roll_coupling = std::numeric_limits<double>::quiet_NaN();
  double lever_arm_m = std::numeric_limits<double>::quiet_NaN();  // x_c of -omega^2 x_c
  double mount_yaw = std::numeric_limits<double>::quiet_NaN();    // m of m omega v
  double gps_latency_s = std::numeric_limits<double>::quiet_NaN();
  // The GPS-speed sigma the final solve used [m/s] (estimated or the option's).
  double gps_speed_sigma_mps = std::numeric_limits<double>::quiet_NaN();
  ceres::Solver::Summary summary;
  // Set when keep_speed_posterior (shared: results stay cheap to copy).
  std::shared_ptr<const SpeedPosterior> speed_posterior;
  // Bias and speed at an arbitrary time (linear interpolation of speed, the segment's bias).
  double SpeedAt(double time_s) const;
  double BiasAt(double time_s) const;
  // Posterior covariance of the linear functionals f_c = sum_k weight(k, c) SpeedAt(time_s[k])
  // (one column of `weight` per functional, one row per time): W_v^T Sigma_vv W_v with
  // W_v(j, c) = sum_k weight(k, c) phi_j(time_s[k]), phi_j SpeedAt's interpolation weight of
  // keyframe j. Throws nav::Error without a speed_posterior or on mismatched sizes.
  Eigen::MatrixXd SpeedCovarianceAlong(const std::vector<double>& time_s,
                                       const Eigen::MatrixXd& weight) const;
};

// Stationary samples: the standard deviation of the forward accelerometer over a centred window
// of window_s below accel_std_threshold [m/s^2] and, when given, |gyro_z| below gyro_threshold.
std::vector<bool> DetectStationary(const std::vector<double>& time_s,
                                   const std::vector<double>& forward_accel_mps2,
                                   const std::vector<double>& gyro_z_radps, double window_s,
                                   double accel_std_threshold, double gyro_threshold);

// `gyro` (optional) enables the road-pitch state (with options.road_pitch).
AccelBiasResult EstimateSpeedAndBias(const AccelBiasInput& input, const AccelBiasOptions& options,
                                     const PitchGyroInput* gyro = nullptr);

}  // namespace nav::solvers
