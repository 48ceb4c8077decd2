// Report steps 6-7: forward velocity from the accelerometer (figures 7-8) and GPS velocity from
// consecutive UTM fixes (figure 9), with the stationary-window detection the bias removal needs.
#pragma once

#include <cstddef>
#include <vector>

#include "nav/closed_form/series.h"
#include "nav/signal/signal.h"

namespace nav::closed_form {

// ---- Step 7: GPS velocity ----------------------------------------------------------------------
// Between consecutive fixes k-1, k: speed = |p_k - p_{k-1}| / (t_k - t_{k-1}) [m/s] and course
// = atan2(dn, de) (ENU yaw of the displacement) [rad], stamped at the interval's midpoint.
struct GpsVelocityResult {
  std::vector<double> t_s;  // midpoints
  std::vector<double> speed_mps;
  std::vector<double> course_enu_rad;  // wrapped to (-pi, pi]
  std::vector<double> dt_s;            // the interval, to spot gaps
};
GpsVelocityResult GpsVelocity(const GpsArrays& gps);

// ---- Stationary windows ------------------------------------------------------------------------
// A sample is stationary when the IMU is quiet -- the moving standard deviation (over window_s) of
// the accelerometer x and of the gyro norm are below their thresholds -- and, where GPS exists,
// the GPS speed (median of 3 consecutive intervals) interpolated to the sample is below
// gps_speed_threshold. Runs of stationary
// samples lasting at least min_duration_s are the windows. No per-drive constant: every number
// here is a physical threshold with a unit.
struct StationaryOptions {
  double window_s = 1.0;                   // moving-variance window [s] (at least 3 samples)
  double accel_std_threshold_mps2 = 0.12;  // engine vibration at idle stays below [m/s^2]
  double gyro_std_threshold_radps = 0.02;  // [rad/s]
  double gps_speed_threshold_mps = 1.5;    // GPS jitter at rest stays below [m/s]
  double min_duration_s = 5.0;             // the report's minimum stop length [s]
  bool use_gps = true;                     // combine with GPS speed where available
};

struct StationaryResult {
  std::vector<double> accel_std_mps2;  // per IMU sample
  std::vector<double> gyro_std_radps;
  std::vector<double> gps_speed_mps;      // GPS speed at the IMU times (NaN without GPS)
  std::vector<bool> stationary;           // per-sample decision
  std::vector<signal::Interval> windows;  // runs longer than min_duration_s
  bool used_gps = false;
};
StationaryResult DetectStationary(const ImuArrays& imu, const GpsVelocityResult* gps_velocity,
                                  const StationaryOptions& options);
void DetectStationary(const ImuArrays& imu, const GpsVelocityResult* gps_velocity,
                      const StationaryOptions& options, StationaryResult* out);

// ---- Step 6: forward velocity ------------------------------------------------------------------
enum class PitchSource {
  kAuto,           // onboard pitch when the log has it, else the accelerometer at rest
  kOnboard,        // mean of the VN-100's pitch (the report)
  kAccelerometer,  // pitch = atan2(f_x, sqrt(f_y^2 + f_z^2)) averaged over stationary samples
  kNone,           // no alignment (cos 0 = 1)
};

enum class OffsetSource {
  kStationaryMean,  // mean aligned accel x over the stationary windows (all samples if none)
  kMean,            // mean over the whole recording
  kNone,
};

struct ForwardVelocityOptions {
  PitchSource pitch_source = PitchSource::kAuto;
  OffsetSource offset_source = OffsetSource::kStationaryMean;
  double vibration_threshold_mps2 = 0.3;  // |a| below this is set to 0 (the report) [m/s^2]
  // At each stationary window, the mean corrected acceleration over the window (the bias that
  // has appeared since) is subtracted from that window and every later sample (the report's adj()).
  bool remove_window_accel_bias = true;
  // At each stationary window, the mean integrated speed over the window (the drift accumulated
  // so far: the car is at rest) is subtracted from that window and every later sample.
  bool remove_window_velocity = true;
  bool clamp_negative = true;  // negative speed set to 0 (the car drives forward)
};

struct ForwardVelocityResult {
  double mean_pitch_rad = 0.0;
  bool pitch_from_onboard = false;
  double accel_offset_mps2 = 0.0;
  std::vector<double> accel_aligned_mps2;       // a_x cos(mean pitch)
  std::vector<double> accel_corrected_mps2;     // minus offset and window biases, thresholded
  std::vector<double> speed_raw_mps;            // integral of the aligned accel (figure 7 "raw")
  std::vector<double> speed_offset_mps;         // integral after offset removal (figure 7/8 red)
  std::vector<double> speed_mps;                // final estimate (figure 8/9)
  std::vector<double> window_accel_bias_mps2;   // bias removed at each window (cumulative)
  std::vector<double> window_speed_offset_mps;  // speed removed at each window
};

ForwardVelocityResult ForwardVelocity(const ImuArrays& imu, const StationaryResult& stationary,
                                      const ForwardVelocityOptions& options);
void ForwardVelocity(const ImuArrays& imu, const StationaryResult& stationary,
                     const ForwardVelocityOptions& options, ForwardVelocityResult* out);

}  // namespace nav::closed_form
