// Report steps 8-10: the lateral-acceleration check (figure 10), dead reckoning aligned to GPS
// (figure 11) and the lever arm x_c.
#pragma once

#include <cstddef>
#include <vector>

#include "nav/closed_form/series.h"
#include "nav/closed_form/velocity.h"

namespace nav::closed_form {

// ---- Step 8: lateral acceleration check --------------------------------------------------------
// With no side slip and the IMU at the centre of mass, y_obs = omega * Xdot (vehicle y left, so a
// left turn, omega > 0, gives a positive lateral specific force).
// omega is the IMU's gyro z and y_obs its accel y (not copied here).
struct LateralResult {
  std::vector<double> omega_xdot_mps2;   // omega * Xdot
  std::vector<double> omega_dot_radps2;  // d omega / dt (central differences)
  double rms_difference_mps2 = 0.0;      // RMS of y_obs - omega Xdot
};
LateralResult LateralCheck(const ImuArrays& imu, const std::vector<double>& speed_mps);
void LateralCheck(const ImuArrays& imu, const std::vector<double>& speed_mps, LateralResult* out);

// ---- Step 10: lever arm x_c --------------------------------------------------------------------
// y_obs = omega Xdot + omegadot x_c  =>  x_c_k = (y_obs_k - omega_k Xdot_k) / omegadot_k; the
// report takes the mean over the finite values. Fragile: where omegadot ~ 0 a sample is huge.
struct LeverArmOptions {
  double min_abs_omega_dot_radps2 = 0.0;  // samples with |omegadot| below are left out (report: 0)
};
struct LeverArmResult {
  double x_c_m = kNaN;            // mean of the finite per-sample values (the report's estimate)
  std::size_t count = 0;          // finite samples used
  double std_m = kNaN;            // their spread
  double median_m = kNaN;         // a robust alternative
  double least_squares_m = kNaN;  // sum(omegadot r) / sum(omegadot^2): the LS fit of the same model
  std::vector<double> x_c_samples_m;  // per IMU sample (NaN where not used)
  // LeverArm's buffer of the finite x_c values for the median (kept so a reused result allocates
  // nothing); its order after the selection is unspecified.
  std::vector<double> median_scratch_m;
};
LeverArmResult LeverArm(const ImuArrays& imu, const LateralResult& lateral,
                        const LeverArmOptions& options);
void LeverArm(const ImuArrays& imu, const LateralResult& lateral, const LeverArmOptions& options,
              LeverArmResult* out);

// ---- Step 9: dead reckoning --------------------------------------------------------------------
// Ve = cos(yaw) v, Vn = sin(yaw) v (ENU yaw, forward speed), integrated by trapezoid from 0. The
// track is then mapped onto GPS by a rotation phi about the origin and an offset t:
//   p_aligned = R(phi) p + t,
// estimated from the first moving stretch of GPS (2-D Procrustes over the fixes of the stretch:
// phi = atan2(sum cross(q_i, g_i), sum dot(q_i, g_i)) on centred positions), or a fixed angle as
// the report's hand-picked 115 degrees.
enum class AlignmentMode { kEstimated, kFixedAngle, kNone };

struct DeadReckoningOptions {
  AlignmentMode alignment = AlignmentMode::kEstimated;
  double alignment_duration_s = 30.0;  // length of the first moving stretch used [s]
  double moving_speed_mps = 2.0;       // GPS speed that starts the moving stretch [m/s]
  double fixed_rotation_deg = 115.0;   // kFixedAngle: the report's counter-clockwise rotation [deg]
};

struct DeadReckoningResult {
  std::vector<double> ve_mps, vn_mps;
  std::vector<double> east_m, north_m;                  // integrated, unaligned
  std::vector<double> east_aligned_m, north_aligned_m;  // R(phi) p + t, in the GPS frame
  double rotation_rad = 0.0;
  double offset_east_m = 0.0, offset_north_m = 0.0;
  double alignment_start_s = kNaN, alignment_end_s = kNaN;  // the GPS stretch used
  std::size_t alignment_fixes = 0;
  bool aligned = false;
};

DeadReckoningResult DeadReckoning(const std::vector<double>& t_s,
                                  const std::vector<double>& yaw_enu_rad,
                                  const std::vector<double>& speed_mps, const GpsArrays* gps,
                                  const GpsVelocityResult* gps_velocity,
                                  const DeadReckoningOptions& options);
void DeadReckoning(const std::vector<double>& t_s, const std::vector<double>& yaw_enu_rad,
                   const std::vector<double>& speed_mps, const GpsArrays* gps,
                   const GpsVelocityResult* gps_velocity, const DeadReckoningOptions& options,
                   DeadReckoningResult* out);

// Rigid 2-D fit (rotation about the origin, then offset) of points p onto q, least squares.
struct Rigid2d {
  double rotation_rad = 0.0;
  double tx = 0.0, ty = 0.0;
};
Rigid2d FitRigid2d(const std::vector<double>& px, const std::vector<double>& py,
                   const std::vector<double>& qx, const std::vector<double>& qy);

}  // namespace nav::closed_form
