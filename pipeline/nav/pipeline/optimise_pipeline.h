// The chain of Ceres problems `nav optimise` and `nav compare` run on a circles recording and a
// drive (docs/solvers/optimise.md):
//   1. magnetometer calibration on the circles (2D, horizontal components), started from the
//      closed-form (report) calibration,
//   2. yaw + gyro bias (gyro and calibrated magnetometer),
//   3. forward speed + accelerometer bias segments (stops, GPS speed),
//   4. lever arm x_c (lateral accelerometer, yaw rate, the speed of 3),
//   5. the joint planar smoother (GPS: all / outages / none).
// Inputs and series are kept so a caller can re-solve the joint smoother (e.g. with GPS outages).
// Without a circles recording (RunOptimisePipeline(drive, settings)) step 1 runs on the drive's
// own horizontal magnetometer samples and the joint smoother refines that calibration as global
// unknowns (solvers::JointSmootherOptions::mag.estimate_calibration).
#pragma once

#include <cmath>
#include <optional>
#include <string>
#include <vector>

#include "nav/closed_form/magnetometer.h"
#include "nav/core/drive.h"
#include "nav/pipeline/learned_constants.h"
#include "nav/solvers/accel_bias.h"
#include "nav/solvers/gps_error_model.h"
#include "nav/solvers/gyro_bias_walk.h"
#include "nav/solvers/joint_smoother.h"
#include "nav/solvers/lever_arm.h"
#include "nav/solvers/mag_calibration.h"
#include "nav/solvers/mag_error_model.h"
#include "nav/solvers/yaw_smoother.h"

namespace nav::pipeline {

struct OptimiseSettings {
  std::string mag_fit = "auto";
  double mag_noise_density = 1.4e-8;  // [T/sqrt(Hz)]
  solvers::LossSettings mag_loss{"huber", 3.0};
  solvers::LossSettings heading_loss{"cauchy", 2.0};
  solvers::LossSettings gps_loss{"huber", 2.0};
  double declination_deg = -14.0;  // east positive [deg]
  // Magnetic inclination (down positive) at the site [deg] (WMM, Boston: 66), for the tilt
  // compensation of the magnetometer heading: V = F_h tan(inclination).
  double inclination_deg = 66.0;
  bool mag_tilt_compensation = true;
  // Below this IMU rate the tilt is not modelled: no road-pitch state in the speed problem, no
  // tilt compensation of the magnetometer, no tilt states in the joint smoother (integrating the
  // gyro's x/y rates at 1 Hz gives noise, not attitude) [Hz].
  double min_imu_rate_for_tilt_hz = 10.0;
  int keyframe_stride = 8;
  double gps_sigma_m = 2.0;         // per axis at HDOP 1 [m]
  double lever_arm_window_s = 0.2;  // half window of the omegadot central difference [s]
  std::string gps_mode = "all";
  std::vector<std::string> outages;  // "START:END" seconds from the drive's first IMU sample
  solvers::SolverSettings solver;
  // The gyro and accelerometer noise densities of the speed, yaw and joint problems raised to
  // the rectangle rule's discretisation error measured on the drive's samples where that is
  // larger (RateAwareDensity: low-rate logs; docs/solvers/low-rate-imu.md, "Low-rate IMU logs").
  bool rate_aware_noise = true;
  // The joint smoother's densities given explicitly (> 0; 0: not given), in place of its
  // defaults and of the values rate_aware_noise takes from the data (solvers::JointSmootherOptions:
  // the same quantities and units; the magnetic heading re-weighting may still raise mag_heading).
  struct JointDensities {
    double motion_m_per_sqrt_s = 0.0;
    double gyro_radps_per_sqrt_hz = 0.0;
    double gyro_bias_walk_radps2_per_sqrt_hz = 0.0;
    double accel_mps2_per_sqrt_hz = 0.0;
    double lateral_accel_mps2_per_sqrt_hz = 0.0;
    double accel_bias_walk_mps3_per_sqrt_hz = 0.0;
    double mag_heading_rad_per_sqrt_hz = 0.0;
  } joint_densities;
  // Longest keyframe interval [s]: keyframe_stride is lowered on a low-rate log so that
  // stride * dt stays at most this (8 samples at 1 Hz would be 8 s, over which the midpoint
  // motion model's chord of a turn and one magnetometer sample per keyframe are too coarse).
  double max_keyframe_interval_s = 2.0;
  // Magnetic heading re-weighting (docs/solvers/mag-reweighting.md, "Magnetometer re-weighting"):
  // after the joint solve with GPS, when the magnetic heading residuals' whitened RMS s / sigma_m
  // (s the solvers::JointSmootherResult::mag_heading_scatter_rad, sigma_m = q_m / sqrt(dt_mag))
  // exceeds mag_reweight_threshold, sigma_m is raised to s (inflated for the residuals'
  // correlation, below) and the joint smoother re-solved (warm-started), until sigma_m settles
  // within 10 % or after mag_reweight_passes re-solves; the yaw smoother is then re-solved with
  // sigma_m = s, and a warning "mag-heading-reweighted" says by how much. A calibration that does
  // not belong to the drive (another car's circles) then no longer outweighs the GPS course and the
  // gyro. Magnetometer error model (docs/solvers/mag-error-model.md): auto (the default) learns
  // white noise + a Gauss-Markov heading disturbance (mag_error_model.h) when a solve's magnetic
  // heading residuals show a disturbance sigma_d above mag_error_min_ratio times the factors' white
  // sigma: the yaw smoother's from the magnetometer against the integrated gyro, the joint
  // smoother's from its GPS-aided residuals (the gyro's without GPS), re-solved with it up to
  // mag_error_passes times; the magnetometer then keeps that weight where GPS is absent. reweight:
  // the global inflation below (mag_reweight_*); white: neither.
  std::string mag_error_model = "auto";
  // The joint smoother's gyro z scale factor global
  // (solvers::JointSmootherOptions::globals.estimate_gyro_scale).
  bool estimate_gyro_scale = true;
  int mag_error_passes = 3;
  double mag_error_min_ratio = 1.0;
  solvers::MagErrorFitSettings mag_error_fit;
  bool mag_reweight = true;
  double mag_reweight_threshold = 3.0;
  int mag_reweight_passes = 4;
  // The joint smoother's sigma inflated for the residuals' lag-one correlation rho:
  // s sqrt((1 + rho) / (1 - rho)) (a wrong calibration's errors are slow, not white).
  bool mag_reweight_correlation = true;
  // Speed + bias problem (3, solvers::AccelBiasOptions): sigma of its GPS speed from differenced
  // fixes [m/s] (the first solve's when re-estimated from the residuals), whether it is
  // re-estimated, and the case roll of its road-pitch process from the lateral accelerometer.
  double speed_gps_sigma_mps = 0.2;
  bool speed_gps_sigma_estimate = true;
  bool speed_roll_from_lateral_accel = true;
  // GPS error states in the joint smoother (solvers::JointSmootherOptions::gps.bias_sigma_m,
  // bias_tau_s; docs/solvers/gps-error-model.md, "GPS error states"): stationary sigma per axis [m]
  // (0: off) and correlation time [s] of a Gauss-Markov error per fix; gps_sigma_m is then the
  // white part of the error.
  double gps_bias_sigma_m = 0.0;
  double gps_bias_tau_s = 120.0;
  // GPS error model (gps_error_model.h; docs/solvers/gps-error-model.md, "GPS error states"): white
  // (no error states), gauss-markov (gps_bias_sigma_m and gps_bias_tau_s as given, both positive)
  // or auto (found from the data after the white solve: white sigma, whether the error is
  // correlated, sigma_b and tau). gps_bias_sigma_m > 0 means gauss-markov whatever the name (error
  // states given explicitly win).
  std::string gps_error_model = "auto";
  // The gyro z bias walk density of both smoothers learned by the evidence of the GPS-aided joint
  // solve (solvers::LearnGyroBiasWalk; docs/solvers/gyro-bias-walk.md), after the magnetometer
  // error model; not when joint_densities gives it or the given constants carry it.
  solvers::GyroBiasWalkSettings gyro_bias_walk;
  // Constants learned on another drive of the car (ApplyLearnedConstants on the joint smoother;
  // their heading offset also the yaw smoother's): empty for none.
  std::optional<LearnedConstants> given_constants;
};

// "START:END" seconds, END > START; throws nav::Error otherwise.
solvers::TimeWindow ParseOutageWindow(const std::string& text);
// all, outages or none; throws nav::Error otherwise.
solvers::GpsMode ParseGpsMode(const std::string& name);
// The GPS error model's settings of these options (solvers::ParseGpsErrorModel: throws on a bad
// name).
solvers::GpsErrorModelSettings GpsErrorSettings(const OptimiseSettings& settings);
// Throws nav::Error on any bad option (GPS mode, outages, fit type, solver), before any work.
void CheckOptimiseSettings(const OptimiseSettings& settings);

struct OptimiseResult {
  // 1. Magnetometer.
  std::vector<Eigen::Vector2d> circle_xy_tesla;  // horizontal circles samples
  closed_form::MagCalibration closed_form_mag;   // the initial guess (atan2 rule, rotate-back)
  solvers::MagCalibrationResult<2> mag;
  // The drive as plain series, times in seconds from its first IMU sample t0_ns.
  TimeNs t0_ns = 0;
  double imu_dt_s = 0.0;
  std::vector<double> t_s, gyro_z_radps, accel_x_mps2, accel_y_mps2, mag_yaw_enu_rad;
  std::vector<double> gyro_x_radps, gyro_y_radps;  // roll and pitch axes
  std::vector<Eigen::Vector2d> mag_xy_tesla;       // raw horizontal magnetometer (NaN: no sample)
  std::vector<solvers::PlanarGpsFix> gps;          // ENU about the first fix
  Eigen::Vector3d gps_origin_lla = Eigen::Vector3d::Constant(kNaN);  // its lat/lon [deg], alt [m]
  std::vector<solvers::SpeedFix> gps_speed;
  std::vector<bool> stationary;
  // 2-5.
  solvers::YawSmootherResult yaw;
  solvers::AccelBiasResult speed;
  std::vector<double> speed_series_mps;                // speed of 3 at every IMU time
  std::vector<solvers::LeverArmSample> lever_samples;  // the lever-arm problem's samples (4)
  std::optional<solvers::LeverArmResult>
      lever;  // empty when not estimable (lever_message says why)
  std::string lever_message;
  double lever_mean_of_ratio_m = kNaN;
  solvers::JointSmootherOptions joint_options;
  solvers::JointSmootherResult joint;
  // The 2D calibration's yaw without the tilt compensation above: the joint smoother estimates
  // the case tilt itself and applies the tilt error in its magnetic heading factor.
  std::vector<double> mag_yaw_untilted_enu_rad;
  bool tilt_modelled = true;  // false below OptimiseSettings::min_imu_rate_for_tilt_hz
  // No circles recording: step 1 fitted the drive's own samples (circle_xy_tesla holds them and
  // mag_drive_fit that fit), and `mag.calibration` is the joint smoother's refinement of it.
  bool mag_from_drive = false;
  solvers::MagCalibration2d mag_drive_fit;
  int keyframe_stride = 0;  // the stride used (KeyframeStride)
  // The yaw smoother's options as solved (the re-weighted heading density included).
  solvers::YawSmootherOptions yaw_options;
  // What the magnetic heading re-weighting did (OptimiseSettings::mag_reweight): the whitened
  // RMS of the joint smoother's magnetic heading residuals and their sigma per factor at the
  // first solve and at the last, and the re-solves made (0: not triggered).
  struct MagReweight {
    int passes = 0;
    double whitened_rms_before = kNaN;
    double whitened_rms_after = kNaN;
    double sigma_before_rad = kNaN;
    double sigma_after_rad = kNaN;
    // Keyframes of a solve that drove backwards faster than 2 m/s, moved to the forward branch
    // (v, psi) -> (-v, psi + pi) of the motion model's symmetry because that solve's cost was
    // lower (a start from a wrong magnetic heading can end on the reversed branch).
    std::size_t flipped_keyframes = 0;
    double correlation = kNaN;  // lag-one correlation of the residuals at the last solve
  } mag_reweight;
  // What the magnetometer error model learned (OptimiseSettings::mag_error_model auto): the
  // GPS-free fit (magnetometer against the integrated gyro, the yaw smoother's), the joint
  // smoother's last fit and where it came from ("gps": GPS-aided residuals, "gyro": none), the
  // joint solves made with the model (0: not needed). The models solved with are
  // yaw_options.mag_error and joint_options.mag_error (= joint.mag_error).
  struct MagErrorLearned {
    solvers::MagErrorFit gyro_fit;
    solvers::MagErrorFit joint_fit;
    std::string source;
    int passes = 0;
  } mag_error;
  // Remarks of the Ceres chain for the user (code, message), e.g. "mag-heading-reweighted".
  std::vector<Warning> warnings;
  // Wall time of each step of the chain in the order run, and the process' CPU time (user +
  // system) in it, the steadier figure on a loaded machine (nav optimise and nav run print them).
  struct StageTiming {
    std::string stage;
    double seconds = 0.0;
    double cpu_seconds = 0.0;
  };
  std::vector<StageTiming> stage_timings;
  // The joint smoother's GPS sigma of a fix per axis [m], as the smoother weights it:
  // joint_options.gps_sigma_m times the fix's HDOP (1 where the HDOP is missing).
  double GpsFixSigma(const solvers::PlanarGpsFix& fix) const {
    return joint_options.gps.sigma_m * (std::isfinite(fix.hdop) && fix.hdop > 0.0 ? fix.hdop : 1.0);
  }
  // The GPS error model as applied (and, with auto, as found).
  solvers::GpsErrorModelEstimate gps_error_model;
  // The gyro bias walk as learned (or why not): joint_options and yaw_options hold the density.
  solvers::GyroBiasWalkEstimate gyro_bias_walk;
  solvers::JointSmootherInput JointInput() const {
    const std::vector<double> none;
    return {t_s,
            gyro_z_radps,
            accel_x_mps2,
            mag_yaw_untilted_enu_rad,
            stationary,
            gps,
            accel_y_mps2,
            tilt_modelled ? gyro_x_radps : none,
            tilt_modelled ? gyro_y_radps : none,
            mag_xy_tesla};
  }
};

// "stage 0.12 s (0.10 s CPU), ..., total 1.62 s (1.20 s CPU)" of result.stage_timings, for the
// user.
std::string DescribeStageTimings(const OptimiseResult& result);

// The keyframe stride for IMU samples dt_s apart: settings.keyframe_stride, lowered (to 1 at
// least) so that the keyframe interval is at most settings.max_keyframe_interval_s.
int KeyframeStride(const OptimiseSettings& settings, double dt_s);

// Noise density for a point-sampled rate or specific force x summed by the rectangle rule
// (sum x dt) over sample intervals dt_s: sensor_density, or, when larger, the discretisation
// error the samples show. Over one interval the rule misses about (x[k+1] - x[k]) dt / 2 (the
// trapezoid correction), a variance RMS(dx)^2 dt^2 / 4 per interval, that is a density
// q = RMS(dx) sqrt(dt) / 2 [unit sqrt(s)]. At 40 Hz it stays below the VN-100's noise (no
// change); on a 1 Hz log the samples are a second apart and q is 10-50 times the sensor's.
double RateAwareDensity(double sensor_density, const std::vector<double>& x, double dt_s);

// Noise density of x's keyframe-window integrals S_i = sum x dt over `stride` samples dt_s apart
// (T = stride dt_s) as the data show it: m_i = S_i / T the window means, d_i = m_{i+1} - 2 m_i +
// m_{i-1} their second differences (a driving signal smooth over a few windows cancels; white
// window means give var d = 6 sigma_m^2), sigma_m = RMS(d) / sqrt(6) and q = sigma_m sqrt(T) (S_i
// then has sigma q sqrt(T), the factors' solvers::RandomWalkSigma).
// It holds whatever is white at the keyframe scale: the chip's noise, engine vibration aliased by
// the sampling, road texture. An RMS, not a robust scale (the factors have no robust loss, and
// aliased vibration comes in bursts that a median absolute deviation under-reads): the turns' and
// stops' onsets that the second difference does not cancel make it conservative (docs/results.md,
// "Findings"). NaN samples are skipped with their windows; fewer than 3 windows: NaN.
double WindowMeanDensity(const std::vector<double>& x, double dt_s, int stride);

// Throws nav::Error when the drive has fewer than 2 IMU samples or an option is bad.
OptimiseResult RunOptimisePipeline(const Drive& circles, const Drive& drive,
                                   const OptimiseSettings& settings);
// Steps 2-5 with a magnetometer calibration given (e.g. read back from an earlier run) instead of
// step 1: `mag` holds only that calibration, circle_xy_tesla stays empty.
OptimiseResult RunOptimisePipeline(const solvers::MagCalibration2d& calibration, const Drive& drive,
                                   const OptimiseSettings& settings);
// No circles recording: the magnetometer calibrated from the drive alone (see above).
OptimiseResult RunOptimisePipeline(const Drive& drive, const OptimiseSettings& settings);

}  // namespace nav::pipeline
