// Evaluation metrics every comparison in nav uses (docs/metrics.md): heading against the GPS
// course, speed against GPS speed, dead-reckoning drift, GPS-outage error, magnetometer
// calibration quality, and figures against ground truth. Inputs are plain series (times in
// seconds on one origin, ENU metres, ENU yaw in radians), so any estimator -- the closed-form
// pipeline or a Ceres smoother -- is evaluated the same way.
#pragma once

#include <cstddef>
#include <functional>
#include <string>
#include <vector>

#include "nav/core/drive.h"

namespace nav::metrics {

// ---- Heading against GPS course over ground ----------------------------------------------------
// e_i = wrap(yaw(t_i) - course_i) at the GPS intervals faster than min_speed; the constant offset
// c = atan2(mean sin e, mean cos e) (mounting yaw + declination) is removed, and the residual
// wrap(e_i - c) summarised.
struct HeadingOptions {
  double min_speed_mps = 3.0;  // [m/s]
  // GPS intervals whose speed changes faster than this to a neighbour are outliers (a multipath
  // jump flags the two intervals touching the fix and their neighbours) and are left out [m/s^2]
  // (<= 0: keep all).
  double max_speed_change_mps2 = 6.0;
};

// Per GPS interval: false when |v_k - v_{k-1}| / (t_k - t_{k-1}) or the same towards k+1 exceeds
// max_speed_change_mps2 (a car does not change speed that fast; a position outlier does).
std::vector<bool> PlausibleGpsIntervals(const std::vector<double>& t_s,
                                        const std::vector<double>& speed_mps,
                                        double max_speed_change_mps2);
struct HeadingMetrics {
  std::size_t count = 0;     // GPS intervals compared
  std::size_t outliers = 0;  // fast-enough intervals left out as implausible
  double offset_deg = kNaN;  // removed constant
  double rms_deg = kNaN;     // RMS of the residual
  double p95_deg = kNaN;     // 95th percentile of |residual|
  double max_deg = kNaN;
  std::vector<double> residual_deg;  // per compared interval
};
// yaw: unwrapped (or wrapped: only its value at the GPS times matters) ENU yaw at times t_s;
// course: GPS course over ground at course_t_s, with speed at the same times.
HeadingMetrics HeadingAgainstCourse(const std::vector<double>& t_s,
                                    const std::vector<double>& yaw_rad,
                                    const std::vector<double>& course_t_s,
                                    const std::vector<double>& course_rad,
                                    const std::vector<double>& course_speed_mps,
                                    const HeadingOptions& options);

// ---- Speed -------------------------------------------------------------------------------------
// RMSE of the estimated forward speed interpolated to the reference times (where both exist).
struct SpeedMetrics {
  std::size_t count = 0;
  double rmse_mps = kNaN;
  double mean_error_mps = kNaN;  // estimate - reference
};
SpeedMetrics SpeedAgainstReference(const std::vector<double>& t_s,
                                   const std::vector<double>& speed_mps,
                                   const std::vector<double>& ref_t_s,
                                   const std::vector<double>& ref_speed_mps);

// ---- Dead-reckoning drift ----------------------------------------------------------------------
// Horizontal error |p_est(t) - p_ref(t)| at the reference fixes nearest to start + h for each
// horizon h, and at the last reference fix the estimate covers; the final error as a percentage of
// the reference path length from start to that fix.
struct DriftOptions {
  std::vector<double> horizons_s = {10.0, 30.0, 60.0, 120.0, 300.0};
  double max_time_mismatch_s = 1.5;  // a horizon without a reference fix this close is NaN [s]
};
struct DriftMetrics {
  std::vector<double> horizons_s;
  std::vector<double> error_m;  // per horizon (NaN when the drive is shorter)
  double final_time_s = kNaN;   // since start
  double final_error_m = kNaN;
  double distance_m = kNaN;  // reference path length from start to the final fix
  double final_error_percent = kNaN;
};
DriftMetrics DriftAgainstReference(const std::vector<double>& t_s,
                                   const std::vector<double>& east_m,
                                   const std::vector<double>& north_m,
                                   const std::vector<double>& ref_t_s,
                                   const std::vector<double>& ref_east_m,
                                   const std::vector<double>& ref_north_m, double start_s,
                                   const DriftOptions& options);

// ---- GPS outage --------------------------------------------------------------------------------
// A GPS outage [start_s, end_s): the fixes inside are withheld from the estimator, which returns
// its position (east, north, in the GPS frame) at each withheld fix time; the error against those
// fixes is the outage error. The estimator sees only the outage window and the query times: it
// must not use GPS inside the window (its contract).
struct Outage {
  double start_s = 0.0;
  double end_s = 0.0;
};
struct Position2d {
  double east_m = kNaN;
  double north_m = kNaN;
};
using OutageEstimator =
    std::function<std::vector<Position2d>(const Outage& outage, const std::vector<double>& t_s)>;

struct OutageOptions {
  std::vector<double> durations_s = {30.0, 60.0, 120.0};
  double spacing_s = 30.0;  // outages start every spacing_s ...
  double margin_s = 30.0;   // ... from margin_s after the first fix to margin_s before the last
};
struct OutageDurationMetrics {
  double duration_s = 0.0;
  std::size_t outages = 0;           // placements evaluated
  double mean_error_m = kNaN;        // mean over placements of the mean error inside the gap
  double max_error_m = kNaN;         // largest error inside any gap
  double mean_max_error_m = kNaN;    // mean over placements of the largest error inside the gap
  double mean_final_error_m = kNaN;  // mean error at the last withheld fix (end of the gap)
};
std::vector<OutageDurationMetrics> OutageErrors(const std::vector<double>& ref_t_s,
                                                const std::vector<double>& ref_east_m,
                                                const std::vector<double>& ref_north_m,
                                                const OutageEstimator& estimator,
                                                const OutageOptions& options);

// ---- Magnetometer calibration quality ----------------------------------------------------------
// Coefficient of variation of the horizontal field magnitude std(|m_h|) / mean(|m_h|) (0 for a
// perfect circle), and the heading error the residual distortion causes: the RMS of the
// magnetometer yaw minus a reference yaw after removing the best offset and linear drift
// (yaw_mag - yaw_ref ~ a + b t), so a gyro yaw with a constant bias is a valid reference.
struct MagQuality {
  double cv = kNaN;
  double mean_magnitude_tesla = kNaN;
  double heading_rms_deg = kNaN;  // NaN without a reference yaw
};
MagQuality MagnetometerQuality(const std::vector<double>& x_tesla,
                               const std::vector<double>& y_tesla, const std::vector<double>& t_s,
                               const std::vector<double>& mag_yaw_rad,
                               const std::vector<double>& reference_yaw_rad);

// ---- Ground truth ------------------------------------------------------------------------------
// The minimal truth a simulated drive provides, on its own times (same origin as the estimate).
struct Truth {
  std::vector<double> t_s;
  std::vector<double> yaw_enu_rad;      // unwrapped or wrapped
  std::vector<double> speed_mps;        // forward speed
  std::vector<double> east_m, north_m;  // in the GPS frame of the evaluated estimate
};
struct TruthMetrics {
  double heading_rms_deg = kNaN;  // after removing the constant offset (as against GPS)
  double heading_offset_deg = kNaN;
  double heading_p95_deg = kNaN;
  double speed_rmse_mps = kNaN;
  double position_rms_m = kNaN;
  double position_final_m = kNaN;
};
TruthMetrics AgainstTruth(const Truth& truth, const std::vector<double>& t_s,
                          const std::vector<double>& yaw_rad, const std::vector<double>& speed_mps,
                          const std::vector<double>& east_m, const std::vector<double>& north_m);

// Error of an estimated constant: estimate - truth (and the relative error when truth != 0).
struct ConstantError {
  std::string name;
  std::string unit;
  double estimate = kNaN;
  double truth = kNaN;
  double error() const { return estimate - truth; }
};

}  // namespace nav::metrics
